#pragma once
// Closed-form exit of a rotating chute, used by the scenes to replace feeding pipe + chute by a particle
// source at the chute tip (growth-model.md section 1, floor load N_b only):
//   v_c^2 = v0^2 + 2 g L (cos a - mu sin a) + omega^2 L^2 sin a (sin a + mu cos a)
// with a the inclination from the vertical, L the chute length, mu the burden-chute friction, omega the
// rotation speed. Release radius rho_t = L sin a - e cos a (e: floor offset from the pivot); release
// velocity radial v_c sin a, downward v_c cos a, tangential omega rho_t. Free fall without drag.
// The growth module (issue 6) owns the full trajectory model; this local copy keeps dem/ independent of it.

namespace stockline::dem::scenes {

struct ChuteGeometry {
  double length_m = 0.2593;          // L (seed Table 1: 259.3 mm)
  double inclination_rad = 0.6109;   // a, from the vertical (seed theta_ch)
  double omega_rad_per_s = 0.8378;   // 2 pi n / 60 (seed: 8 rpm)
  double friction = 0.50;            // mu between burden and chute (default: coke-wall mu_s)
  double floor_offset_m = 0.0;       // e
  double pivot_z_m = 0.12;           // pivot height above z = 0 (initial stock surface), m
  double entry_speed_m_per_s = 0.0;  // v0 at the chute entry (along the chute), m/s
  double width_m = 0.06;             // trough width (feed.mode = chute), m
  double side_height_m = 0.03;       // trough side-wall height (feed.mode = chute), m
};

struct ChuteExit {
  double v_c = 0.0;     // exit speed along the chute, m/s
  double rho_t = 0.0;   // release radius, m
  double z_t = 0.0;     // release height (pivot_z - L cos a - e sin a), m
  double u_r = 0.0;     // radial velocity, m/s
  double u_t = 0.0;     // tangential velocity (omega rho_t), m/s
  double w_down = 0.0;  // downward velocity, m/s
};

// Throws core::InputError when the chute cannot deliver (v_c^2 <= 0: the burden stays on the chute).
ChuteExit chute_exit(const ChuteGeometry& g, double gravity = 9.81);

// Landing radius on the horizontal plane z = plane_z (below the tip), free fall without drag.
double landing_radius_on_plane(const ChuteExit& e, double plane_z, double gravity = 9.81);

}  // namespace stockline::dem::scenes
