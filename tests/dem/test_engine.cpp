// Engine mechanics: determinism, checkpoint/restart, insertion, STL meshes, time-step refusal, effect layout.
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>

#include "dem_test_util.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/dem/simulation.hpp"

using namespace stockline::dem;
namespace fs = std::filesystem;

namespace {

// A small pour onto a floor with a source, a rotating mesh paddle and a lifted cylinder: most engine paths.
void build_scene(Simulation& sim) {
  const MaterialId coke = sim.add_material({"coke", 5e6, 0.22, 1000});
  const MaterialId steel = sim.add_material({"steel", 5e6, 0.22, 7800});
  sim.set_interaction(coke, coke, {0.18, 0.57, 0.35, 0.32});
  sim.set_interaction(coke, steel, {0.17, 0.50, 0.30, 0.64});
  sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), steel, "floor"});
  sim.add_wall({FrustumWall{{0, 0, 0}, {0, 0, 1}, 0.05, 0.02, 0.02, true},
                Motion::translation({0, 0, 0.05}, 0.05), steel, "cylinder"});
  auto mesh = std::make_shared<TriangleMesh>();
  mesh->add_triangle({-0.01, -0.002, 0.015}, {0.01, -0.002, 0.015}, {0.01, 0.002, 0.017});
  mesh->add_triangle({-0.01, -0.002, 0.015}, {0.01, 0.002, 0.017}, {-0.01, 0.002, 0.017});
  sim.add_wall({std::shared_ptr<const TriangleMesh>(mesh), Motion::rotation({0, 0, 0}, {0, 0, 1}, 5.0), steel,
                "paddle"});
  SourceSpec src;
  src.region = CylinderRegion{{0, 0, 0.03}, 0.015, 0.015};
  src.sizes = SizeDistribution::coke_table2();
  src.material = coke;
  src.mass_rate_kg_per_s = 0.05;
  src.total_mass_kg = 0.004;
  src.velocity = {0, 0, -0.5};
  src.velocity_jitter_m_per_s = 0.05;
  sim.add_source(src);
}

SimulationSettings scene_settings() {
  SimulationSettings s;
  s.seed = 42;
  s.kill_below_z = -0.01;
  return s;
}

bool identical(const ParticleStore& a, const ParticleStore& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(a.x[i] == b.x[i]) || !(a.v[i] == b.v[i]) || !(a.w[i] == b.w[i]) || a.id[i] != b.id[i]) return false;
  return true;
}

}  // namespace

TEST(DemEngine, SameSeedSameThreadsBitwiseIdentical) {
  omp_set_num_threads(2);
  Simulation a(scene_settings()), b(scene_settings());
  build_scene(a);
  build_scene(b);
  a.run(0.06);
  b.run(0.06);
  ASSERT_GT(a.particles().size(), 100u);
  EXPECT_TRUE(identical(a.particles(), b.particles()));
  // Below 1 024 particles the loops run on one thread, so this scene is the same at any thread count.
  omp_set_num_threads(1);
  Simulation c(scene_settings());
  build_scene(c);
  c.run(0.06);
  EXPECT_TRUE(identical(a.particles(), c.particles()));
  // A different seed gives a different state.
  SimulationSettings s2 = scene_settings();
  s2.seed = 43;
  Simulation d(s2);
  build_scene(d);
  d.run(0.06);
  EXPECT_FALSE(identical(a.particles(), d.particles()));
  omp_set_num_threads(2);
}

