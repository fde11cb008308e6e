// stockline bench: Built-in benchmarks (DEM throughput, growth model).
#include "common.hpp"

namespace stockline::app {

void register_bench(CLI::App& app) {
  auto* sub = app.add_subcommand("bench", "Built-in benchmarks (DEM throughput, growth model). [not built yet]");
  sub->allow_extras();
  sub->callback([] { run(guarded([]() -> int { not_built("stockline bench", "issues 3 and 7"); })); });
}

}  // namespace stockline::app
