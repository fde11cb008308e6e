// Growth-model speed: 15 circles on 500-node stock lines (goal < 5 ms on one core, so that a charging program
// can be optimised with thousands of evaluations), against baselines measured in the same run: one trajectory
// (chute ODE + intersection with the stock line) and the one-line model over the same 15 circles.
#include <benchmark/benchmark.h>

#include "stockline/core/units.hpp"
#include "stockline/growth/growth_config.hpp"

using namespace stockline;
using namespace stockline::growth;

namespace {

// The shipped scaled-furnace case, read from the source tree (its laws: configs/published/wu2024.toml).
const char* kConfig = STOCKLINE_SOURCE_DIR "/configs/growth/wu2024-scaled-furnace.toml";

GrowthSetup setup(std::size_t nodes) {
  core::Config c = core::Config::load_file(kConfig);
  core::Section root = c.root();
  root.choice("kind", {"growth"}, "kind");
  GrowthSetup g = parse_growth_config(root).setup;
  g.nodes = nodes;
  return g;
}

void BM_SelfAdaption15Circles(benchmark::State& st) {
  const GrowthSetup g = setup(static_cast<std::size_t>(st.range(0)));
  const auto model = make_self_adaption();
  for (auto _ : st) {
    ModelRun r = run_model(g, *model);
    benchmark::DoNotOptimize(r.circles.back().line.z.data());
  }
  st.counters["circles"] = 15;
}
BENCHMARK(BM_SelfAdaption15Circles)->Arg(500)->Arg(2000)->Unit(benchmark::kMillisecond);

void BM_OneLine15Circles(benchmark::State& st) {
  const GrowthSetup g = setup(static_cast<std::size_t>(st.range(0)));
  const auto model = make_one_line();
  for (auto _ : st) {
    ModelRun r = run_model(g, *model);
    benchmark::DoNotOptimize(r.circles.back().line.z.data());
  }
}
BENCHMARK(BM_OneLine15Circles)->Arg(500)->Unit(benchmark::kMillisecond);

void BM_TwoLine15Circles(benchmark::State& st) {
  const GrowthSetup g = setup(static_cast<std::size_t>(st.range(0)));
  const auto model = make_two_line();
  for (auto _ : st) {
    ModelRun r = run_model(g, *model);
    benchmark::DoNotOptimize(r.circles.back().line.z.data());
  }
}
BENCHMARK(BM_TwoLine15Circles)->Arg(500)->Unit(benchmark::kMillisecond);

// One trajectory: the chute ODE (sqrt(N_b^2 + N_s^2), 400 RK4 steps) and the intersection with a 500-node
// line.
void BM_SingleTrajectory(benchmark::State& st) {
  const GrowthSetup g = setup(500);
  Chute c = g.chute;
  c.inclination_rad = core::deg_to_rad(35.0);
  c.pivot_z_m = g.stock_line_depth_m + g.pivot_height_m;
  const StockLine bed = StockLine::flat(g.throat_radius_m, 500);
  for (auto _ : st) {
    const double v = chute_exit_speed(c);
    FlowLine l(release_at_tip(c, v));
    benchmark::DoNotOptimize(l.intersect(bed, g.throat_radius_m));
  }
}
BENCHMARK(BM_SingleTrajectory)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
