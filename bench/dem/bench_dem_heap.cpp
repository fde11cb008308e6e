// The heap scene for the LIGGGHTS comparison (bench/dem/peer_liggghts.sh, docs/benchmarks-dem.md).
//   bench_dem_heap [--particles N] [--steps S] [--dt DT] [--threads T] [--model NAME] [--damping
//   formula|exact]
//                  [--write-data FILE] [--dump FILE] [--checkpoint-out FILE] [--restart FILE]
// --checkpoint-out writes the state after the timed steps; --restart starts from such a checkpoint instead of
// the poured column (to time the settled heap alone, e.g. for a profile of the dense phase).
// Prints one line: key=value pairs (particles, steps, dt_s, wall_s, particle_steps_per_s, status, ...).
#include <omp.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "stockline/dem/heap_benchmark.hpp"

using namespace stockline::dem;

int main(int argc, char** argv) {
  HeapBenchConfig cfg;
  std::string data, dump, checkpoint_out, restart;
  int threads = 0;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&]() -> std::string {
      if (k + 1 >= argc) {
        std::cerr << a << ": missing value\n";
        std::exit(2);
      }
      return argv[++k];
    };
    if (a == "--particles")
      cfg.particles = std::stoul(next());
    else if (a == "--steps")
      cfg.steps = std::stoll(next());
    else if (a == "--dt")
      cfg.dt_s = std::stod(next());
    else if (a == "--threads")
      threads = std::stoi(next());
    else if (a == "--model")
      cfg.model = contact_model_from_string(next());
    else if (a == "--damping")
      cfg.damping = next() == "exact" ? DampingMode::kExactRestitution : DampingMode::kFormula;
    else if (a == "--seed")
      cfg.seed = std::stoull(next());
    else if (a == "--write-data")
      data = next();
    else if (a == "--dump")
      dump = next();
    else if (a == "--checkpoint-out")
      checkpoint_out = next();
    else if (a == "--restart")
      restart = next();
    else {
      std::cerr << "unknown option " << a << "\n";
      return 2;
    }
  }
  if (threads > 0) omp_set_num_threads(threads);
  try {
    Simulation sim = make_heap_simulation(cfg);
    if (restart.empty())
      fill_heap_column(sim, cfg);
    else
      sim.read_checkpoint(restart);
    sim.initialise();
    if (!data.empty()) write_liggghts_data(data, sim);
    const HeapBenchResult r = run_heap_benchmark(sim, cfg);
    if (!dump.empty()) write_particle_dump(dump, sim);
    if (!checkpoint_out.empty()) sim.write_checkpoint(checkpoint_out);
    std::printf(
        "particles=%zu steps=%lld dt_s=%.6g threads=%d wall_s=%.3f cpu_s=%.3f particle_steps_per_s=%.4g "
        "bytes_per_particle=%.0f contacts=%zu rebuilds=%lld status=%s\n",
        r.particles, static_cast<long long>(r.steps), r.dt_s, omp_get_max_threads(), r.wall_s, r.cpu_s,
        r.particle_steps_per_s, static_cast<double>(r.memory_bytes) / r.particles, sim.contact_count(),
        static_cast<long long>(r.summary.rebuilds), to_string(r.summary.status));
    return r.summary.ok() ? 0 : 3;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
}
