#include "stockline/core/chute.hpp"

#include <cmath>
#include <numbers>

namespace stockline::core {

double Chute::tip_radius_m() const {
  return length_m * std::sin(inclination_rad) - floor_offset_m * std::cos(inclination_rad);
}

double Chute::tip_z_m() const {
  return pivot_z_m - length_m * std::cos(inclination_rad) - floor_offset_m * std::sin(inclination_rad);
}

double Chute::exit_speed_sq(double gravity) const {
  const double a = inclination_rad, L = length_m, mu = friction, w = omega_rad_per_s;
  const double sa = std::sin(a), ca = std::cos(a);
  return entry_speed_m_per_s * entry_speed_m_per_s + 2.0 * gravity * L * (ca - mu * sa) +
         w * w * L * L * sa * (sa + mu * ca);
}

ChuteRelease Chute::release(double v, double layer_offset_m) const {
  const double sa = std::sin(inclination_rad), ca = std::cos(inclination_rad);
  ChuteRelease r;
  r.r_m = tip_radius_m() + layer_offset_m * ca;
  r.z_m = tip_z_m() + layer_offset_m * sa;
  r.u_r = v * sa;
  r.u_down = v * ca;
  r.u_t = omega_rad_per_s * r.r_m;
  return r;
}

double Chute::rotation_period_s() const { return 2.0 * std::numbers::pi / omega_rad_per_s; }

}  // namespace stockline::core
