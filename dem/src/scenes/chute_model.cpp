#include "stockline/dem/scenes/chute_model.hpp"

#include <cmath>
#include <sstream>

#include "stockline/core/errors.hpp"
#include "stockline/core/units.hpp"

namespace stockline::dem::scenes {

ChuteExit chute_exit(const ChuteGeometry& g, double gravity) {
  const double v2 = g.exit_speed_sq(gravity);
  if (!(v2 > 0)) {
    std::ostringstream m;
    m << "the chute model gives no exit speed (v_c^2 = " << v2 << " m2/s2) at inclination "
      << core::rad_to_deg(g.inclination_rad) << " deg with friction " << g.friction
      << ": the burden would stay on the chute";
    throw core::InputError(m.str());
  }
  ChuteExit e;
  e.v_c = std::sqrt(v2);
  const core::ChuteRelease r = g.release(e.v_c);
  e.rho_t = r.r_m;
  e.z_t = r.z_m;
  e.u_r = r.u_r;
  e.w_down = r.u_down;
  e.u_t = r.u_t;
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
