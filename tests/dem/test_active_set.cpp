// The active set (SimulationSettings::active_set, docs/dem-engine.md "Active set"): a settled bed freezes and
// stays put; a ball dropped on it wakes the particles it reaches and no others, against the full simulation
// of the same drop; energy never rises; checkpoint and restart with a frozen set continue bitwise; with
// nothing frozen the active-set path computes bitwise what the engine computes without it.
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <utility>

#include "dem_test_util.hpp"
#include "stockline/dem/contact_law.hpp"
#include "stockline/dem/simulation.hpp"

using namespace stockline::dem;
namespace fs = std::filesystem;

namespace {

constexpr double kHalf = 0.02;   // box half width, m
constexpr double kR = 0.002;     // bed particle radius (and +-10 %), m
constexpr double kBall = 0.004;  // ball radius, m

SimulationSettings settings(bool active, double wake_depth_m = 0.0) {
  SimulationSettings s;
  s.seed = 7;
  s.r_min_m = 0.9 * kR;  // the step of the bed, also for a scene restored from its checkpoint
  s.active_set.enabled = active;
  s.active_set.rest_speed_m_per_s = 0.005;
  s.active_set.rest_time_s = 0.02;
  s.active_set.wake_speed_m_per_s = 0.05;
  s.active_set.wake_force_ratio = 50.0;
  s.active_set.every_steps = 10;
  s.active_set.wake_depth_m = wake_depth_m;
  return s;
}

struct Scene {
  MaterialId coke = 0, steel = 0;
};

Scene build(Simulation& sim) {
  Scene sc;
  sc.coke = sim.add_material({"coke", 5e6, 0.22, 1000});
  sc.steel = sim.add_material({"steel", 5e6, 0.22, 1000});
  sim.set_interaction(sc.coke, sc.coke, {0.18, 0.57, 0.35, 0.32});
  sim.set_interaction(sc.coke, sc.steel, {0.17, 0.50, 0.30, 0.64});
  test::add_box_walls(sim, kHalf, sc.steel);
  return sc;
}

SizeDistribution bed_sizes() {
  SizeDistribution d;
  d.radii_m = {0.9 * kR, kR, 1.1 * kR};
  d.mass_fractions = {1, 1, 1};
  return d;
}

// The settled, frozen bed: poured once into the box and settled with the active set until every particle
// is frozen, written to a checkpoint that each test restores into a freshly built scene.
struct Bed {
  fs::path file;
  std::size_t particles = 0, frozen = 0;
  double settle_s = 0.0, top_z = 0.0;
};

fs::path bed_path() {
  return fs::temp_directory_path() / ("stockline_active_bed_" + std::to_string(getpid()) + ".h5");
}

struct RemoveBed : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    fs::remove(bed_path(), ec);
  }
};
const auto* const kRemoveBed = ::testing::AddGlobalTestEnvironment(new RemoveBed);

const Bed& bed() {
  static const Bed b = [] {
    Bed r;
    r.file = bed_path();
    Simulation sim(settings(true));
    const Scene sc = build(sim);
    sim.fill_region(BoxRegion{{-kHalf + kR, -kHalf + kR, kR}, {kHalf - kR, kHalf - kR, 0.12}}, bed_sizes(),
                    sc.coke, 400, 3);
    for (int k = 0; k < 40 && sim.frozen_count() < sim.particles().size(); ++k) sim.run(sim.time() + 0.05);
    r.particles = sim.particles().size();
    r.frozen = sim.frozen_count();
    r.settle_s = sim.time();
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      r.top_z = std::max(r.top_z, sim.particles().x[i].z + sim.particles().radius[i]);
    sim.write_checkpoint(r.file);
    return r;
  }();
  return b;
}

