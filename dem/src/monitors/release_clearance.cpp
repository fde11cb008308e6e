#include "stockline/dem/monitors/release_clearance.hpp"

#include <cmath>
#include <stdexcept>

namespace stockline::dem::monitors {

ReleaseClearance release_clearance(const ParticleView& p, std::span<const double> speed,
                                   std::span<const ReleaseRegion> regions, double max_speed, double base_z,
                                   double periodic_span_rad) {
  if (regions.empty()) throw std::invalid_argument("release_clearance: no release region");
  const bool periodic = periodic_span_rad > 0.0 && periodic_span_rad < 2.0 * std::acos(-1.0);
  const double c = std::cos(periodic_span_rad), s = std::sin(periodic_span_rad);
  ReleaseClearance worst;
  bool first = true;
  for (std::size_t q = 0; q < regions.size(); ++q) {
    const ReleaseRegion& g = regions[q];
    double top = base_z, r_top = std::hypot(g.cx, g.cy);
    bool found = false;
    const double r2 = g.radius * g.radius;
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (!speed.empty() && !(speed[k] < max_speed)) continue;
      const double t = p.z[k] + p.radius[k];
      if (t <= top) continue;
      // The particle and, in a periodic sector, its images rotated one span forwards and backwards.
      const double x = p.x[k], y = p.y[k];
      bool in = (x - g.cx) * (x - g.cx) + (y - g.cy) * (y - g.cy) < r2;
      if (!in && periodic) {
        const double xf = c * x - s * y, yf = s * x + c * y;
        const double xb = c * x + s * y, yb = -s * x + c * y;
        in = (xf - g.cx) * (xf - g.cx) + (yf - g.cy) * (yf - g.cy) < r2 ||
             (xb - g.cx) * (xb - g.cx) + (yb - g.cy) * (yb - g.cy) < r2;
      }
      if (!in) continue;
      top = t;
      r_top = std::hypot(x, y);
      found = true;
    }
    const double clearance = g.z_bottom - top;
    if (first || clearance < worst.clearance_m) {
      worst = {q, top, r_top, clearance, found};
      first = false;
    }
  }
  return worst;
}

}  // namespace stockline::dem::monitors
