#include "stockline/dem/monitors/columns.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "stockline/core/units.hpp"

namespace stockline::dem::monitors {

std::vector<double> ColumnGrid::centres() const {
  std::vector<double> c(static_cast<std::size_t>(radial));
  const double dr = (r_max - r_min) / radial;
  for (int i = 0; i < radial; ++i) c[static_cast<std::size_t>(i)] = r_min + (i + 0.5) * dr;
  return c;
}

ColumnSample sample_columns(const ParticleView& p, const ColumnGrid& g, std::span<const std::uint8_t> mask) {
  const int nr = std::max(1, g.radial), nc = std::max(1, g.circumferential);
  const double dr = (g.r_max - g.r_min) / nr, dth = g.span_rad / nc;
  const std::size_t cells = static_cast<std::size_t>(nr * nc);
  std::vector<double> top(cells, g.base_z), mass(cells, 0.0);
  const double two_pi = 2.0 * std::numbers::pi;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double dx = p.x[k] - g.cx, dy = p.y[k] - g.cy;
    const double r = std::hypot(dx, dy);
    if (r < g.r_min || r >= g.r_max) continue;
    double a = std::fmod(std::atan2(dy, dx) - g.theta0_rad, two_pi);
    if (a < 0) a += two_pi;
    if (a >= g.span_rad) continue;
    const int i = std::min(nr - 1, static_cast<int>((r - g.r_min) / dr));
    const int j = std::min(nc - 1, static_cast<int>(a / dth));
    const std::size_t c = static_cast<std::size_t>(i * nc + j);
    if (g.cell_height == CellHeight::kTop) top[c] = std::max(top[c], p.z[k] + p.radius[k]);
    if (!p.mass.empty() && (mask.empty() || mask[k] != 0)) mass[c] += p.mass[k];
  }
  if (g.cell_height == CellHeight::kSurface) {
    // Each particle raises the monitors whose centre it covers; in a periodic sector also through its
    // images one span either side (a full circle is periodic: its images are the particle itself).
    const bool images = g.periodic || g.span_rad >= two_pi - 1e-12;
    for (std::size_t k = 0; k < p.size(); ++k) {
      const double R = p.radius[k], R2 = R * R;
      const double x0 = p.x[k] - g.cx, y0 = p.y[k] - g.cy;
      const double r = std::hypot(x0, y0);
      if (r + R < g.r_min || r - R >= g.r_max) continue;
      const double a0 = std::remainder(std::atan2(y0, x0) - g.theta0_rad, two_pi);  // in [-pi, pi]
      const int i0 = std::max(0, static_cast<int>(std::floor((r - R - g.r_min) / dr)));
      const int i1 = std::min(nr - 1, static_cast<int>(std::floor((r + R - g.r_min) / dr)));
      for (int im = images ? -1 : 0; im <= (images ? 1 : 0); ++im) {
        const double c = std::cos(im * g.span_rad), sn = std::sin(im * g.span_rad);
        const double x = c * x0 - sn * y0, y = sn * x0 + c * y0;  // the image, rotated by im spans
        int j0 = 0, j1 = nc - 1;
        if (r > R) {
          // Angular window of the image from theta0, unwrapped.
          const double a = a0 + im * g.span_rad, half = std::asin(R / r);
          if (a + half < 0.0 || a - half >= g.span_rad) continue;
          j0 = std::max(0, static_cast<int>(std::floor((a - half) / dth)));
          j1 = std::min(nc - 1, static_cast<int>(std::floor((a + half) / dth)));
        }
        for (int i = i0; i <= i1; ++i) {
          const double rc = g.r_min + (i + 0.5) * dr;
          for (int j = j0; j <= j1; ++j) {
            const double tc = g.theta0_rad + (j + 0.5) * dth;
            const double ex = rc * std::cos(tc) - x, ey = rc * std::sin(tc) - y;
            const double d2 = ex * ex + ey * ey;
            if (d2 >= R2) continue;
            const std::size_t cell = static_cast<std::size_t>(i * nc + j);
            top[cell] = std::max(top[cell], p.z[k] + std::sqrt(R2 - d2));
          }
        }
      }
    }
  }
  ColumnSample s;
  s.r = g.centres();
  s.height.assign(static_cast<std::size_t>(nr), 0.0);
  s.mass.assign(static_cast<std::size_t>(nr), 0.0);
  s.mass_fraction.assign(static_cast<std::size_t>(nr), 0.0);
  for (int i = 0; i < nr; ++i) {
    double h = 0, m = 0;
    for (int j = 0; j < nc; ++j) {
      h += top[static_cast<std::size_t>(i * nc + j)];
      m += mass[static_cast<std::size_t>(i * nc + j)];
    }
    s.height[static_cast<std::size_t>(i)] = h / nc;
    s.mass[static_cast<std::size_t>(i)] = m / nc;
    s.total_mass += m;
  }
  double sum = 0;
  for (double m : s.mass) sum += m;
  if (sum > 0)
    for (int i = 0; i < nr; ++i)
      s.mass_fraction[static_cast<std::size_t>(i)] = s.mass[static_cast<std::size_t>(i)] / sum;
  return s;
}

