// Long stability cases (label slow).
#include <gtest/gtest.h>

#include "dem_test_util.hpp"
#include "stockline/dem/simulation.hpp"

using namespace stockline::dem;

TEST(DemSlow, FiveThousandSettledStayAtRestForOneSecond) {
  SimulationSettings s;
  s.seed = 5;
  Simulation sim(s);
  const MaterialId a = sim.add_material({"coke", 5e6, 0.22, 1000});
  sim.set_interaction(a, a, {0.18, 0.57, 0.35, 0.32});
  const double L = 0.025;
  stockline::dem::test::add_box_walls(sim, L, a);
  ASSERT_EQ(sim.fill_region(BoxRegion{{-L, -L, 0}, {L, L, 0.12}}, SizeDistribution::coke_table2(), a, 5000, 1), 5000u);
  ASSERT_TRUE(sim.run(0.5).ok());
  const double overlap_settled = sim.max_overlap_ratio();
  std::vector<Vec3> x0(sim.particles().size());
  for (std::size_t i = 0; i < x0.size(); ++i) x0[sim.particles().id[i]] = sim.particles().x[i];
  const RunSummary r = sim.run(1.5);
  ASSERT_TRUE(r.ok()) << r.message;
  double drift = 0, vmax = 0;
  for (std::size_t i = 0; i < x0.size(); ++i) {
    drift = std::max(drift, norm(sim.particles().x[i] - x0[sim.particles().id[i]]) / sim.particles().radius[i]);
    vmax = std::max(vmax, norm(sim.particles().v[i]));
  }
  EXPECT_LT(drift, 0.02);
  EXPECT_LT(vmax, 5e-3);
  // Overlap: the seed's soft coke (G = 5 MPa) carries the weight of a ~31 mm bed with static Hertz overlaps
  // of a few per cent of the smallest radius in the strongest force chains (measured 3.1 % for a 0.6 mm
  // particle; at G = 1 GPa it would scale by (200)^(-2/3), to ~0.1 %). What must hold at rest is that it
  // does not grow (no creep into each other) and stays well inside the health limit.
  EXPECT_LT(sim.max_overlap_ratio(), 1.05 * overlap_settled);
  EXPECT_LT(sim.max_overlap_ratio(), 0.05);
}