// A packing large enough for the parallel force loop (3 000 particles, 2 threads): the same run twice is
// bitwise identical, and against 1 thread from the same state it differs only by rounding (the pairs across
// the two threads' ranges are summed after the others, so the order of the sums differs): every position
// within 1e-9 m after 300 steps of a dense packing. A lost or doubled cross-range force would move
// particles by far more.
TEST(DemEngine, ParallelForceLoopIsDeterministicAndAgreesWithOneThread) {
  auto scene = [] {
    SimulationSettings s;
    s.seed = 9;
    s.r_min_m = 1.5e-3;  // the step and skin without particles (the restarted scene starts empty)
    Simulation sim(s);
    const MaterialId coke = sim.add_material({"coke", 5e6, 0.22, 1000});
    sim.set_interaction(coke, coke, {0.18, 0.57, 0.35, 0.32});
    stockline::dem::test::add_box_walls(sim, 0.03, coke);
    return sim;
  };
  const fs::path file =
      fs::temp_directory_path() / ("stockline_parallel_" + std::to_string(::getpid()) + ".h5");
  {
    omp_set_num_threads(2);
    Simulation sim = scene();
    const std::size_t got = sim.fill_region(BoxRegion{{-0.03, -0.03, 0}, {0.03, 0.03, 0.06}},
                                            SizeDistribution::mono(1.5e-3), 0, 3000, 4);
    ASSERT_EQ(got, 3000u);
    sim.run(0.08);  // fall and pack (contacts everywhere)
    sim.write_checkpoint(file);
  }
  auto continue_with = [&](int threads) {
    omp_set_num_threads(threads);
    Simulation sim = scene();
    sim.read_checkpoint(file);
    for (int k = 0; k < 300; ++k) sim.step();
    EXPECT_GT(sim.contact_count(), 3000u);
    return sim;
  };
  const Simulation a = continue_with(2), b = continue_with(2), c = continue_with(1);
  omp_set_num_threads(2);
  fs::remove(file);
  EXPECT_TRUE(identical(a.particles(), b.particles()));
  ASSERT_EQ(a.particles().size(), c.particles().size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.particles().size(); ++i)
    worst = std::max(worst, norm(a.particles().x[i] - c.particles().x[i]));
  EXPECT_LT(worst, 1e-9);
  std::ostringstream w;
  w << std::scientific << worst;
  RecordProperty("max_position_difference_m_1_vs_2_threads", w.str());
}

TEST(DemEngine, CheckpointRestartContinuesBitwise) {
  omp_set_num_threads(2);
  const fs::path file = fs::temp_directory_path() / "stockline_dem_ckpt_test.h5";
  Simulation full(scene_settings());
  build_scene(full);
  full.run(0.03);
  Simulation first(scene_settings());
  build_scene(first);
  first.run(0.015);
  first.write_checkpoint(file);
  Simulation second(scene_settings());  // "restarted process": same scene, state from the file
  build_scene(second);
  second.read_checkpoint(file);
  EXPECT_EQ(second.step_count(), first.step_count());
  second.run(0.03);
  EXPECT_EQ(second.step_count(), full.step_count());
  EXPECT_TRUE(identical(full.particles(), second.particles()));
  for (std::size_t i = 0; i < full.particles().size(); ++i)
    ASSERT_TRUE(full.particles().f[i] == second.particles().f[i]) << i;
  fs::remove(file);
}

TEST(DemEngine, InsertionFollowsMassFractionsWithoutOverlap) {
  SimulationSettings st;
  st.gravity = {0, 0, 0};  // inserted particles stay where they were placed
  st.seed = 42;
  Simulation sim(st);
  const MaterialId coke = sim.add_material({"coke", 5e6, 0.22, 1000});
  SourceSpec src;
  src.material = coke;
  src.region = BoxRegion{{0, 0, 0}, {0.1, 0.1, 0.1}};
  src.sizes = SizeDistribution::coke_table2();
  src.mass_rate_kg_per_s = 1.0;
  src.total_mass_kg = 0.02;
  src.interval_s = 0.005;
  sim.add_source(src);
  sim.run(0.003);  // one insertion event at t = dt: due = rate * interval = 0.005 kg
  const auto& p = sim.particles();
  double m = p.total_mass();
  EXPECT_NEAR(m, 0.005, 0.0003);
  sim.run(0.021);
  m = sim.particles().total_mass();
  EXPECT_NEAR(m / 0.02, 1.0, 0.01);
  // Mass fractions by class, within sampling scatter (~5 %-points for a few thousand particles).
  const auto dist = SizeDistribution::coke_table2();
  std::vector<double> by_class(dist.radii_m.size(), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t k = 0; k < dist.radii_m.size(); ++k)
      if (p.radius[i] == dist.radii_m[k]) by_class[k] += p.mass[i];
  for (std::size_t k = 0; k < by_class.size(); ++k)
    EXPECT_NEAR(by_class[k] / m, dist.mass_fractions[k], 0.05) << "class " << k;
  // No overlaps at insertion: check the inserted set directly (run with no gravity influence yet is not
  // needed, a fresh fill is checked instead).
  Simulation fill(scene_settings());
  const MaterialId c2 = fill.add_material({"coke", 5e6, 0.22, 1000});
  const std::size_t got = fill.fill_region(CylinderRegion{{0, 0, 0}, 0.02, 0.03}, dist, c2, 800, 5);
  EXPECT_EQ(got, 800u);
  const auto& q = fill.particles();
  for (std::size_t i = 0; i < q.size(); ++i) {
    EXPECT_LE(std::hypot(q.x[i].x, q.x[i].y) + q.radius[i], 0.02 + 1e-12);
    for (std::size_t j = i + 1; j < q.size(); ++j)
      ASSERT_GE(norm(q.x[i] - q.x[j]), q.radius[i] + q.radius[j]);
  }
}