namespace {
// Fit the points of one flank (indices idx, walking away from the apex) inside the height window.
LineFit fit_window(const std::vector<double>& r, const std::vector<double>& z,
                   const std::vector<std::size_t>& idx, double z_apex, double z_low, const FlankOptions& o) {
  const double drop = z_apex - z_low;
  std::vector<double> rr, zz;
  if (drop > 0)
    for (std::size_t k : idx) {
      const double f = (z_apex - z[k]) / drop;  // 0 at the apex, 1 at the lowest point
      if (f >= o.from && f <= o.to) {
        rr.push_back(r[k]);
        zz.push_back(z[k]);
      }
    }
  LineFit fit = fit_line(rr, zz);
  if (static_cast<int>(rr.size()) < o.min_points) fit.valid = false;
  return fit;
}
}  // namespace

FlankFit fit_flanks(const std::vector<double>& r, const std::vector<double>& z, double base_z,
                    const FlankOptions& o) {
  FlankFit f;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f.phi_in_deg = f.phi_out_deg = nan;
  const std::size_t n = std::min(r.size(), z.size());
  if (n == 0) return f;
  std::size_t apex = 0;
  for (std::size_t k = 1; k < n; ++k)
    if (z[k] > z[apex]) apex = k;
  f.r_apex_m = r[apex];
  f.packing_height_m = z[apex] - base_z;
  // Inner flank: from the apex towards the axis, down to the lowest point inside the apex.
  std::vector<std::size_t> in_idx, out_idx;
  double z_in_low = z[apex], z_out_low = z[apex];
  for (std::size_t k = apex + 1; k-- > 0;) {
    in_idx.push_back(k);
    z_in_low = std::min(z_in_low, z[k]);
  }
  for (std::size_t k = apex; k < n; ++k) {
    out_idx.push_back(k);
    z_out_low = std::min(z_out_low, z[k]);
  }
  // Only the monotone part next to the apex belongs to the flank: cut each side at its lowest point.
  auto cut_at_min = [&](std::vector<std::size_t>& idx) {
    std::size_t best = 0;
    for (std::size_t q = 0; q < idx.size(); ++q)
      if (z[idx[q]] < z[idx[best]]) best = q;
    idx.resize(best + 1);
  };
  cut_at_min(in_idx);
  cut_at_min(out_idx);
  f.inner = fit_window(r, z, in_idx, z[apex], z_in_low, o);
  f.outer = fit_window(r, z, out_idx, z[apex], z_out_low, o);
  if (f.inner.valid) f.phi_in_deg = core::rad_to_deg(std::atan(std::abs(f.inner.slope)));
  if (f.outer.valid) f.phi_out_deg = core::rad_to_deg(std::atan(std::abs(f.outer.slope)));
  return f;
}

}  // namespace stockline::dem::monitors
