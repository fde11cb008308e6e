#pragma once
// The heap benchmark scene shared by `stockline bench dem-heap`, bench/dem/bench_dem_heap and the LIGGGHTS
// peer script (bench/dem/peer_liggghts.sh): the seed's coke (Table 2 sizes, G = 5 MPa, nu = 0.22,
// rho = 1000 kg/m3; Table 4 coke-coke and coke-wall coefficients), a loose random column of particles
// (solid fraction ~0.3) above a flat floor at z = 0 that rains down and forms a heap. Both codes start from
// the same particle file and run the same number of steps with the same dt (docs/benchmarks-dem.md).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "stockline/dem/simulation.hpp"

namespace stockline::dem {

struct HeapBenchConfig {
  std::size_t particles = 20000;
  double column_radius_m = 0.025;
  double solid_fraction = 0.3;   // of the initial column, 1
  double column_bottom_m = 0.0;  // bottom of the column region (on the floor), m
  double dt_s = 0.0;             // 0: automatic (0.2 min(T_R, t_c)), s
  std::int64_t steps = 1000;
  ContactModel model = ContactModel::kHertzMindlinEpsd;
  DampingMode damping = DampingMode::kFormula;  // the LIGGGHTS/EDEM damping, for a like-for-like comparison
  std::uint64_t seed = 2024;
};

struct HeapBenchResult {
  std::int64_t steps = 0;
  double dt_s = 0.0;
  double wall_s = 0.0;
  double cpu_s = 0.0;  // user + system time of the process (all threads) over the timed steps, s
  double particle_steps_per_s = 0.0;
  std::size_t particles = 0;
  std::size_t memory_bytes = 0;
  RunSummary summary;
};

// The scene's simulation with its floor and materials (no particles yet).
Simulation make_heap_simulation(const HeapBenchConfig& cfg);
// Place the initial column (deterministic for cfg.seed).
void fill_heap_column(Simulation& sim, const HeapBenchConfig& cfg);
// Run `cfg.steps` steps and time them.
HeapBenchResult run_heap_benchmark(Simulation& sim, const HeapBenchConfig& cfg);
// LIGGGHTS read_data file (atom_style granular: id type diameter density x y z) of the current particles.
void write_liggghts_data(const std::filesystem::path& file, const Simulation& sim);
// Text dump "id radius x y z" per line (the format the repose script reads, same as our LIGGGHTS dump).
void write_particle_dump(const std::filesystem::path& file, const Simulation& sim);

}  // namespace stockline::dem