// The bed restored into a new scene (with or without the active set), plus the ball above its centre.
void restore(Simulation& sim, bool ball) {
  const Scene sc = build(sim);
  sim.read_checkpoint(bed().file);
  if (ball) {
    ParticleInit b;
    b.x = {0.001, -0.0005, bed().top_z + kBall + 0.004};
    b.v = {0, 0, -0.5};
    b.radius = kBall;
    b.material = sc.coke;
    sim.add_particle(b);
  }
}

bool frozen(const ParticleStore& p, std::size_t i) { return (p.flags[i] & ParticleStore::kFrozen) != 0; }

double total_energy(const Simulation& s) { return s.kinetic_energy() + s.potential_energy(); }

}  // namespace

TEST(DemActiveSet, SettledBedFreezesAndStaysFrozenUnderGravity) {
  omp_set_num_threads(1);
  const Bed& b = bed();
  ASSERT_EQ(b.particles, 400u);
  // All but a few freeze (measured: all 400). A particle twisting about its contact normal (EPSD does not
  // resist twisting, so that spin never decays; docs/dem-engine.md) freezes too: spin counts only from the
  // wake speed on.
  EXPECT_GE(b.frozen, 392u) << "settled for " << b.settle_s << " s";
  Simulation sim(settings(true));
  restore(sim, false);
  ASSERT_EQ(sim.frozen_count(), b.frozen);
  const std::int64_t wakes0 = sim.wake_events();
  const ParticleStore before = sim.particles();
  sim.run(sim.time() + 0.2);
  ASSERT_TRUE(sim.summary().ok()) << sim.summary().message;
  EXPECT_EQ(sim.frozen_count(), b.frozen);
  EXPECT_EQ(sim.wake_events(), wakes0);
  const ParticleStore& after = sim.particles();
  ASSERT_EQ(after.size(), before.size());
  double sink = 0.0;  // the bed's mass centre, m
  for (std::size_t i = 0; i < after.size(); ++i) {
    const std::int64_t k = before.index_of(after.id[i]);
    ASSERT_GE(k, 0);
    const auto kk = static_cast<std::size_t>(k);
    sink += after.mass[i] * (before.x[kk].z - after.x[i].z);
    if (!frozen(before, kk)) continue;
    EXPECT_TRUE(frozen(after, i)) << after.id[i];
    EXPECT_TRUE(after.x[i] == before.x[kk]) << "frozen particle id " << after.id[i] << " moved";
    EXPECT_TRUE(after.v[i] == Vec3{} && after.w[i] == Vec3{}) << after.id[i];
  }
  EXPECT_LT(std::abs(sink) / after.total_mass(), 1e-9);
  // Frozen-frozen pairs cost nothing: the only contacts evaluated are those of the few active particles.
  EXPECT_LE(sim.contact_count(), 12 * (after.size() - sim.frozen_count()));
}

// The drop with and without the active set, stepped so that every particle ever active is recorded.
struct Drop {
  std::set<ParticleId> ever_active;
  std::map<ParticleId, Vec3> x_end;
  double max_rise_j = -1e300, e0 = 0.0, ball_e = 0.0;
  std::int64_t wakes = 0;
  std::size_t frozen_end = 0;
};

Drop drop(bool active, double t_run, double wake_depth_m = 0.0, double wake_speed_m_per_s = 0.05) {
  SimulationSettings s = settings(active, wake_depth_m);
  s.active_set.wake_speed_m_per_s = wake_speed_m_per_s;
  Simulation sim(s);
  restore(sim, true);
  Drop d;
  d.e0 = total_energy(sim);
  const ParticleStore& p = sim.particles();
  const std::size_t ball = p.size() - 1;
  d.ball_e = 0.5 * p.mass[ball] * norm2(p.v[ball]) + p.mass[ball] * 9.81 * 0.004;
  const double t_end = sim.time() + t_run;
  while (sim.time() < t_end) {
    if (!sim.step()) break;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!frozen(p, i)) d.ever_active.insert(p.id[i]);
    d.max_rise_j = std::max(d.max_rise_j, total_energy(sim) - d.e0);
  }
  EXPECT_TRUE(sim.summary().ok()) << sim.summary().message;
  for (std::size_t i = 0; i < p.size(); ++i) d.x_end[p.id[i]] = p.x[i];
  d.wakes = sim.wake_events();
  d.frozen_end = sim.frozen_count();
  return d;
}

