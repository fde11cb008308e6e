#pragma once
// The rotating chute of a bell-less top, in SI units: its geometry, the closed-form exit speed and where and
// how the burden leaves its tip (spec growth-model.md section 1; Wu et al. 2024, Section 4.1). The DEM scenes
// (a particle source at the tip, the chute mesh) and the growth model (the three flow lines) both use it.
//
// alpha is the inclination from the vertical, L the length from the pivot to the tip, e the offset of the
// chute floor below the line through the pivot (perpendicular to it), z_p the pivot height, omega the
// rotation speed, mu the burden-chute friction, v0 the speed along the chute at the pivot. In (r, z):
//   tip radius   rho_t = L sin(alpha) - e cos(alpha)
//   tip height   z_t   = z_p - L cos(alpha) - e sin(alpha)
//   exit speed   v_c^2 = v0^2 + 2 g L (cos a - mu sin a) + omega^2 L^2 sin a (sin a + mu cos a)
//                (floor load N_b only; growth/ also integrates other normal loads along the chute)
//   release      radial v sin(alpha), downward v cos(alpha), tangential omega r (r: the release radius)
// A layer `d` above the floor is released at (rho_t + d cos a, z_t + d sin a): the floor normal points up
// and outwards.

namespace stockline::core {

inline constexpr double kGravity = 9.81;  // m/s^2, the gravity of every model in the tree

struct ChuteRelease {
  double r_m = 0.0, z_m = 0.0;  // release radius and height, m
  double u_r = 0.0;             // radial velocity, m/s
  double u_down = 0.0;          // downward velocity (>= 0), m/s
  double u_t = 0.0;             // tangential velocity, m/s
};

struct Chute {
  double length_m = 0.2593;          // L (seed Table 1: 259.3 mm)
  double inclination_rad = 0.6109;   // alpha from the vertical (35 deg)
  double floor_offset_m = 0.0;       // e
  double pivot_z_m = 0.3793;         // z_p: pivot height above z = 0, m
  double omega_rad_per_s = 0.8378;   // rotation speed (8 rpm)
  double friction = 0.5;             // mu between burden and chute
  double entry_speed_m_per_s = 0.0;  // v0 at the pivot, along the chute

  double tip_radius_m() const;  // rho_t
  double tip_z_m() const;       // z_t, the floor at the tip
  // v_c^2 of the closed form; <= 0 means the burden stays on the chute.
  double exit_speed_sq(double gravity = kGravity) const;
  // Release of the layer `layer_offset_m` above the floor with speed v along the chute.
  ChuteRelease release(double v, double layer_offset_m = 0.0) const;
  // One revolution, s.
  double rotation_period_s() const;
};

}  // namespace stockline::core
