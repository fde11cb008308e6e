#include "stockline/growth/trajectory.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "stockline/core/errors.hpp"
#include "stockline/core/roots.hpp"
#include "stockline/core/units.hpp"

namespace stockline::growth {

const char* normal_load_name(NormalLoad n) {
  switch (n) {
    case NormalLoad::kFloor:
      return "floor";
    case NormalLoad::kFloorPlusCoriolis:
      return "floor-plus-coriolis";
    case NormalLoad::kMagnitude:
      return "magnitude";
  }
  return "?";
}

namespace {
[[noreturn]] void burden_stops(const Chute& c, double l) {
  std::ostringstream m;
  m << "the burden stops on the chute at l = " << l << " m of L = " << c.length_m << " m (friction "
    << c.friction << " too high for the inclination " << core::rad_to_deg(c.inclination_rad)
    << " deg from the vertical)";
  throw core::PhysicsFailure(m.str());
}
}  // namespace

double chute_exit_speed_closed_form(const Chute& c) {
  const double v2 = c.exit_speed_sq(c.gravity);
  if (!(v2 > 0.0)) burden_stops(c, c.length_m);
  return std::sqrt(v2);
}

double chute_exit_speed_ode(const Chute& c, NormalLoad load) {
  const double a = c.inclination_rad, L = c.length_m, mu = c.friction, w = c.omega_rad_per_s, g = c.gravity;
  const double sa = std::sin(a), ca = std::cos(a);
  // du/dl with u = v^2 / 2 (v du/dl form avoids the 1/v singularity at v0 = 0).
  auto rhs = [&](double l, double u) {
    const double v = std::sqrt(std::max(2.0 * u, 0.0));
    const double nb = g * sa - w * w * l * sa * ca;
    const double ns = 2.0 * w * v * sa;
    double n = nb;
    if (load == NormalLoad::kFloorPlusCoriolis) n = nb + ns;
    if (load == NormalLoad::kMagnitude) n = std::sqrt(nb * nb + ns * ns);
    return g * ca + w * w * l * sa * sa - mu * n;
  };
  const int steps = std::max(c.ode_steps, 1);
  const double h = L / steps;
  double u = 0.5 * c.entry_speed_m_per_s * c.entry_speed_m_per_s;
  for (int i = 0; i < steps; ++i) {
    const double l = i * h;
    const double k1 = rhs(l, u);
    const double k2 = rhs(l + 0.5 * h, u + 0.5 * h * k1);
    const double k3 = rhs(l + 0.5 * h, u + 0.5 * h * k2);
    const double k4 = rhs(l + h, u + h * k3);
    u += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if (!(u > 0.0)) burden_stops(c, l + h);
  }
  return std::sqrt(2.0 * u);
}

double chute_exit_speed(const Chute& c) {
  return c.normal_load == NormalLoad::kFloor ? chute_exit_speed_closed_form(c)
                                             : chute_exit_speed_ode(c, c.normal_load);
}

Release release_at_tip(const Chute& c, double v_c, double layer_offset_m, double speed_factor) {
  const core::ChuteRelease r = c.release(v_c * speed_factor, layer_offset_m);
  return {r.r_m, r.z_m, r.u_r, r.u_down, r.u_t};
}

FlowLine::FlowLine(const Release& rel, Drag drag, double gravity, double z_lowest)
    : rel_(rel), drag_(drag), g_(gravity) {
  if (!drag_.on || drag_.coefficient_per_m <= 0.0) {
    drag_.on = false;
    return;
  }
  // RK4 in Cartesian (x, y, z) with a = (0, 0, -g) - k |v| v, until below z_lowest.
  using V6 = std::array<double, 6>;
  auto f = [&](const V6& s) {
    const double sp = std::sqrt(s[3] * s[3] + s[4] * s[4] + s[5] * s[5]);
    const double k = drag_.coefficient_per_m * sp;
    return V6{s[3], s[4], s[5], -k * s[3], -k * s[4], -g_ - k * s[5]};
  };
  V6 s{rel.r0, 0.0, rel.z0, rel.u_r, rel.u_t, -rel.u_down};
  const double dt = 1e-4;
  double t = 0.0;
  tt_.push_back(0.0), rr_.push_back(rel.r0), zz_.push_back(rel.z0);
  const double z_stop = std::min(z_lowest, rel.z0) - 0.05;
  while (s[2] > z_stop && tt_.size() < 2000000) {
    const V6 k1 = f(s);
    V6 tmp;
    for (int i = 0; i < 6; ++i) tmp[i] = s[i] + 0.5 * dt * k1[i];
    const V6 k2 = f(tmp);
    for (int i = 0; i < 6; ++i) tmp[i] = s[i] + 0.5 * dt * k2[i];
    const V6 k3 = f(tmp);
    for (int i = 0; i < 6; ++i) tmp[i] = s[i] + dt * k3[i];
    const V6 k4 = f(tmp);
    for (int i = 0; i < 6; ++i) s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    t += dt;
    tt_.push_back(t), rr_.push_back(std::hypot(s[0], s[1])), zz_.push_back(s[2]);
  }
}

void FlowLine::table_index(double t, std::size_t& i, double& w) const {
  const double dt = tt_[1] - tt_[0];
  const double x = std::clamp(t / dt, 0.0, static_cast<double>(tt_.size() - 1));
  i = std::min(static_cast<std::size_t>(x), tt_.size() - 2);
  w = x - static_cast<double>(i);
}

double FlowLine::radius_at_time(double t) const {
  if (drag_.on) {
    std::size_t i;
    double w;
    table_index(t, i, w);
    return rr_[i] + w * (rr_[i + 1] - rr_[i]) + shift_;
  }
  return std::hypot(rel_.r0 + rel_.u_r * t, rel_.u_t * t) + shift_;
}

double FlowLine::height_at_time(double t) const {
  if (drag_.on) {
    std::size_t i;
    double w;
    table_index(t, i, w);
    return zz_[i] + w * (zz_[i + 1] - zz_[i]);
  }
  return rel_.z0 - rel_.u_down * t - 0.5 * g_ * t * t;
}

double FlowLine::time_at_height(double z) const {
  const double drop = rel_.z0 - z;
  if (drop < -1e-12) {
    std::ostringstream m;
    m << "a heap point at z = " << z << " m is above the chute tip (release at z = " << rel_.z0
      << " m): the heap has reached the chute";
    throw core::PhysicsFailure(m.str());
  }
  if (drop <= 0.0) return 0.0;
  if (drag_.on) {
    if (z < zz_.back()) throw core::PhysicsFailure("flow line table too short for z = " + std::to_string(z));
    // zz_ is strictly decreasing.
    auto it = std::lower_bound(zz_.begin(), zz_.end(), z, [](double a, double b) { return a > b; });
    const std::size_t j = std::max<std::size_t>(1, static_cast<std::size_t>(it - zz_.begin()));
    const double w = (zz_[j - 1] - z) / (zz_[j - 1] - zz_[j]);
    return tt_[j - 1] + w * (tt_[j] - tt_[j - 1]);
  }
  const double w0 = rel_.u_down;
  // Root of g t^2 / 2 + w0 t - drop = 0 in the cancellation-free form.
  return 2.0 * drop / (w0 + std::sqrt(w0 * w0 + 2.0 * g_ * drop));
}

double FlowLine::radius_at_height(double z) const {
  return std::min(radius_at_time(time_at_height(z)), clip_);
}

FlowLine::Hit FlowLine::intersect(const StockLine& s, double wall_radius) const {
  auto f = [&](double t) { return height_at_time(t) - s.height_at(radius_at_time(t)); };
  auto above_stock = [&](double t) { return f(t) > 0.0; };
  Hit h;
  if (f(0.0) <= 0.0) {
    std::ostringstream m;
    m << "the chute tip (r = " << rel_.r0 << " m, z = " << rel_.z0 << " m) is at or below the stock line";
    throw core::PhysicsFailure(m.str());
  }
  // End of the search: below the lowest point of the stock line, or at the wall.
  const double z_min = *std::min_element(s.z.begin(), s.z.end());
  double t_end = time_at_height(z_min - 1e-6);
  const int n = 512;
  double t0 = 0.0;
  for (int i = 1; i <= n; ++i) {
    const double t1 = t_end * i / n;
    const double r1 = radius_at_time(t1);
    if (r1 > wall_radius) {
      // Reaches the wall between t0 and t1: locate the wall crossing, check whether the stock line is met
      // first.
      const double b =
          core::bisect([&](double t) { return !(radius_at_time(t) > wall_radius); }, t0, t1, 100).hi;
      if (f(b) > 0.0) {
        h.outside = true;
        h.t = b;
        h.r = wall_radius;
        h.z = height_at_time(b);
        return h;
      }
      // Otherwise the crossing lies before the wall: bisect on [t0, b].
      const double hi = core::bisect(above_stock, t0, b, 200, 1e-13).hi;
      h.t = hi, h.r = radius_at_time(hi), h.z = height_at_time(hi);
      return h;
    }
    const double f1 = f(t1);
    if (f1 <= 0.0) {
      const double hi = core::bisect(above_stock, t0, t1, 200, 1e-13).hi;
      h.t = hi, h.r = radius_at_time(hi), h.z = height_at_time(hi);
      return h;
    }
    t0 = t1;
  }
  throw core::PhysicsFailure("flow line does not meet the stock line (internal search failed)");
}

void FlowLine::sample(std::size_t n, double z_bottom, std::vector<double>& r, std::vector<double>& z) const {
  r.clear(), z.clear();
  const double t_end = time_at_height(std::min(z_bottom, rel_.z0));
  for (std::size_t i = 0; i < n; ++i) {
    const double t = t_end * static_cast<double>(i) / static_cast<double>(std::max<std::size_t>(n - 1, 1));
    r.push_back(std::min(radius_at_time(t), clip_));
    z.push_back(height_at_time(t));
  }
}

}  // namespace stockline::growth
