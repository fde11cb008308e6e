// core's chute model: the tip at the two ends of the inclination range, the closed form against the
// frictionless incline, and the release velocity.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "stockline/core/chute.hpp"
#include "stockline/core/units.hpp"

using namespace stockline;

TEST(Chute, TipAtVerticalAndHorizontal) {
  core::Chute c;
  c.length_m = 0.3;
  c.floor_offset_m = 0.02;
  c.pivot_z_m = 1.0;
  c.inclination_rad = 0.0;  // hanging straight down: the floor is e to the side of the axis
  EXPECT_NEAR(c.tip_radius_m(), -0.02, 1e-15);
  EXPECT_NEAR(c.tip_z_m(), 0.7, 1e-15);
  c.inclination_rad = std::numbers::pi / 2;  // horizontal: the floor is e below the pivot line
  EXPECT_NEAR(c.tip_radius_m(), 0.3, 1e-15);
  EXPECT_NEAR(c.tip_z_m(), 0.98, 1e-15);
}

TEST(Chute, ClosedFormIsTheFrictionlessInclineWithoutRotation) {
  core::Chute c;
  c.inclination_rad = core::deg_to_rad(35.0);
  c.omega_rad_per_s = 0.0;
  c.friction = 0.0;
  c.entry_speed_m_per_s = 0.5;
  // v^2 = v0^2 + 2 g (drop along the chute) with drop L cos a.
  EXPECT_NEAR(c.exit_speed_sq(), 0.25 + 2.0 * core::kGravity * c.length_m * std::cos(c.inclination_rad),
              1e-14);
  // Friction that exactly cancels gravity along the chute (mu = cot a): only v0 remains.
  c.friction = 1.0 / std::tan(c.inclination_rad);
  EXPECT_NEAR(c.exit_speed_sq(), 0.25, 1e-14);
  // Rotation adds omega^2 L^2 sin a (sin a + mu cos a).
  c.friction = 0.0;
  const double still = c.exit_speed_sq();
  c.omega_rad_per_s = 2.0;
  const double sa = std::sin(c.inclination_rad);
  EXPECT_NEAR(c.exit_speed_sq() - still, 4.0 * c.length_m * c.length_m * sa * sa, 1e-14);
}

TEST(Chute, ReleaseVelocityAndLayerOffset) {
  core::Chute c;
  c.inclination_rad = core::deg_to_rad(40.0);
  c.omega_rad_per_s = core::rpm_to_rad_per_s(8.0);
  const double a = c.inclination_rad;
  const core::ChuteRelease r = c.release(2.0, 0.01);
  EXPECT_NEAR(r.r_m, c.tip_radius_m() + 0.01 * std::cos(a), 1e-15);
  EXPECT_NEAR(r.z_m, c.tip_z_m() + 0.01 * std::sin(a), 1e-15);
  EXPECT_NEAR(std::hypot(r.u_r, r.u_down), 2.0, 1e-15);  // along the chute
  EXPECT_NEAR(r.u_r / r.u_down, std::tan(a), 1e-14);
  EXPECT_NEAR(r.u_t, c.omega_rad_per_s * r.r_m, 1e-15);
  EXPECT_NEAR(c.rotation_period_s(), 7.5, 1e-15);  // 8 rpm
}
