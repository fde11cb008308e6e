#include "stockline/growth/volume_error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "stockline/core/errors.hpp"

namespace stockline::growth {

double enclosed_volume(std::span<const double> x, std::span<const double> yd, std::span<const double> ym) {
  if (x.size() != yd.size() || x.size() != ym.size())
    throw core::InputError("enclosed_volume: lines of different lengths");
  double v = 0.0;
  for (std::size_t i = 0; i + 1 < x.size(); ++i) {
    const double h = (std::abs(yd[i + 1] - ym[i + 1]) + std::abs(yd[i] - ym[i])) / 2.0;  // (14)
    const double a = h * (x[i + 1] - x[i]);                                              // (15)
    const double r = (x[i + 1] + x[i]) / 2.0;
    v += 2.0 * std::numbers::pi * r * a;  // (16), (17)
  }
  return v;
}

std::vector<double> common_nodes(std::span<const double> a, std::span<const double> b, std::size_t n) {
  if (a.size() < 2 || b.size() < 2)
    throw core::InputError("volume-ratio error: a stock line has fewer than 2 nodes");
  const double lo = std::max(a.front(), b.front()), hi = std::min(a.back(), b.back());
  if (!(hi > lo))
    throw core::InputError("volume-ratio error: the two stock lines cover no common radial range ([" +
                           std::to_string(a.front()) + ", " + std::to_string(a.back()) + "] m vs [" +
                           std::to_string(b.front()) + ", " + std::to_string(b.back()) + "] m)");
  if (n == 0) n = std::max(a.size(), b.size());
  n = std::max<std::size_t>(n, 2);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i)
    x[i] = lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n - 1);
  return x;
}

std::vector<double> interpolate(std::span<const double> r, std::span<const double> z,
                                std::span<const double> x) {
  std::vector<double> out(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double q = x[k];
    if (q <= r.front()) {
      out[k] = z.front();
    } else if (q >= r.back()) {
      out[k] = z.back();
    } else {
      const std::size_t i = static_cast<std::size_t>(std::upper_bound(r.begin(), r.end(), q) - r.begin()) - 1;
      const double w = (q - r[i]) / (r[i + 1] - r[i]);
      out[k] = z[i] + w * (z[i + 1] - z[i]);
    }
  }
  return out;
}

VolumeRatio volume_ratio_error(std::span<const double> rd, std::span<const double> zd,
                               std::span<const double> rm, std::span<const double> zm, double charged_volume,
                               std::size_t nodes) {
  if (!(charged_volume > 0.0))
    throw core::InputError("volume-ratio error: the charged volume must be positive");
  if (rd.size() != zd.size() || rm.size() != zm.size())
    throw core::InputError("volume-ratio error: r and z arrays of a stock line differ in length");
  VolumeRatio v;
  v.nodes = common_nodes(rd, rm, nodes);
  v.y_dem = interpolate(rd, zd, v.nodes);
  v.y_model = interpolate(rm, zm, v.nodes);
  v.enclosed_volume = enclosed_volume(v.nodes, v.y_dem, v.y_model);
  v.er = v.enclosed_volume / charged_volume;  // (18)
  return v;
}

}  // namespace stockline::growth
