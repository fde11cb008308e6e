#include "stockline/dem/monitors/landing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "stockline/core/landing.hpp"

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
  std::vector<double> in_r, in_m;  // the samples inside the range (cumulative method)
  for (std::size_t k = 0; k < std::min(r.size(), mass.size()); ++k) {
    if (r[k] < o.r_min || r[k] >= o.r_max) continue;
    const int i = std::min(nb - 1, static_cast<int>((r[k] - o.r_min) / w));
    s.mass_fraction[static_cast<std::size_t>(i)] += mass[k];
    s.total_mass += mass[k];
    ++s.count;
    in_r.push_back(r[k]);
    in_m.push_back(mass[k]);
  }
  if (!(s.total_mass > 0)) return s;
  for (double& f : s.mass_fraction) f /= s.total_mass;
  const core::LandingEdges e = core::landing_method(o.method) == core::LandingMethod::kCumulative
                                   ? core::landing_edges_of_samples(in_r, in_m, o.edge_fraction)
                                   : (nb >= 3 ? core::landing_edges(s.bin_r, s.mass_fraction, o.edge_fraction,
                                                                    core::LandingMethod::kWalk)
                                              : core::LandingEdges{nan, nan, nan, false});
  s.r_lower = e.lower;
  s.r_centroid = e.centroid;
  s.r_upper = e.upper;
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
