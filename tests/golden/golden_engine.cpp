// golden_engine SCENE OUT.h5: runs one small engine scene and writes its checkpoint (the complete state:
// particles in array order, contact histories, neighbour references, walls, sources and their RNGs). The
// golden tests compare OUT bit for bit with a file made before a refactor (tests/golden/README.md).
//   pour     a polydisperse coke stream from a box source into a box with a wall rotating about z (EPSD
//            rolling, insertion, moving wall, re-sorts and rebuilds), 0.12 s
//   settled  800 particles dropped into a box and left to settle, 0.25 s, then 2 000 more steps
//   dense    3 000 particles dropped into a box and left to settle, 0.1 s, then 1 500 steps: the one scene
//            above the engine's parallel threshold without the active set (two threads split the force
//            pass and pass forces across their ranges)
//   active   the active set: 1 800 particles settle in a box beside a turning ramp (freezes, wall wakes),
//            then a stream pours onto the bed (speed and force wakes, the depth rule), 0.23 s
// The thread count comes from OMP_NUM_THREADS.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "stockline/dem/simulation.hpp"

using namespace stockline::dem;

namespace {

void box(Simulation& sim, double half, MaterialId m) {
  sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), m, "floor"});
  sim.add_wall({PlaneWall{{-half, 0, 0}, {1, 0, 0}}, Motion::fixed(), m, "x-"});
  sim.add_wall({PlaneWall{{half, 0, 0}, {-1, 0, 0}}, Motion::fixed(), m, "x+"});
  sim.add_wall({PlaneWall{{0, -half, 0}, {0, 1, 0}}, Motion::fixed(), m, "y-"});
  sim.add_wall({PlaneWall{{0, half, 0}, {0, -1, 0}}, Motion::fixed(), m, "y+"});
}

// Coke and steel with the interaction parameters of the engine scenes.
struct CokeSteel {
  MaterialId coke, steel;
};
CokeSteel coke_and_steel(Simulation& sim) {
  const MaterialId coke = sim.add_material({"coke", 5e6, 0.22, 1000});
  const MaterialId steel = sim.add_material({"steel", 70e9, 0.3, 7800});
  sim.set_interaction(coke, coke, {0.18, 0.57, 0.35, 0.32});
  sim.set_interaction(coke, steel, {0.17, 0.50, 0.30, 0.64});
  return {coke, steel};
}

// A coke stream released from a box region (Table 2 sizes times `scale`, 0.05 m/s velocity jitter).
void add_coke_stream(Simulation& sim, MaterialId coke, const BoxRegion& region, double scale, double rate,
                     double total, const Vec3& velocity) {
  SourceSpec src;
  src.region = region;
  src.sizes = SizeDistribution::coke_table2(scale);
  src.material = coke;
  src.mass_rate_kg_per_s = rate;
  src.total_mass_kg = total;
  src.velocity = velocity;
  src.velocity_jitter_m_per_s = 0.05;
  sim.add_source(src);
}

void pour(const char* out) {
  SimulationSettings s;
  s.seed = 11;
  Simulation sim(s);
  const auto [coke, steel] = coke_and_steel(sim);
  box(sim, 0.04, steel);
  // A tilted plate turning about the vertical axis under the stream: moving-wall contacts.
  const WallId plate = sim.add_wall({PlaneWall{{0, 0, 0.02}, {0.2, 0, 1}}, Motion::fixed(), steel, "plate"});
  sim.set_wall_motion(plate, Motion::rotation({0, 0, 0}, {0, 0, 1}, 3.0));
  add_coke_stream(sim, coke, BoxRegion{{-0.015, -0.015, 0.07}, {0.015, 0.015, 0.1}}, 1.5, 0.4, 0.03,
                  {0.1, 0, -0.5});
  sim.run(0.12);
  sim.write_checkpoint(out);
}

void settled(const char* out) {
  SimulationSettings s;
  s.seed = 5;
  Simulation sim(s);
  const MaterialId coke = sim.add_material({"coke", 5e6, 0.22, 1000});
  sim.set_interaction(coke, coke, {0.18, 0.57, 0.35, 0.32});
  box(sim, 0.025, coke);
  sim.fill_region(BoxRegion{{-0.025, -0.025, 0}, {0.025, 0.025, 0.05}}, SizeDistribution::coke_table2(1.2),
                  coke, 800, 7);
  sim.run(0.25);
  for (int k = 0; k < 2000; ++k) sim.step();
  sim.write_checkpoint(out);
}

void dense(const char* out) {
  SimulationSettings s;
  s.seed = 23;
  Simulation sim(s);
  const auto [coke, steel] = coke_and_steel(sim);
  box(sim, 0.04, steel);
  sim.fill_region(BoxRegion{{-0.04, -0.04, 0}, {0.04, 0.04, 0.05}}, SizeDistribution::coke_table2(1.2), coke,
                  3000, 13);
  sim.run(0.1);
  for (int k = 0; k < 1500; ++k) sim.step();
  sim.write_checkpoint(out);
}

void active(const char* out) {
  SimulationSettings s;
  s.seed = 17;
  s.active_set.enabled = true;
  s.active_set.every_steps = 10;
  s.active_set.wake_depth_m = 0.003;
  Simulation sim(s);
  const auto [coke, steel] = coke_and_steel(sim);
  box(sim, 0.04, steel);
  // A shallow ramp in the x+ side of the box turning slowly about a vertical axis: particles on it keep
  // moving and frozen particles it reaches wake.
  const WallId ramp = sim.add_wall({PlaneWall{{0.025, 0, 0}, {-0.3, 0, 1}}, Motion::fixed(), steel, "ramp"});
  sim.set_wall_motion(ramp, Motion::rotation({0.04, 0, 0}, {0, 0, 1}, 0.3));
  sim.fill_region(BoxRegion{{-0.04, -0.04, 0.0}, {0.02, 0.04, 0.04}}, SizeDistribution::coke_table2(1.2),
                  coke, 1800, 9);
  sim.run(0.15);
  add_coke_stream(sim, coke, BoxRegion{{-0.02, -0.02, 0.05}, {0.02, 0.02, 0.07}}, 1.2, 0.1, 0.004,
                  {0.0, 0, -0.5});
  sim.run(0.23);
  std::fprintf(stderr, "golden_engine active: %zu particles, %zu frozen, %lld freezes, %lld wakes\n",
               sim.particles().size(), sim.frozen_count(), static_cast<long long>(sim.freeze_events()),
               static_cast<long long>(sim.wake_events()));
  sim.write_checkpoint(out);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: golden_engine pour|settled|dense|active OUT.h5\n");
    return 2;
  }
  try {
    if (std::strcmp(argv[1], "pour") == 0)
      pour(argv[2]);
    else if (std::strcmp(argv[1], "settled") == 0)
      settled(argv[2]);
    else if (std::strcmp(argv[1], "dense") == 0)
      dense(argv[2]);
    else if (std::strcmp(argv[1], "active") == 0)
      active(argv[2]);
    else {
      std::fprintf(stderr, "golden_engine: unknown scene %s\n", argv[1]);
      return 2;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "golden_engine: %s\n", e.what());
    return 1;
  }
  return 0;
}