TEST(DemEngine, TimeStepAboveBoundRefusedWithBound) {
  SimulationSettings s;
  s.dt_s = 1e-3;
  Simulation sim(s);
  const MaterialId a = sim.add_material({"coke", 5e6, 0.22, 1000});
  sim.add_particle({{0, 0, 0}, {}, {}, 1e-3, a});
  try {
    sim.initialise();
    FAIL() << "a 1 ms step was accepted";
  } catch (const stockline::core::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("stable bound"), std::string::npos) << msg;
    const auto ts = compute_time_step({{"coke", 5e6, 0.22, 1000}}, {0}, 1e-3, 3.0, 0.2, 0.0, false);
    std::ostringstream b;
    b.precision(4);
    b << ts.bound_s;
    EXPECT_NE(msg.find(b.str()), std::string::npos) << msg;
  }
  s.force_dt = true;
  Simulation forced(s);
  const MaterialId f = forced.add_material({"coke", 5e6, 0.22, 1000});
  forced.add_particle({{0, 0, 0}, {}, {}, 1e-3, f});
  forced.initialise();
  EXPECT_TRUE(forced.time_step().forced);
  // Automatic: 0.2 * min(T_R, t_c); T_R analytic for r = 1 mm coke.
  const auto ts = compute_time_step({{"coke", 5e6, 0.22, 1000}}, {0}, 1e-3, 3.0, 0.2, 0.0, false);
  EXPECT_NEAR(ts.rayleigh_s, M_PI * 1e-3 * std::sqrt(1000 / 5e6) / (0.1631 * 0.22 + 0.8766), 1e-15);
  EXPECT_NEAR(ts.dt_s, 0.2 * std::min(ts.rayleigh_s, ts.hertz_s), 1e-18);
}

