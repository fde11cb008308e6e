#include "stockline/dem/monitors/landing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace stockline::dem::monitors {

LandingStats landing_statistics(const std::vector<double>& r, const std::vector<double>& mass,
                                const LandingOptions& o) {
  LandingStats s;
  const int nb = std::max(1, o.bins);
  const double w = (o.r_max - o.r_min) / nb;
  s.bin_r.resize(static_cast<std::size_t>(nb));
  for (int i = 0; i < nb; ++i) s.bin_r[static_cast<std::size_t>(i)] = o.r_min + (i + 0.5) * w;
  s.mass_fraction.assign(static_cast<std::size_t>(nb), 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.r_lower = s.r_centroid = s.r_upper = nan;
  std::vector<std::pair<double, double>> inside;  // (r, m) for the cumulative method
  for (std::size_t k = 0; k < std::min(r.size(), mass.size()); ++k) {
    if (r[k] < o.r_min || r[k] >= o.r_max) continue;
    const int i = std::min(nb - 1, static_cast<int>((r[k] - o.r_min) / w));
    s.mass_fraction[static_cast<std::size_t>(i)] += mass[k];
    s.total_mass += mass[k];
    ++s.count;
    inside.emplace_back(r[k], mass[k]);
  }
  if (!(s.total_mass > 0)) return s;
  for (double& f : s.mass_fraction) f /= s.total_mass;

  if (o.method == "cumulative") {
    std::sort(inside.begin(), inside.end());
    auto quantile = [&](double q) {
      double acc = 0;
      for (const auto& [rk, mk] : inside) {
        acc += mk;
        if (acc >= q * s.total_mass) return rk;
      }
      return inside.back().first;
    };
    s.r_lower = quantile(o.edge_fraction);
    s.r_centroid = quantile(0.5);
    s.r_upper = quantile(1.0 - o.edge_fraction);
    return s;
  }

  const auto& f = s.mass_fraction;
  const std::size_t peak = static_cast<std::size_t>(std::max_element(f.begin(), f.end()) - f.begin());
  s.r_centroid = s.bin_r[peak];
  if (peak > 0 && peak + 1 < f.size()) {
    const double a = f[peak - 1], b = f[peak], c = f[peak + 1];
    const double den = a - 2 * b + c;
    if (den < 0) s.r_centroid += 0.5 * (a - c) / den * w;
  }
  const double e = o.edge_fraction;
  // Walk outwards from the peak to the first bin below e; interpolate between it and its neighbour.
  s.r_lower = o.r_min;
  for (std::size_t i = peak; i-- > 0;) {
    if (f[i] < e) {
      const double t = (f[i + 1] - e) / (f[i + 1] - f[i]);
      s.r_lower = s.bin_r[i + 1] - t * w;
      break;
    }
  }
  s.r_upper = o.r_max;
  for (std::size_t i = peak + 1; i < f.size(); ++i) {
    if (f[i] < e) {
      const double t = (f[i - 1] - e) / (f[i - 1] - f[i]);
      s.r_upper = s.bin_r[i - 1] + t * w;
      break;
    }
  }
  return s;
}

std::vector<std::size_t> CapturePlane::observe(std::span<const std::uint64_t> ids, const ParticleView& p,
                                               std::span<const double> vx, std::span<const double> vy,
                                               std::span<const double> vz, double time_s) {
  std::vector<std::size_t> hit;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p.z[k] >= z_) continue;
    if (!seen_.insert(ids[k]).second) continue;
    // Back along the current velocity to the plane (the interval since the crossing is short).
    const double tb = vz[k] < 0 ? (p.z[k] - z_) / vz[k] : 0.0;
    const double x = p.x[k] - vx[k] * tb - cx_, y = p.y[k] - vy[k] * tb - cy_;
    r_.push_back(std::hypot(x, y));
    th_.push_back(std::atan2(y, x));
    m_.push_back(p.mass.empty() ? 0.0 : p.mass[k]);
    t_.push_back(time_s - tb);
    hit.push_back(k);
  }
  return hit;
}

}  // namespace stockline::dem::monitors
