#pragma once
// Angles and rotation speeds: the one conversion between the units of the configs and files (deg, rpm) and
// the SI units the code computes in (rad, rad/s). Every conversion in the tree goes through these, so that
// the same angle gives the same bits everywhere.
#include <numbers>

namespace stockline::core {

inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;

// deg -> rad: deg * (pi / 180).
constexpr double deg_to_rad(double deg) { return deg * kRadPerDeg; }
// rad -> deg: rad * 180 / pi (in that order).
constexpr double rad_to_deg(double rad) { return rad * 180.0 / std::numbers::pi; }
// rpm -> rad/s: 2 pi n / 60.
constexpr double rpm_to_rad_per_s(double rpm) { return 2.0 * std::numbers::pi * rpm / 60.0; }
// rad/s -> rpm: omega * 60 / (2 pi).
constexpr double rad_per_s_to_rpm(double omega) { return omega * 60.0 / (2.0 * std::numbers::pi); }

}  // namespace stockline::core