TEST(DemActiveSet, BallOnFrozenBedWakesTheParticlesItReaches) {
  omp_set_num_threads(1);
  const Bed& b = bed();
  // The impact (the ball touches the bed after about 7 ms), compared before the two runs part ways (a drop
  // is chaotic: the ball then rolls off to different places).
  constexpr double kImpact = 0.03;
  const Drop act = drop(true, kImpact), full = drop(false, kImpact);
  Drop still;  // the full run without the ball: what the bed does on its own once restored
  {
    Simulation sim(settings(false));
    restore(sim, false);
    sim.run(sim.time() + kImpact);
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      still.x_end[sim.particles().id[i]] = sim.particles().x[i];
  }
  Simulation ref(settings(false));
  restore(ref, true);
  const ParticleStore& p0 = ref.particles();
  const ParticleId ball_id = p0.id.back();
  // The full run moves the particles under the ball: each one it moves by more than 20 % of its
  // radius must have been woken in the active run (measured: 1 of the 29 moved by 10 % was not, at 0.12
  // radii, near the side wall: a wave through the soft bed that a frozen bed does not carry).
  std::size_t moved = 0, moved_not_woken = 0;
  for (std::size_t i = 0; i + 1 < p0.size(); ++i) {
    const double d = norm(full.x_end.at(p0.id[i]) - still.x_end.at(p0.id[i]));
    if (d > 0.2 * p0.radius[i]) {
      ++moved;
      moved_not_woken += act.ever_active.count(p0.id[i]) == 0;
    }
  }
  EXPECT_GT(moved, 5u);
  EXPECT_EQ(moved_not_woken, 0u) << "of " << moved << " particles the full run moved";
  // The wake stays local: most of the bed stays frozen.
  EXPECT_GT(act.wakes, 0);
  const Drop act_end = drop(true, 0.15), full_end = drop(false, 0.15);
  EXPECT_LT(act_end.ever_active.size(), b.particles * 35 / 100) << "woken: " << act_end.ever_active.size();
  EXPECT_GT(act_end.frozen_end, b.particles * 65 / 100);
  // The ball comes to rest at the height the full run gives, within a quarter of its radius (it rolls to
  // a different place: the drop is chaotic; on the frozen bed, which does not give way, it stays higher).
  EXPECT_LT(std::abs(act_end.x_end.at(ball_id).z - full_end.x_end.at(ball_id).z), 0.25 * kBall)
      << "ball z " << act_end.x_end.at(ball_id).z << " vs " << full_end.x_end.at(ball_id).z;
  // Energy (kinetic + gravity) never rises above its value at the release by more than the full run's own
  // rise (the restored contacts give back some elastic energy: measured 1.3e-4 of the ball's energy in the
  // full run, 1.1e-6 with the active set; freezing only removes kinetic energy).
  EXPECT_LT(act_end.max_rise_j, 1e-4 * act_end.ball_e);
  EXPECT_LT(full_end.max_rise_j, 1e-3 * full_end.ball_e);
}

