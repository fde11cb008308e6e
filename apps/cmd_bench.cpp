// stockline bench: built-in benchmarks. `dem-heap` is the DEM heap scene of the LIGGGHTS comparison
// (docs/benchmarks-dem.md). The growth model's benchmarks are Google Benchmark programs
// (build/release/bench/growth/bench_growth).
#include <omp.h>

#include <cstdio>
#include <iostream>

#include "common.hpp"
#include "stockline/dem/heap_benchmark.hpp"

namespace stockline::app {

void register_bench(CLI::App& app) {
  auto* sub = app.add_subcommand("bench", "Built-in benchmarks (DEM heap throughput).");
  sub->require_subcommand(1);
  struct Opts {
    std::size_t particles = 20000;
    long long steps = 2000;
    double dt = 0.0;
    std::string model = "hertz_mindlin_epsd";
    std::string damping = "formula";
    std::uint64_t seed = 2024;
    std::string data, dump;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* heap = sub->add_subcommand(
      "dem-heap", "DEM heap scene (coke, Table 2 sizes, column raining onto a floor): particle-steps/s");
  heap->add_option("--particles", o->particles, "number of particles")->capture_default_str();
  heap->add_option("--steps", o->steps, "steps to time")->capture_default_str();
  heap->add_option("--dt", o->dt, "time step in s (0: automatic)")->capture_default_str();
  heap->add_option("--model", o->model, "hertz | hertz_mindlin | hertz_mindlin_epsd")->capture_default_str();
  heap->add_option("--damping", o->damping, "formula (LIGGGHTS/EDEM) | exact")->capture_default_str();
  heap->add_option("--seed", o->seed, "seed of the initial column")->capture_default_str();
  heap->add_option("--write-data", o->data, "write the initial particles as a LIGGGHTS data file");
  heap->add_option("--dump", o->dump, "write the final particles (id radius x y z)");
  add_common(heap, o->common, "unused");
  heap->callback([o] {
    run(guarded([&] {
      apply_runtime(o->common);
      dem::HeapBenchConfig cfg;
      cfg.particles = o->particles;
      cfg.steps = o->steps;
      cfg.dt_s = o->dt;
      cfg.model = dem::contact_model_from_string(o->model);
      if (o->damping != "formula" && o->damping != "exact")
        throw core::InputError("--damping: expected formula or exact, got '" + o->damping + "'");
      cfg.damping = o->damping == "exact" ? dem::DampingMode::kExactRestitution : dem::DampingMode::kFormula;
      cfg.seed = o->seed;
      dem::Simulation sim = dem::make_heap_simulation(cfg);
      dem::fill_heap_column(sim, cfg);
      sim.initialise();
      if (!o->data.empty()) dem::write_liggghts_data(o->data, sim);
      const dem::HeapBenchResult r = dem::run_heap_benchmark(sim, cfg);
      if (!o->dump.empty()) dem::write_particle_dump(o->dump, sim);
      nlohmann::json j = {{"particles", r.particles},
                          {"steps", r.steps},
                          {"dt_s", r.dt_s},
                          {"threads", omp_get_max_threads()},
                          {"wall_s", r.wall_s},
                          {"particle_steps_per_s", r.particle_steps_per_s},
                          {"bytes_per_particle", static_cast<double>(r.memory_bytes) / r.particles},
                          {"status", dem::to_string(r.summary.status)}};
      if (o->common.json)
        emit_json(o->common, j);
      else
        std::cout << j.dump() << "\n";
      return r.summary.ok() ? 0 : 3;
    }));
  });
}

}  // namespace stockline::app
