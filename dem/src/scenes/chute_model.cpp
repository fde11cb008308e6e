#include "stockline/dem/scenes/chute_model.hpp"

#include <cmath>
#include <sstream>

#include "stockline/core/errors.hpp"

namespace stockline::dem::scenes {

ChuteExit chute_exit(const ChuteGeometry& g, double gravity) {
  const double a = g.inclination_rad, L = g.length_m, mu = g.friction, w = g.omega_rad_per_s;
  const double sa = std::sin(a), ca = std::cos(a);
  const double v2 = g.entry_speed_m_per_s * g.entry_speed_m_per_s + 2.0 * gravity * L * (ca - mu * sa) +
                    w * w * L * L * sa * (sa + mu * ca);
  if (!(v2 > 0)) {
    std::ostringstream m;
    m << "the chute model gives no exit speed (v_c^2 = " << v2 << " m2/s2) at inclination "
      << a * 180.0 / 3.141592653589793 << " deg with friction " << mu
      << ": the burden would stay on the chute";
    throw core::InputError(m.str());
  }
  ChuteExit e;
  e.v_c = std::sqrt(v2);
  e.rho_t = L * sa - g.floor_offset_m * ca;
  e.z_t = g.pivot_z_m - L * ca - g.floor_offset_m * sa;
  e.u_r = e.v_c * sa;
  e.w_down = e.v_c * ca;
  e.u_t = w * e.rho_t;
  return e;
}

double landing_radius_on_plane(const ChuteExit& e, double plane_z, double gravity) {
  const double h = e.z_t - plane_z;  // drop, > 0
  if (!(h > 0)) return e.rho_t;
  // h = w t + g t^2 / 2
  const double t = (-e.w_down + std::sqrt(e.w_down * e.w_down + 2.0 * gravity * h)) / gravity;
  return std::hypot(e.rho_t + e.u_r * t, e.u_t * t);
}

}  // namespace stockline::dem::scenes