// The depth rule (ActiveSetSettings::wake_depth_m): the same drop wakes only particles near the surface, and
// a bed left alone stays frozen.
TEST(DemActiveSet, DepthRuleWakesOnlyTheTopLayers) {
  omp_set_num_threads(1);
  const Bed& b = bed();
  constexpr double kImpact = 0.03, kDepth = 0.004, kDmax = 2.2 * kR;  // largest bed diameter, m
  const Drop limited = drop(true, kImpact, kDepth), unlimited = drop(true, kImpact),
             full = drop(false, kImpact);
  Drop still;
  {
    Simulation sim(settings(false));
    restore(sim, false);
    sim.run(sim.time() + kImpact);
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      still.x_end[sim.particles().id[i]] = sim.particles().x[i];
  }
  Simulation ref(settings(true, kDepth));
  restore(ref, true);
  const ParticleStore& p0 = ref.particles();
  std::size_t woken = 0, woken_unlimited = 0, near_moved = 0, near_moved_not_woken = 0;
  double deepest = 0.0;  // top of the deepest woken particle below the bed's top, m
  for (std::size_t i = 0; i + 1 < p0.size(); ++i) {
    if (!frozen(p0, i)) continue;  // the few that never froze
    const double below = b.top_z - p0.x[i].z - p0.radius[i];
    woken_unlimited += unlimited.ever_active.count(p0.id[i]);
    if (limited.ever_active.count(p0.id[i])) {
      ++woken;
      deepest = std::max(deepest, below);
    }
    // Within the depth of the bed's top a particle is never deep (the surface is at most the top): each
    // one the full run moves by more than 20 % of its radius must be woken, as without the rule.
    if (below < kDepth && norm(full.x_end.at(p0.id[i]) - still.x_end.at(p0.id[i])) > 0.2 * p0.radius[i]) {
      ++near_moved;
      near_moved_not_woken += limited.ever_active.count(p0.id[i]) == 0;
    }
  }
  EXPECT_GT(near_moved, 3u);
  EXPECT_EQ(near_moved_not_woken, 0u) << "of " << near_moved;
  // The wake reaches no deeper than the depth below the local surface, which lies below the bed's highest
  // top by its roughness (up to a diameter and a half here): measured 8.7 mm with the rule, 12.2 mm and 16
  // more particles woken (86 against 70) without it.
  EXPECT_LT(deepest, kDepth + 1.5 * kDmax);
  EXPECT_LT(woken, woken_unlimited);
  EXPECT_GT(woken, 5u);
  EXPECT_LT(limited.max_rise_j, 1e-4 * limited.ball_e);
  // Left alone under gravity, the frozen bed stays frozen with the rule too.
  Simulation sim(settings(true, kDepth));
  restore(sim, false);
  const std::size_t frozen0 = sim.frozen_count();
  const std::int64_t wakes0 = sim.wake_events();
  sim.run(sim.time() + 0.1);
  ASSERT_TRUE(sim.summary().ok()) << sim.summary().message;
  EXPECT_EQ(sim.frozen_count(), frozen0);
  EXPECT_EQ(sim.wake_events(), wakes0);
}

// With and without the depth rule (its column tops are kept between uses: a restart computes them afresh),
// and with an overlap rule low enough (0.01 of the radius) that its scan wakes particles of the bed.
TEST(DemActiveSet, CheckpointRestartWithFrozenSetContinuesBitwise) {
  omp_set_num_threads(1);
  std::int64_t wakes_default = -1;
  for (const auto& [depth, overlap] : {std::pair{0.0, 0.1}, std::pair{0.004, 0.1}, std::pair{0.0, 0.01}}) {
    SCOPED_TRACE(std::to_string(depth) + " " + std::to_string(overlap));
    auto settings = [&](bool active, double d) {
      SimulationSettings st = ::settings(active, d);
      st.active_set.wake_overlap_ratio = overlap;
      return st;
    };
    const fs::path file =
        fs::temp_directory_path() / ("stockline_active_ckpt_" + std::to_string(getpid()) + ".h5");
    Simulation full(settings(true, depth));
    restore(full, true);
    const double t0 = full.time();
    Simulation first(settings(true, depth));
    restore(first, true);
    first.run(t0 + 0.02);  // the ball in the bed: some particles woken, most frozen
    ASSERT_GT(first.wake_events(), 0);
    if (depth == 0.0 && overlap == 0.1) wakes_default = first.wake_events();
    if (overlap == 0.01) {
      ASSERT_GT(first.wake_events(), wakes_default);  // the overlap rule woke more
    }
    ASSERT_GT(first.frozen_count(), 0u);
    ASSERT_LT(first.frozen_count(), first.particles().size());
    first.write_checkpoint(file);
    full.run(t0 + 0.1);
    Simulation second(settings(true, depth));
    build(second);
    second.read_checkpoint(file);
    EXPECT_EQ(second.frozen_count(), first.frozen_count());
    second.run(t0 + 0.1);
    ASSERT_EQ(second.step_count(), full.step_count());
    const ParticleStore &a = full.particles(), &c = second.particles();
    ASSERT_EQ(a.size(), c.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a.id[i], c.id[i]);
      ASSERT_TRUE(a.x[i] == c.x[i] && a.v[i] == c.v[i] && a.w[i] == c.w[i] && a.f[i] == c.f[i]) << i;
      ASSERT_EQ(a.flags[i], c.flags[i]) << i;
    }
    EXPECT_EQ(second.freeze_events(), full.freeze_events());
    EXPECT_EQ(second.wake_events(), full.wake_events());
    fs::remove(file);
  }
}

