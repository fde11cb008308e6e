// Long stability cases (label slow).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "dem_test_util.hpp"
#include "stockline/dem/simulation.hpp"

using namespace stockline::dem;

// "At rest" for a settled polydisperse packing, measured (docs/dem-engine.md, "Hard cases"): after 0.5 s the
// bed does not move, but two things in it do, and both are the model rather than numerical creep.
// - A few fines lie alone on the floor spinning about the vertical (up to ~630 rad/s): twisting is not
//   resisted (as in LIGGGHTS' epsd), so that spin, which is most of the kinetic energy left, never decays
//   and never moves them.
// - A few fines rattle in the voids: over the second at rest 8 of the 5 000 (2 threads) move, each in a
// discrete
//   event (a slow roll at ~0.3 mm/s that stops, or a drop of up to 1.4 of its radii into a void below).
// So the test asserts what creep or an explosion would break: the bed's mass centre does not sink, all but
// 0.5 % of the particles stay within 0.02 of their radius, none moves farther than the largest diameter,
// the kinetic energy does not grow and the translational part stays at the rest floor, and overlaps do not
// grow.
TEST(DemSlow, FiveThousandSettledStayAtRestForOneSecond) {
  SimulationSettings s;
  s.seed = 5;
  Simulation sim(s);
  const MaterialId a = sim.add_material({"coke", 5e6, 0.22, 1000});
  sim.set_interaction(a, a, {0.18, 0.57, 0.35, 0.32});
  const double L = 0.025;
  stockline::dem::test::add_box_walls(sim, L, a);
  ASSERT_EQ(
      sim.fill_region(BoxRegion{{-L, -L, 0}, {L, L, 0.12}}, SizeDistribution::coke_table2(), a, 5000, 1),
      5000u);
  ASSERT_TRUE(sim.run(0.5).ok());
  const auto& P = sim.particles();
  const double overlap_settled = sim.max_overlap_ratio();
  auto mass_centre_z = [&]() {
    double zm = 0, m = 0;
    for (std::size_t i = 0; i < P.size(); ++i) zm += P.mass[i] * P.x[i].z, m += P.mass[i];
    return zm / m;
  };
  auto translational_ke = [&]() {
    double e = 0;
    for (std::size_t i = 0; i < P.size(); ++i) e += 0.5 * P.mass[i] * norm2(P.v[i]);
    return e;
  };
  double mass = 0, r_min = 1, r_max = 0;
  for (std::size_t i = 0; i < P.size(); ++i)
    mass += P.mass[i], r_min = std::min(r_min, P.radius[i]), r_max = std::max(r_max, P.radius[i]);
  const double zc0 = mass_centre_z(), ke0 = sim.kinetic_energy();
  std::vector<Vec3> x0(P.size());
  for (std::size_t i = 0; i < x0.size(); ++i) x0[P.id[i]] = P.x[i];
  const RunSummary r = sim.run(1.5);
  ASSERT_TRUE(r.ok()) << r.message;
  double drift = 0, dist = 0, vmax = 0;
  std::size_t moved = 0;
  for (std::size_t i = 0; i < x0.size(); ++i) {
    const double d = norm(P.x[i] - x0[P.id[i]]);
    drift = std::max(drift, d / P.radius[i]);
    dist = std::max(dist, d);
    moved += d > 0.02 * P.radius[i];
    vmax = std::max(vmax, norm(P.v[i]));
  }
  const double dzc = mass_centre_z() - zc0, ke1 = sim.kinetic_energy(), ke_tr = translational_ke() / mass;
  std::printf(
      "at rest for 1 s: mass centre %+.3e m (%.2e r_min), moved > 0.02 r: %zu of %zu, largest drift %.3f r "
      "(%.3f mm), kinetic energy %.3e -> %.3e J (translational %.2e J/kg), v_max %.2e m/s\n",
      dzc, dzc / r_min, moved, P.size(), drift, 1e3 * dist, ke0, ke1, ke_tr, vmax);
  EXPECT_LT(std::abs(dzc), 1e-3 * r_min);
  EXPECT_LE(moved, P.size() / 200);
  EXPECT_LT(dist, 2.0 * r_max);
  EXPECT_LE(ke1, ke0);
  EXPECT_LT(ke_tr, 1e-8);
  EXPECT_LT(vmax, 5e-3);
  // Overlap: the seed's soft coke (G = 5 MPa) carries the weight of a ~31 mm bed with static Hertz overlaps
  // of a few per cent of the smallest radius in the strongest force chains (measured 3.1 % for a 0.6 mm
  // particle; at G = 1 GPa it would scale by (200)^(-2/3), to ~0.1 %). What must hold at rest is that it
  // does not grow (no creep into each other) and stays well inside the health limit.
  EXPECT_LT(sim.max_overlap_ratio(), 1.05 * overlap_settled);
  EXPECT_LT(sim.max_overlap_ratio(), 0.05);
}
