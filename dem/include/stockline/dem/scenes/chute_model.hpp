#pragma once
// The chute of the DEM scenes: core's chute model (stockline/core/chute.hpp: tip, closed-form exit speed,
// release velocity, SI units) with the trough's cross-section for the chute mesh. The scenes replace feeding
// pipe + chute by a particle source at the tip (feed.mode = source) or mesh the trough (feed.mode = chute).
#include "stockline/core/chute.hpp"

namespace stockline::dem::scenes {

struct ChuteGeometry : core::Chute {
  double width_m = 0.06;        // trough width (feed.mode = chute), m
  double side_height_m = 0.03;  // trough side-wall height (feed.mode = chute), m
};

// The burden as it leaves the tip (floor layer, full exit speed).
struct ChuteExit {
  double v_c = 0.0;     // exit speed along the chute, m/s
  double rho_t = 0.0;   // release radius, m
  double z_t = 0.0;     // release height, m
  double u_r = 0.0;     // radial velocity, m/s
  double u_t = 0.0;     // tangential velocity (omega rho_t), m/s
  double w_down = 0.0;  // downward velocity, m/s
};

// Throws core::InputError when the chute cannot deliver (v_c^2 <= 0: the burden stays on the chute).
ChuteExit chute_exit(const ChuteGeometry& g, double gravity = core::kGravity);

// Landing radius on the horizontal plane z = plane_z (below the tip), free fall without drag.
double landing_radius_on_plane(const ChuteExit& e, double plane_z, double gravity = core::kGravity);

}  // namespace stockline::dem::scenes
