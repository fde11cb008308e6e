#include "stockline/growth/stock_line.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace stockline::growth {

StockLine StockLine::flat(double radius, std::size_t n, double z0) {
  if (n < 2) throw std::invalid_argument("a stock line needs at least 2 nodes");
  StockLine s;
  s.r.resize(n);
  s.z.assign(n, z0);
  for (std::size_t i = 0; i < n; ++i) s.r[i] = radius * static_cast<double>(i) / static_cast<double>(n - 1);
  s.refresh();
  return s;
}

StockLine StockLine::resampled(std::span<const double> r_in, std::span<const double> z_in, double radius,
                               std::size_t n) {
  StockLine src;
  src.r.assign(r_in.begin(), r_in.end());
  src.z.assign(z_in.begin(), z_in.end());
  src.refresh();
  StockLine s = flat(radius, n);
  for (std::size_t i = 0; i < n; ++i) s.z[i] = src.height_at(s.r[i]);
  return s;
}

void StockLine::refresh() {
  even_ = false;
  if (r.size() < 2) return;
  dr_ = (r.back() - r.front()) / static_cast<double>(r.size() - 1);
  if (!(dr_ > 0.0)) return;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (std::abs(r[i] - (r.front() + dr_ * static_cast<double>(i))) >
        1e-9 * std::max(1.0, std::abs(r.back())))
      return;
  even_ = true;
}

double StockLine::height_at(double radius) const {
  const std::size_t n = r.size();
  if (n == 0) return 0.0;
  if (radius <= r.front()) return z.front();
  if (radius >= r.back()) return z.back();
  std::size_t i;
  if (even_) {
    i = std::min(n - 2, static_cast<std::size_t>((radius - r.front()) / dr_));
  } else {
    i = static_cast<std::size_t>(std::upper_bound(r.begin(), r.end(), radius) - r.begin()) - 1;
    i = std::min(i, n - 2);
  }
  const double t = (radius - r[i]) / (r[i + 1] - r[i]);
  return z[i] + t * (z[i + 1] - z[i]);
}

double revolved_volume(const StockLine& upper, const StockLine& lower) {
  const std::size_t n = upper.size();
  if (lower.size() != n) throw std::invalid_argument("revolved_volume: lines on different nodes");
  double v = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double r0 = upper.r[i], r1 = upper.r[i + 1];
    const double d0 = upper.z[i] - lower.z[i], d1 = upper.z[i + 1] - lower.z[i + 1];
    v += (r1 - r0) * (d0 * (2.0 * r0 + r1) + d1 * (r0 + 2.0 * r1));
  }
  return v * std::numbers::pi / 3.0;
}

}  // namespace stockline::growth
