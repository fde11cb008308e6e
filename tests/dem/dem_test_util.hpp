#pragma once
#include <cmath>
#include <numbers>

#include "stockline/dem/simulation.hpp"

namespace stockline::dem::test {

inline double sphere_mass(double r, double rho) { return rho * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

// Hertz analytic values for an elastic impact at relative speed v.
inline double hertz_contact_time(double m_eff, double r_eff, double y_star, double v) {
  // t_c = 2.868 (m*^2 / (R* Y*^2 v))^(1/5) (Johnson 1985, with F = 4/3 Y* sqrt(R*) d^1.5).
  return 2.868 * std::pow(m_eff * m_eff / (r_eff * y_star * y_star * v), 0.2);
}
inline double hertz_max_overlap(double m_eff, double r_eff, double y_star, double v) {
  return std::pow(15.0 * m_eff * v * v / (16.0 * y_star * std::sqrt(r_eff)), 0.4);
}

inline SimulationSettings quiet_settings(ContactModel m, double dt) {
  SimulationSettings s;
  s.model = m;
  s.gravity = {0, 0, 0};
  s.dt_s = dt;
  s.health.check_energy = false;
  return s;
}

// An open box of planes: the floor z = 0 and four side walls at x, y = +-half_width (added in that order,
// so the wall indices are floor 0, x- 1, x+ 2, y- 3, y+ 4).
inline void add_box_walls(Simulation& sim, double half_width, MaterialId m) {
  const double L = half_width;
  sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), m, "floor"});
  sim.add_wall({PlaneWall{{-L, 0, 0}, {1, 0, 0}}, Motion::fixed(), m, "x-"});
  sim.add_wall({PlaneWall{{L, 0, 0}, {-1, 0, 0}}, Motion::fixed(), m, "x+"});
  sim.add_wall({PlaneWall{{0, -L, 0}, {0, 1, 0}}, Motion::fixed(), m, "y-"});
  sim.add_wall({PlaneWall{{0, L, 0}, {0, -1, 0}}, Motion::fixed(), m, "y+"});
}

}  // namespace stockline::dem::test
