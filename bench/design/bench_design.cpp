// Design speed: the recovery design of configs/design/recover-4-rings.toml (four rings, 1-4 circles each,
// multistart BOBYQA, rounding and polish; goal < 2 s on one core), against one evaluation of a ten-circle
// program by the growth model measured in the same run (the design's unit of work).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "stockline/core/store.hpp"
#include "stockline/design/config.hpp"
#include "stockline/design/designer.hpp"
#include "stockline/growth/growth_config.hpp"
#include "stockline/growth/results_io.hpp"

using namespace stockline;

namespace {

namespace fs = std::filesystem;
const fs::path kDir = fs::path(STOCKLINE_SOURCE_DIR) / "configs/design";

// The target: the known program's growth result, written once per process.
const fs::path& target() {
  static const fs::path f = [] {
    const fs::path p =
        fs::temp_directory_path() / ("stockline_bench_design_" + std::to_string(::getpid()) + ".h5");
    core::Config c = core::Config::load_file(kDir / "known-4-rings.toml");
    core::Section root = c.root();
    root.choice("kind", {"growth"}, "kind");
    growth::GrowthConfig gc = growth::parse_growth_config(root);
    const auto res = growth::run_growth(gc.setup);
    core::H5Writer w(p);
    w.provenance({"bench", "known-4-rings.toml", c.provenance_text(), 0});
    growth::write_growth(w, gc, res);
    w.commit();
    return p;
  }();
  return f;
}

design::DesignConfig config() {
  core::Config c = core::Config::load_file(kDir / "recover-4-rings.toml");
  c.set("target.file=\"" + target().string() + "\"");
  core::Section root = c.root();
  root.choice("kind", {"design"}, "kind");
  return design::parse_design_config(root);
}

void BM_Design4Rings(benchmark::State& st) {
  const design::DesignConfig cfg = config();
  std::size_t evals = 0;
  double err = 0.0;
  for (auto _ : st) {
    const design::DesignResult r = design::run_design(cfg);
    evals = r.evaluations;
    err = r.best_error;
    benchmark::DoNotOptimize(r.best.data());
  }
  st.counters["evaluations"] = static_cast<double>(evals);
  st.counters["error_pct"] = 100.0 * err;
}
BENCHMARK(BM_Design4Rings)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_OneEvaluation10Circles(benchmark::State& st) {
  const design::DesignConfig cfg = config();
  design::Problem p(cfg, 4, {3, 3, 2, 2});
  const design::Program known{{37.0, 3, 0.25}, {33.0, 3, 0.25}, {29.0, 2, 0.25}, {25.0, 2, 0.25}};
  for (auto _ : st) {
    const design::Evaluation e = p.evaluate(known);
    benchmark::DoNotOptimize(e.error);
  }
}
BENCHMARK(BM_OneEvaluation10Circles)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