TEST(DemActiveSet, NothingFrozenComputesWhatTheEngineComputesWithoutIt) {
  omp_set_num_threads(1);
  // A pour that is still moving, with the active set on but a rest speed of zero (nothing can freeze): the
  // active-set path must leave every number as the engine without it.
  auto run = [](bool active) {
    SimulationSettings s = settings(active);
    s.active_set.rest_speed_m_per_s = 0.0;
    Simulation sim(s);
    const Scene sc = build(sim);
    sim.fill_region(BoxRegion{{-kHalf + kR, -kHalf + kR, kR}, {kHalf - kR, kHalf - kR, 0.12}}, bed_sizes(),
                    sc.coke, 400, 3);
    sim.run(0.05);
    EXPECT_EQ(sim.frozen_count(), 0u);
    return sim.particles();
  };
  const ParticleStore a = run(true), b = run(false);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_TRUE(a.x[i] == b.x[i] && a.v[i] == b.v[i] && a.w[i] == b.w[i] && a.id[i] == b.id[i]) << i;
}

// A frozen particle is a rigid obstacle: a heavy particle that hits a small frozen one compresses the
// contact as the Hertz impact with the heavy particle's mass (the pair's reduced mass is the small one's
// when both move). Elastic (e = 1), no gravity, speed and force wakes out of reach (so that only the overlap
// rule can wake), and the health limit raised so that the run without the rule goes on: without it the
// small particle stays frozen and the largest overlap is the analytic one against a fixed sphere (0.37 of
// the small radius at 1 m/s); with the rule (0.1) it wakes once the overlap passes 0.1 of its radius, and
// the overlap stops near the energy balance of a free pair that starts there (0.11).
TEST(DemActiveSet, OverlapRuleWakesASmallFrozenParticleUnderAHeavyOne) {
  omp_set_num_threads(1);
  constexpr double kSmall = 0.0006, kHeavy = 0.003, kV = 1.0;
  const Material m{"m", 5e6, 0.22, 1000};
  const double y = PairTable::combine(m, m, {}).y_star;
  const double r_eff = kSmall * kHeavy / (kSmall + kHeavy);
  const double m_small = test::sphere_mass(kSmall, 1000), m_heavy = test::sphere_mass(kHeavy, 1000);
  const double rigid = test::hertz_max_overlap(m_heavy, r_eff, y, kV);
  const double tc = test::hertz_contact_time(m_small, r_eff, y, kV);  // the shortest contact here
  const double tc_rigid = test::hertz_contact_time(m_heavy, r_eff, y, kV);
  auto run = [&](double ratio, std::int64_t* wakes, double health = 0.9, std::string* message = nullptr) {
    SimulationSettings s = test::quiet_settings(ContactModel::kHertz, tc / 200.0);
    s.health.max_overlap_ratio = health;
    s.health.every_steps = 1;
    s.gravity = {0, 0, -1e-9};  // the force wake's threshold is a multiple of the heaviest weight
    s.active_set.enabled = true;
    s.active_set.rest_time_s = 1e-12;  // freezes at the first check once at rest
    s.active_set.every_steps = 1;
    s.active_set.wake_speed_m_per_s = 100.0;
    s.active_set.wake_force_ratio = 1e30;
    s.active_set.wake_overlap_ratio = ratio;
    Simulation sim(s);
    const MaterialId a = sim.add_material(m);
    sim.set_interaction(a, a, {1.0, 0.0, 0.0, 0.0});
    sim.add_particle({{0, 0, 0}, {}, {}, kSmall, a});
    sim.add_particle({{0, 0, kSmall + kHeavy + 0.004}, {0, 0, -kV}, {}, kHeavy, a});
    sim.step();
    sim.step();
    EXPECT_EQ(sim.frozen_count(), 1u);  // the small one, before the heavy one is near
    double worst = 0.0;
    while (sim.time() < 0.004 / kV + 2 * tc_rigid && sim.summary().ok()) {
      sim.step();
      worst = std::max(worst, sim.max_overlap_ratio());
    }
    if (message)
      *message = sim.summary().message;
    else
      EXPECT_TRUE(sim.summary().ok()) << sim.summary().message;
    *wakes = sim.wake_events();
    return worst * kSmall;  // m
  };
  std::int64_t wakes_off = -1, wakes_on = -1;
  const double off = run(10.0, &wakes_off), on = run(0.1, &wakes_on);
  EXPECT_EQ(wakes_off, 0);
  EXPECT_NEAR(off / rigid, 1.0, 0.005) << "rigid-obstacle overlap " << off << " m against Hertz " << rigid;
  EXPECT_GT(off, 0.3 * kSmall);
  EXPECT_EQ(wakes_on, 1);
  // Free pair from 0.1 r_small at about the impact speed: d^2.5 = (0.1 r)^2.5 + d_free^2.5.
  const double free = test::hertz_max_overlap(m_small * m_heavy / (m_small + m_heavy), r_eff, y, kV);
  const double expect = std::pow(std::pow(0.1 * kSmall, 2.5) + std::pow(free, 2.5), 0.4);
  EXPECT_NEAR(on / expect, 1.0, 0.02) << on << " m against " << expect << " m";
  EXPECT_LT(on, 0.15 * kSmall);
  // Without the rule and at the default health limit the run fails, and says between what.
  std::string msg;
  run(10.0, &wakes_off, 0.3, &msg);
  EXPECT_NE(msg.find("overlap"), std::string::npos) << msg;
  EXPECT_NE(msg.find("id 0 (r = 0.6 mm at (0, 0, "), std::string::npos) << msg;
  EXPECT_NE(msg.find("mm, 0 m/s, frozen)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("id 1 (r = 3 mm at (0, 0, "), std::string::npos) << msg;
}

TEST(DemActiveSet, BadSettingsAreRefused) {
  SimulationSettings s = settings(true);
  s.active_set.wake_speed_m_per_s = 0.001;  // below the rest speed
  Simulation sim(s);
  const Scene sc = build(sim);
  sim.fill_region(BoxRegion{{-0.005, -0.005, 0.003}, {0.005, 0.005, 0.01}}, bed_sizes(), sc.coke, 5, 1);
  EXPECT_THROW(sim.initialise(), std::exception);
  SimulationSettings t = settings(true);
  t.active_set.wake_overlap_ratio = 0.0;
  Simulation sim2(t);
  const Scene sc2 = build(sim2);
  sim2.fill_region(BoxRegion{{-0.005, -0.005, 0.003}, {0.005, 0.005, 0.01}}, bed_sizes(), sc2.coke, 5, 1);
  EXPECT_THROW(sim2.initialise(), std::exception);
}
