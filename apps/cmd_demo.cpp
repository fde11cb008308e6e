// stockline demo: End-to-end demo: calibration, quick charging, refit, growth model, validation, report.
#include "common.hpp"

namespace stockline::app {

void register_demo(CLI::App& app) {
  auto* sub = app.add_subcommand("demo", "End-to-end demo: calibration, quick charging, refit, growth model, validation, report. [not built yet]");
  sub->allow_extras();
  sub->callback([] { run(guarded([]() -> int { not_built("stockline demo", "issue 8"); })); });
}

}  // namespace stockline::app
