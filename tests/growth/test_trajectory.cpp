// Chute and free-fall trajectories: the limits the spec names (growth-model.md section 1).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "stockline/core/errors.hpp"
#include "stockline/core/units.hpp"
#include "stockline/growth/trajectory.hpp"

using namespace stockline;
using namespace stockline::growth;

namespace {

Chute seed_chute(double alpha_deg) {
  Chute c;
  c.length_m = 0.2593;
  c.omega_rad_per_s = core::rpm_to_rad_per_s(8.0);
  c.friction = 0.5;
  c.entry_speed_m_per_s = 0.4;
  c.inclination_rad = core::deg_to_rad(alpha_deg);
  c.pivot_z_m = 0.3793;
  c.floor_offset_m = 0.01;
  return c;
}
}  // namespace

TEST(Trajectory, NoRotationNoFrictionIsPlainProjectileMotion) {
  Chute c = seed_chute(35.0);
  c.omega_rad_per_s = 0.0;
  c.friction = 0.0;
  const double a = c.inclination_rad, L = c.length_m;
  // Sliding without friction down an incline of length L: v^2 = v0^2 + 2 g L cos(a) (the chute drops L cos
  // a).
  const double v = std::sqrt(0.16 + 2.0 * kGravity * L * std::cos(a));
  for (NormalLoad n : {NormalLoad::kFloor, NormalLoad::kFloorPlusCoriolis, NormalLoad::kMagnitude}) {
    EXPECT_NEAR(chute_exit_speed_ode(c, n), v, 1e-9 * v) << normal_load_name(n);
  }
  EXPECT_NEAR(chute_exit_speed_closed_form(c), v, 1e-12 * v);
  const Release rel = release_at_tip(c, v);
  EXPECT_EQ(rel.u_t, 0.0);
  FlowLine line(rel);
  // Projectile: r(t) = r0 + v sin(a) t, z(t) = z0 - v cos(a) t - g t^2 / 2. Landing on the flat plane z = 0:
  const double w0 = v * std::cos(a), z0 = rel.z0;
  const double t = (-w0 + std::sqrt(w0 * w0 + 2.0 * kGravity * z0)) / kGravity;
  const double r_land = rel.r0 + v * std::sin(a) * t;
  const auto hit = line.intersect(StockLine::flat(1.0, 1001), 1.0);
  EXPECT_FALSE(hit.outside);
  EXPECT_NEAR(hit.t, t, 1e-10);
  EXPECT_NEAR(hit.r, r_land, 1e-10);
  EXPECT_NEAR(hit.z, 0.0, 1e-10);
  // The path is the parabola z(r) of projectile motion.
  for (double zq : {0.02, 0.05, 0.1}) {
    const double tq = (-w0 + std::sqrt(w0 * w0 + 2.0 * kGravity * (z0 - zq))) / kGravity;
    EXPECT_NEAR(line.radius_at_height(zq), rel.r0 + v * std::sin(a) * tq, 1e-12);
  }
  // The tip geometry: rho_t = L sin a - e cos a, z_tip = z_p - L cos a - e sin a.
  EXPECT_NEAR(rel.r0, L * std::sin(a) - 0.01 * std::cos(a), 1e-15);
  EXPECT_NEAR(rel.z0, 0.3793 - L * std::cos(a) - 0.01 * std::sin(a), 1e-15);
}

TEST(Trajectory, ClosedFormEqualsIntegratedOdeForFloorLoad) {
  for (double alpha : {10.0, 25.0, 35.0, 45.0}) {
    for (double rpm : {0.0, 8.0, 30.0}) {
      Chute c = seed_chute(alpha);
      c.omega_rad_per_s = core::rpm_to_rad_per_s(rpm);
      c.ode_steps = 400;
      const double cf = chute_exit_speed_closed_form(c);
      EXPECT_NEAR(chute_exit_speed_ode(c, NormalLoad::kFloor), cf, 1e-9 * cf)
          << alpha << " deg " << rpm << " rpm";
    }
  }
  // The Coriolis load adds friction: N_b + N_s >= sqrt(N_b^2 + N_s^2) >= N_b, so the speeds order the other
  // way.
  Chute c = seed_chute(35.0);
  c.omega_rad_per_s = core::rpm_to_rad_per_s(30.0);
  const double vf = chute_exit_speed_ode(c, NormalLoad::kFloor),
               vm = chute_exit_speed_ode(c, NormalLoad::kMagnitude),
               vs = chute_exit_speed_ode(c, NormalLoad::kFloorPlusCoriolis);
  EXPECT_GT(vf, vm);
  EXPECT_GT(vm, vs);
}

