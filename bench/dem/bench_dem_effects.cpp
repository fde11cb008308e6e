// Cost of each effect on the same settled packing of ~4000 coke particles (docs/benchmarks-dem.md).
//   Contact laws, all in the same box (floor + 4 side planes, gravity): Hertz only | + Mindlin tangential |
//   + EPSD rolling. The box's contacts are the same in the three rows, so their differences are the laws'.
//   Walls, with Hertz-Mindlin + EPSD: floor only (the 4 side planes off) | mesh floor of 800 triangles
//   instead of the plane floor | no walls and no gravity (the packing's contacts, nothing else).
// Counters: particle_steps/s (items_per_second), bytes per particle, contacts per particle.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <memory>
#include <vector>

#include "stockline/dem/simulation.hpp"

using namespace stockline::dem;

namespace {

constexpr double kL = 0.02;  // half width of the box, m

struct Packing {
  std::vector<ParticleInit> particles;
};

void add_box(Simulation& sim, MaterialId m, bool side_walls) {
  sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), m, "floor"});
  if (!side_walls) return;
  sim.add_wall({PlaneWall{{-kL, 0, 0}, {1, 0, 0}}, Motion::fixed(), m, "x-"});
  sim.add_wall({PlaneWall{{kL, 0, 0}, {-1, 0, 0}}, Motion::fixed(), m, "x+"});
  sim.add_wall({PlaneWall{{0, -kL, 0}, {0, 1, 0}}, Motion::fixed(), m, "y-"});
  sim.add_wall({PlaneWall{{0, kL, 0}, {0, -1, 0}}, Motion::fixed(), m, "y+"});
}

// A settled packing of coke (Table 2 sizes) in a 40 mm x 40 mm box, made once.
const Packing& packing() {
  static const Packing pk = [] {
    SimulationSettings s;
    s.seed = 1;
    Simulation sim(s);
    const MaterialId a = sim.add_material({"coke", 5e6, 0.22, 1000});
    sim.set_interaction(a, a, {0.18, 0.57, 0.35, 0.32});
    add_box(sim, a, true);
    sim.fill_region(BoxRegion{{-kL, -kL, 0}, {kL, kL, 0.06}}, SizeDistribution::coke_table2(), a, 4000, 7);
    // Settle until the kinetic energy per unit mass is below 1e-4 J/kg (a packing at rest, ~2 contacts per
    // particle), at most 2 s of simulated time.
    const double mass = sim.particles().total_mass();
    for (double t = 0.1; t <= 2.0; t += 0.1) {
      sim.run(t);
      if (sim.kinetic_energy() / mass < 1e-4) break;
    }
    Packing p;
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      p.particles.push_back(
          {sim.particles().x[i], sim.particles().v[i], sim.particles().w[i], sim.particles().radius[i], 0});
    return p;
  }();
  return pk;
}

enum Walls { kNoWalls, kFloorOnly, kPlanes, kMesh };

void run(benchmark::State& state, ContactModel model, Walls walls) {
  const Packing& pk = packing();
  SimulationSettings s;
  s.model = model;
  s.health.every_steps = 0;
  if (walls == kNoWalls) s.gravity = {0, 0, 0};  // nothing holds the packing: keep it in place for the timing
  Simulation sim(s);
  const MaterialId a = sim.add_material({"coke", 5e6, 0.22, 1000});
  sim.set_interaction(a, a, {0.18, 0.57, 0.35, 0.32});
  if (walls == kPlanes || walls == kFloorOnly) add_box(sim, a, walls == kPlanes);
  if (walls == kMesh) {
    auto m = std::make_shared<TriangleMesh>();
    const int n = 20;
    const double h = 2 * kL / n;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const Vec3 p{-kL + i * h, -kL + j * h, 0};
        m->add_triangle(p, p + Vec3{h, 0, 0}, p + Vec3{h, h, 0});
        m->add_triangle(p, p + Vec3{h, h, 0}, p + Vec3{0, h, 0});
      }
    sim.add_wall({std::shared_ptr<const TriangleMesh>(m), Motion::fixed(), a, "mesh floor"});
    sim.add_wall({PlaneWall{{-kL, 0, 0}, {1, 0, 0}}, Motion::fixed(), a, "x-"});
    sim.add_wall({PlaneWall{{kL, 0, 0}, {-1, 0, 0}}, Motion::fixed(), a, "x+"});
    sim.add_wall({PlaneWall{{0, -kL, 0}, {0, 1, 0}}, Motion::fixed(), a, "y-"});
    sim.add_wall({PlaneWall{{0, kL, 0}, {0, -1, 0}}, Motion::fixed(), a, "y+"});
  }
  for (const auto& p : pk.particles) sim.add_particle(p);
  sim.initialise();
  for (int k = 0; k < 20; ++k) sim.step();
  for (auto _ : state) sim.step();
  const double n = static_cast<double>(sim.particles().size());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  state.counters["bytes_per_particle"] = static_cast<double>(sim.memory_bytes()) / n;
  state.counters["contacts_per_particle"] =
      static_cast<double>(sim.contact_count() + sim.wall_contact_count()) / n;
  state.counters["threads"] = omp_get_max_threads();
}

}  // namespace

BENCHMARK_CAPTURE(run, hertz_box, ContactModel::kHertz, kPlanes)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, hertz_mindlin_box, ContactModel::kHertzMindlin, kPlanes)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, hertz_mindlin_epsd_box, ContactModel::kHertzMindlinEpsd, kPlanes)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, hertz_mindlin_epsd_floor_only, ContactModel::kHertzMindlinEpsd, kFloorOnly)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, hertz_mindlin_epsd_mesh_floor_box, ContactModel::kHertzMindlinEpsd, kMesh)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, hertz_mindlin_epsd_no_walls_no_gravity, ContactModel::kHertzMindlinEpsd, kNoWalls)
    ->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
