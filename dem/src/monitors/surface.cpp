#include "stockline/dem/monitors/surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "stockline/core/units.hpp"

namespace stockline::dem::monitors {

namespace {
// Angle of (dx, dy) measured from theta0, wrapped into [0, 2 pi).
double angle_from(double dx, double dy, double theta0) {
  double a = std::atan2(dy, dx) - theta0;
  const double two_pi = 2.0 * std::numbers::pi;
  a = std::fmod(a, two_pi);
  if (a < 0) a += two_pi;
  return a;
}
}  // namespace

FreeSurface extract_free_surface(const ParticleView& p, const SurfaceGrid& g) {
  FreeSurface out;
  out.grid = g;
  const int nr = std::max(1, g.radial_bins), ns = std::max(1, g.sectors);
  const double dr = g.r_max / nr, dth = g.span_rad / ns;
  std::vector<double> top(static_cast<std::size_t>(nr * ns), -std::numeric_limits<double>::infinity());
  std::vector<double> rr(top.size(), 0.0);
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double dx = p.x[k] - g.cx, dy = p.y[k] - g.cy;
    const double r = std::hypot(dx, dy);
    if (r >= g.r_max) continue;
    const double a = angle_from(dx, dy, g.theta0_rad);
    if (a >= g.span_rad) continue;
    const int i = std::min(nr - 1, static_cast<int>(r / dr));
    const int j = std::min(ns - 1, static_cast<int>(a / dth));
    const std::size_t b = static_cast<std::size_t>(j * nr + i);
    const double zt = p.z[k] + p.radius[k];
    if (zt > top[b]) {
      top[b] = zt;
      rr[b] = r;
    }
  }
  for (int j = 0; j < ns; ++j)
    for (int i = 0; i < nr; ++i) {
      const std::size_t b = static_cast<std::size_t>(j * nr + i);
      if (std::isfinite(top[b])) out.points.push_back({rr[b], top[b], i, j});
    }
  return out;
}

LineFit fit_line(const std::vector<double>& r, const std::vector<double>& z) {
  LineFit f;
  const std::size_t n = std::min(r.size(), z.size());
  f.n = static_cast<int>(n);
  if (n < 2) return f;
  double mr = 0, mz = 0;
  for (std::size_t k = 0; k < n; ++k) {
    mr += r[k];
    mz += z[k];
  }
  mr /= static_cast<double>(n);
  mz /= static_cast<double>(n);
  double srr = 0, srz = 0;
  for (std::size_t k = 0; k < n; ++k) {
    srr += (r[k] - mr) * (r[k] - mr);
    srz += (r[k] - mr) * (z[k] - mz);
  }
  if (!(srr > 0)) return f;
  f.slope = srz / srr;
  f.intercept = mz - f.slope * mr;
  double ss = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double e = z[k] - (f.intercept + f.slope * r[k]);
    ss += e * e;
  }
  f.rms = std::sqrt(ss / static_cast<double>(n));
  f.valid = true;
  return f;
}

ReposeMeasurement measure_repose(const FreeSurface& s, double r_from, double r_to, int min_points) {
  ReposeMeasurement m;
  const int ns = std::max(1, s.grid.sectors);
  m.sector_angles_deg.assign(static_cast<std::size_t>(ns), std::numeric_limits<double>::quiet_NaN());
  std::vector<std::vector<double>> rs(static_cast<std::size_t>(ns)), zs(static_cast<std::size_t>(ns));
  for (const auto& pt : s.points) {
    if (pt.r < r_from || pt.r > r_to) continue;
    rs[static_cast<std::size_t>(pt.sector)].push_back(pt.r);
    zs[static_cast<std::size_t>(pt.sector)].push_back(pt.z);
  }
  double sum = 0, ss_res = 0;
  std::size_t n_res = 0;
  std::vector<double> valid;
  for (int j = 0; j < ns; ++j) {
    const auto& r = rs[static_cast<std::size_t>(j)];
    if (static_cast<int>(r.size()) < min_points) continue;
    const LineFit f = fit_line(r, zs[static_cast<std::size_t>(j)]);
    if (!f.valid) continue;
    const double a = core::rad_to_deg(std::atan(-f.slope));
    m.sector_angles_deg[static_cast<std::size_t>(j)] = a;
    valid.push_back(a);
    sum += a;
    ss_res += f.rms * f.rms * f.n;
    n_res += static_cast<std::size_t>(f.n);
  }
  m.valid_sectors = static_cast<int>(valid.size());
  if (valid.empty()) {
    m.angle_deg = m.spread_deg = m.residual_m = std::numeric_limits<double>::quiet_NaN();
    return m;
  }
  m.angle_deg = sum / static_cast<double>(valid.size());
  double var = 0;
  for (double a : valid) var += (a - m.angle_deg) * (a - m.angle_deg);
  m.spread_deg = valid.size() > 1 ? std::sqrt(var / static_cast<double>(valid.size() - 1)) : 0.0;
  m.residual_m = std::sqrt(ss_res / static_cast<double>(n_res));
  return m;
}

double heap_foot_radius(const FreeSurface& s, double base_z, double min_height) {
  double r = 0;
  for (const auto& pt : s.points)
    if (pt.z - base_z > min_height) r = std::max(r, pt.r);
  return r;
}

}  // namespace stockline::dem::monitors
