#pragma once
// Chute and free-fall trajectories (spec growth-model.md section 1; Wu et al. 2024, Section 4.1 and Fig.
// 12a). The chute's geometry, tip, closed-form exit speed and release are core's (stockline/core/chute.hpp);
// this header adds the normal loads integrated along the chute and the flow lines below it.
//
// Along the rotating chute (per unit mass, l = distance along the chute from the pivot, alpha = inclination
// from the vertical):
//     v dv/dl = g cos(alpha) + omega^2 l sin^2(alpha) - mu N
//     N_b = g sin(alpha) - omega^2 l sin(alpha) cos(alpha)     (floor load)
//     N_s = 2 omega v sin(alpha)                               (Coriolis load on the side wall)
// NormalLoad chooses N: N_b (core's closed form), N_b + N_s, or sqrt(N_b^2 + N_s^2) (both by RK4 on v^2/2).
// Free fall without drag (default): x = rho + u_r t, y = u_t t, drop = w0 t + g t^2 / 2, R(t) = sqrt(x^2 +
// y^2). Optional quadratic gas drag a = g - k |v| v (k [1/m]) is integrated by RK4 into a dense table.
#include <limits>
#include <vector>

#include "stockline/core/chute.hpp"
#include "stockline/growth/stock_line.hpp"

namespace stockline::growth {

using core::kGravity;

enum class NormalLoad {
  kFloor,              // N = N_b (closed form)
  kFloorPlusCoriolis,  // N = N_b + N_s
  kMagnitude,  // N = sqrt(N_b^2 + N_s^2) (default: a trough chute, the burden rides where the load points)
};
const char* normal_load_name(NormalLoad n);

// core's chute (SI units) with the normal load of the exit-speed integration.
struct Chute : core::Chute {
  NormalLoad normal_load = NormalLoad::kMagnitude;
  int ode_steps = 400;  // RK4 steps along the chute for the ODE forms
  double gravity = kGravity;
};

// Exit speed v_c by the closed form (N = N_b). PhysicsFailure if v_c^2 <= 0 (the burden stops on the chute).
double chute_exit_speed_closed_form(const Chute& c);
// Exit speed by RK4 on u = v^2/2 over l in [0, L] with the given normal load. PhysicsFailure if the burden
// stops.
double chute_exit_speed_ode(const Chute& c, NormalLoad load);
// The chute's own choice: closed form for kFloor, ODE otherwise.
double chute_exit_speed(const Chute& c);

// Initial state of one flow line at release.
struct Release {
  double r0 = 0.0, z0 = 0.0;  // release radius and height [m]
  double u_r = 0.0;           // radial velocity [m/s]
  double u_down = 0.0;        // downward velocity [m/s] (>= 0)
  double u_t = 0.0;           // tangential velocity [m/s]
};
// Release of a flow line at the chute tip: `layer_offset_m` above the chute floor (along the floor normal,
// which points up and outwards), speed v_c * speed_factor along the chute.
Release release_at_tip(const Chute& c, double v_c, double layer_offset_m = 0.0, double speed_factor = 1.0);

struct Drag {
  bool on = false;                 // off by default (the seed's choice)
  double coefficient_per_m = 0.0;  // k in a = g - k |v| v
};

// One flow line from the chute tip down: radius and height as functions of time, its inverse r(z), and the
// first intersection with a stock line. An optional clip radius (the throat wall) bounds r(z).
class FlowLine {
 public:
  // z_lowest: the lowest height the line must reach (only used to size the drag table).
  FlowLine(const Release& rel, Drag drag = {}, double gravity = kGravity, double z_lowest = -1.0);

  double radius_at_time(double t) const;
  double height_at_time(double t) const;
  // Time at which the line is at height z (z <= release height). PhysicsFailure above the release.
  double time_at_height(double z) const;
  // r(z), clipped at the clip radius.
  double radius_at_height(double z) const;
  double release_z() const { return rel_.z0; }
  const Release& release() const { return rel_; }
  void set_clip_radius(double r) { clip_ = r; }
  // A constant radial shift of the whole line (used for DEM edges beyond the reach of a speed change).
  void set_radial_shift(double dr) { shift_ = dr; }
  double radial_shift() const { return shift_; }
  double clip_radius() const { return clip_; }

  struct Hit {
    double r = 0.0, z = 0.0, t = 0.0;
    bool outside = false;  // the line reached `wall_radius` above the stock line
  };
  // First crossing of the line with the stock line (bracketed by marching in t, then bisection to 1e-12 s).
  // If the line reaches wall_radius above the stock line first, outside = true and (r, z) is where it meets
  // the wall.
  Hit intersect(const StockLine& s, double wall_radius) const;

  // Points along the line from release down to height z_bottom (for output and figures).
  void sample(std::size_t n, double z_bottom, std::vector<double>& r, std::vector<double>& z) const;

 private:
  Release rel_;
  Drag drag_;
  double g_;
  double clip_ = std::numeric_limits<double>::infinity();
  double shift_ = 0.0;
  // drag table
  std::vector<double> tt_, rr_, zz_;
  void table_index(double t, std::size_t& i, double& w) const;
};

}  // namespace stockline::growth
