#include "stockline/dem/heap_benchmark.hpp"

#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <numbers>

#include "stockline/core/errors.hpp"

namespace stockline::dem {

namespace {
// User + system time of this process, all threads, s.
double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

Simulation make_heap_simulation(const HeapBenchConfig& cfg) {
  SimulationSettings s;
  s.model = cfg.model;
  s.law.damping = cfg.damping;
  s.dt_s = cfg.dt_s;
  s.seed = cfg.seed;
  s.health.every_steps = 1000;
  // The step and skin from the size distribution (what the poured column gives), so a restart from a
  // checkpoint, which has no particles when the scene is built, gets the same.
  s.r_min_m = SizeDistribution::coke_table2().min_radius();
  Simulation sim(s);
  const MaterialId coke = sim.add_material({"coke", 5e6, 0.22, 1000});
  const MaterialId wall = sim.add_material({"wall", 5e6, 0.22, 1000});
  sim.set_interaction(coke, coke, {0.18, 0.57, 0.35, 0.32});
  sim.set_interaction(coke, wall, {0.17, 0.50, 0.30, 0.64});
  sim.set_interaction(wall, wall, {0.17, 0.50, 0.30, 0.64});
  sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), wall, "floor"});
  return sim;
}

void fill_heap_column(Simulation& sim, const HeapBenchConfig& cfg) {
  const SizeDistribution d = SizeDistribution::coke_table2();
  const double mean_vol = d.mean_mass(1.0);
  const double area = std::numbers::pi * cfg.column_radius_m * cfg.column_radius_m;
  const double height = static_cast<double>(cfg.particles) * mean_vol / cfg.solid_fraction / area;
  const std::size_t got =
      sim.fill_region(CylinderRegion{{0, 0, cfg.column_bottom_m}, cfg.column_radius_m, height}, d, 0,
                      cfg.particles, cfg.seed);
  if (got != cfg.particles)
    throw core::InputError("heap benchmark: placed only " + std::to_string(got) + " of " +
                           std::to_string(cfg.particles) + " particles; lower solid_fraction");
}

HeapBenchResult run_heap_benchmark(Simulation& sim, const HeapBenchConfig& cfg) {
  sim.initialise();
  sim.step();  // first force evaluation and neighbour build outside the timing
  const std::int64_t s0 = sim.step_count();
  double psteps = 0.0;
  const double c0 = process_cpu_s();
  const auto t0 = std::chrono::steady_clock::now();
  for (std::int64_t k = 1; k < cfg.steps; ++k) {
    psteps += static_cast<double>(sim.particles().size());
    if (!sim.step()) break;
  }
  HeapBenchResult r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu_s = process_cpu_s() - c0;
  r.steps = sim.step_count() - s0;
  r.dt_s = sim.dt();
  r.particles = sim.particles().size();
  r.particle_steps_per_s = psteps / r.wall_s;
  r.memory_bytes = sim.memory_bytes();
  r.summary = sim.summary();
  return r;
}

void write_liggghts_data(const std::filesystem::path& file, const Simulation& sim) {
  std::ofstream o(file);
  if (!o) throw core::InputError(file.string() + ": cannot write");
  const auto& p = sim.particles();
  o.precision(17);
  o << "LIGGGHTS data file written by stockline (heap benchmark)\n\n"
    << p.size()
    << " atoms\n2 atom types\n\n-0.2 0.2 xlo xhi\n-0.2 0.2 ylo yhi\n-0.002 0.6 zlo zhi\n\nAtoms\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    o << i + 1 << " 1 " << 2 * p.radius[i] << " " << sim.materials()[p.material[i]].density_kg_per_m3 << " "
      << p.x[i].x << " " << p.x[i].y << " " << p.x[i].z << "\n";
  // Velocities (atom_style sphere/granular: id vx vy vz wx wy wz), so a restart from a settled state
  // starts LIGGGHTS from the same motion (contact history is not carried over).
  o << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    o << i + 1 << " " << p.v[i].x << " " << p.v[i].y << " " << p.v[i].z << " " << p.w[i].x << " " << p.w[i].y
      << " " << p.w[i].z << "\n";
}

void write_particle_dump(const std::filesystem::path& file, const Simulation& sim) {
  std::ofstream o(file);
  if (!o) throw core::InputError(file.string() + ": cannot write");
  const auto& p = sim.particles();
  o.precision(10);
  for (std::size_t i = 0; i < p.size(); ++i)
    o << p.id[i] + 1 << " " << p.radius[i] << " " << p.x[i].x << " " << p.x[i].y << " " << p.x[i].z << "\n";
}

}  // namespace stockline::dem