TEST(Trajectory, FroudeScalingLeavesRadiusOverLengthUnchanged) {
  // L and all heights x k, omega / sqrt(k), speeds x sqrt(k): every length of the path scales with k.
  for (NormalLoad n : {NormalLoad::kFloor, NormalLoad::kMagnitude, NormalLoad::kFloorPlusCoriolis}) {
    Chute c = seed_chute(35.0);
    c.normal_load = n;
    c.omega_rad_per_s = core::rpm_to_rad_per_s(20.0);
    const StockLine bed = [] {
      StockLine s = StockLine::flat(0.3, 301);
      for (std::size_t i = 0; i < s.size(); ++i) s.z[i] = 0.04 * std::sin(20.0 * s.r[i]);
      return s;
    }();
    const double v = chute_exit_speed(c);
    const auto hit = FlowLine(release_at_tip(c, v)).intersect(bed, 0.3);
    for (double k : {15.0, 0.25}) {
      Chute s = c;
      s.length_m *= k, s.floor_offset_m *= k, s.pivot_z_m *= k;
      s.omega_rad_per_s /= std::sqrt(k);
      s.entry_speed_m_per_s *= std::sqrt(k);
      StockLine sbed = bed;
      for (std::size_t i = 0; i < sbed.size(); ++i) sbed.r[i] *= k, sbed.z[i] *= k;
      sbed.refresh();
      const double vs = chute_exit_speed(s);
      EXPECT_NEAR(vs, v * std::sqrt(k), 1e-9 * vs);
      const auto h = FlowLine(release_at_tip(s, vs)).intersect(sbed, 0.3 * k);
      EXPECT_NEAR(h.r / s.length_m, hit.r / c.length_m, 1e-9) << normal_load_name(n) << " k = " << k;
      EXPECT_NEAR(h.z / s.length_m, hit.z / c.length_m, 1e-9);
    }
  }
}

TEST(Trajectory, RotationAddsTangentialSpeedAndReachesFurther) {
  Chute c = seed_chute(35.0);
  const double v = chute_exit_speed(c);
  const Release rel = release_at_tip(c, v);
  EXPECT_NEAR(rel.u_t, c.omega_rad_per_s * rel.r0, 1e-15);
  FlowLine rot(rel);
  Release still = rel;
  still.u_t = 0.0;
  FlowLine no(still);
  const StockLine bed = StockLine::flat(0.3, 301);
  EXPECT_GT(rot.intersect(bed, 0.3).r, no.intersect(bed, 0.3).r);
  // R(t) = sqrt(x^2 + y^2) exactly.
  const double t = 0.05;
  EXPECT_NEAR(rot.radius_at_time(t), std::hypot(rel.r0 + rel.u_r * t, rel.u_t * t), 1e-15);
}

TEST(Trajectory, DragIsOffByDefaultAndShortensTheThrow) {
  Chute c = seed_chute(35.0);
  const Release rel = release_at_tip(c, chute_exit_speed(c));
  const StockLine bed = StockLine::flat(0.3, 301);
  const double r0 = FlowLine(rel).intersect(bed, 0.3).r;
  // A vanishing drag coefficient reproduces the drag-free path (the RK4 table is that accurate).
  EXPECT_NEAR(FlowLine(rel, Drag{true, 1e-9}).intersect(bed, 0.3).r, r0, 1e-7);
  const double rd = FlowLine(rel, Drag{true, 2.0}).intersect(bed, 0.3).r;
  EXPECT_LT(rd, r0);
  EXPECT_GT(rd, rel.r0);
}

TEST(Trajectory, MeetsTheActualStockLineNotAPlane) {
  Chute c = seed_chute(35.0);
  const Release rel = release_at_tip(c, chute_exit_speed(c));
  FlowLine line(rel);
  StockLine bed = StockLine::flat(0.3, 601);
  const double r_flat = line.intersect(bed, 0.3).r;
  for (std::size_t i = 0; i < bed.size(); ++i) bed.z[i] = 0.1 * bed.r[i];  // a bed rising outwards
  const auto h = line.intersect(bed, 0.3);
  EXPECT_LT(h.r, r_flat);
  EXPECT_NEAR(h.z, bed.height_at(h.r), 1e-9);
  EXPECT_NEAR(line.radius_at_height(h.z), h.r, 1e-9);
  // Outside the throat: the wall is met first.
  const auto out = line.intersect(StockLine::flat(0.18, 181), 0.18);
  EXPECT_TRUE(out.outside);
  EXPECT_NEAR(out.r, 0.18, 1e-12);
  EXPECT_GT(out.z, 0.0);
}

TEST(Trajectory, BurdenThatCannotSlideIsAFailure) {
  Chute c = seed_chute(70.0);  // tan(70 deg) = 2.7 > 1 / mu = 2
  c.entry_speed_m_per_s = 0.0;
  EXPECT_THROW(chute_exit_speed_closed_form(c), core::PhysicsFailure);
  EXPECT_THROW(chute_exit_speed_ode(c, NormalLoad::kMagnitude), core::PhysicsFailure);
}