TEST(DemEngine, StlAsciiAndBinaryReadTheSameMesh) {
  TriangleMesh m;
  m.add_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  m.add_triangle({1, 0, 0}, {1, 1, 0}, {0, 1, 0});
  const fs::path bin = fs::temp_directory_path() / "stockline_dem_test_bin.stl";
  const fs::path asc = fs::temp_directory_path() / "stockline_dem_test_asc.stl";
  write_stl(bin, m);
  {
    std::ofstream o(asc);
    o << "solid t\n";
    for (const auto& t : m.triangles) {
      o << " facet normal 0 0 1\n  outer loop\n";
      for (auto k : t)
        o << "   vertex " << m.vertices[k].x << " " << m.vertices[k].y << " " << m.vertices[k].z << "\n";
      o << "  endloop\n endfacet\n";
    }
    o << "endsolid t\n";
  }
  const TriangleMesh a = read_stl(asc, 1e-3), b = read_stl(bin, 1e-3);
  EXPECT_EQ(a.triangles.size(), 2u);
  EXPECT_EQ(a.vertices.size(), 4u);  // welded
  EXPECT_EQ(b.vertices.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_LT(norm(a.vertices[k] - b.vertices[k]), 1e-12);
  EXPECT_DOUBLE_EQ(a.vertices[1].x, 1e-3);
  std::ofstream(asc) << "this is not an stl";
  EXPECT_THROW(read_stl(asc), stockline::core::InputError);
  fs::remove(asc);
  fs::remove(bin);
}

// An effect that is off has no state: the history of Hertz-only is empty, and the layouts are what they say.
TEST(DemEngine, OffEffectsHaveNoState) {
  EXPECT_TRUE(std::is_empty_v<HertzLaw::State>);
  EXPECT_EQ(sizeof(HertzMindlinLaw::State), sizeof(Vec3));
  EXPECT_EQ(sizeof(HertzMindlinEpsdLaw::State), 2 * sizeof(Vec3));
  EXPECT_FALSE(HertzLaw::kHasState);
  EXPECT_THROW(contact_model_from_string("hertz_epsd"), stockline::core::InputError);
}

// The in-place re-sort gives what a gather into a second array gives: a random permutation (long cycles and
// fixed points), a removal (increasing kept indices), and an array of several elements per particle.
TEST(DemEngine, InPlacePermuteMatchesGather) {
  std::mt19937_64 rng(7);
  ParticleStore p;
  const std::size_t n = 5000;
  for (std::size_t i = 0; i < n; ++i) {
    ParticleInit q;
    q.x = {static_cast<double>(i), 0.5 * static_cast<double>(i), 0.0};
    q.v = {0.0, static_cast<double>(i), 1.0};
    q.radius = 1e-3 * (1.0 + static_cast<double>(i % 7));
    q.material = static_cast<MaterialId>(i % 3);
    q.fixed = i % 11 == 0;
    p.add(q, 1000.0);
  }
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.begin() + 3000, rng);  // the last 2000 stay fixed points
  const ParticleStore before = p;
  std::vector<int> slots(n * 3), want(n * 3);
  std::iota(slots.begin(), slots.end(), 0);
  for (std::size_t k = 0; k < n; ++k)
    for (int s = 0; s < 3; ++s) want[k * 3 + s] = static_cast<int>(order[k] * 3 + s);
  p.permute(order);
  p.permute_like(slots, 3);
  EXPECT_EQ(slots, want);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t o = order[k];
    ASSERT_EQ(p.id[k], before.id[o]) << k;
    EXPECT_EQ(p.x[k].x, before.x[o].x);
    EXPECT_EQ(p.v[k].y, before.v[o].y);
    EXPECT_EQ(p.radius[k], before.radius[o]);
    EXPECT_EQ(p.inv_mass[k], before.inv_mass[o]);
    EXPECT_EQ(p.material[k], before.material[o]);
    EXPECT_EQ(p.flags[k], before.flags[o]);
  }
  // A removal: every third particle flagged, compact keeps the others in order.
  const ParticleStore sorted = p;
  for (std::size_t i = 0; i < n; i += 3) p.flags[i] |= ParticleStore::kRemove;
  std::vector<double> extra(n);
  for (std::size_t i = 0; i < n; ++i) extra[i] = static_cast<double>(i);
  EXPECT_EQ(p.compact(), (n + 2) / 3);
  p.permute_like(extra);
  ASSERT_EQ(p.size(), n - (n + 2) / 3);
  ASSERT_EQ(extra.size(), p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 3 == 0) continue;
    EXPECT_EQ(p.id[k], sorted.id[i]);
    EXPECT_EQ(p.x[k].y, sorted.x[i].y);
    EXPECT_EQ(extra[k], static_cast<double>(i));
    ++k;
  }
  // Not a permutation: refused (an internal error), the store untouched.
  const std::vector<ParticleId> ids = p.id;
  std::vector<std::uint32_t> bad(p.size(), 0u);
  EXPECT_THROW(p.permute(bad), std::logic_error);
  EXPECT_EQ(p.id, ids);
}

// The particles are re-sorted into cell order at each rebuild, with the longest extent of their box the
// slowest axis: the first half of the order (one thread's range of the force pass) is then a slab across
// that extent. Checked on a flat layer long in y and on a column tall in z: the two halves overlap along
// the long axis by at most one cell; in any other order they would overlap along nearly all of it.
TEST(DemEngine, CellOrderPutsTheLongestExtentSlowest) {
  struct Case {
    BoxRegion box;
    int axis;
  };
  const Case cases[] = {{BoxRegion{{-0.015, -0.08, 0}, {0.015, 0.08, 0.012}}, 1},
                        {BoxRegion{{-0.012, -0.012, 0}, {0.012, 0.012, 0.1}}, 2}};
  for (const Case& c : cases) {
    SimulationSettings s;
    s.seed = 3;
    Simulation sim(s);
    const MaterialId coke = sim.add_material({"coke", 5e6, 0.22, 1000});
    sim.set_interaction(coke, coke, {0.18, 0.57, 0.35, 0.32});
    ASSERT_GT(sim.fill_region(c.box, SizeDistribution::mono(1.5e-3), coke, 1000, 5), 600u);
    sim.step();  // the first neighbour build, with its re-sort
    const auto& x = sim.particles().x;
    auto along = [&](std::size_t i) { return c.axis == 1 ? x[i].y : x[i].z; };
    const std::size_t half = x.size() / 2;
    double first_max = -1e9, second_min = 1e9;
    for (std::size_t i = 0; i < half; ++i) first_max = std::max(first_max, along(i));
    for (std::size_t i = half; i < x.size(); ++i) second_min = std::min(second_min, along(i));
    // One cell is 2 r_max + skin, under 5 mm here; the long extents are 160 and 100 mm.
    EXPECT_LT(first_max - second_min, 0.005) << "axis " << c.axis;
  }
}
