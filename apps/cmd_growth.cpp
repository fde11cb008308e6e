// stockline growth: Run the self-adaption stock-line growth model (and its baselines) for a charging program.
#include "common.hpp"

namespace stockline::app {

void register_growth(CLI::App& app) {
  auto* sub = app.add_subcommand("growth", "Run the self-adaption stock-line growth model (and its baselines) for a charging program. [not built yet]");
  sub->allow_extras();
  sub->callback([] { run(guarded([]() -> int { not_built("stockline growth", "growth/, issue 7"); })); });
}

}  // namespace stockline::app
