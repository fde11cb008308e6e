// stockline calibrate: Calibrate DEM contact parameters (default: rolling damping) against a measured angle of repose with NLopt.
#include "common.hpp"

namespace stockline::app {

void register_calibrate(CLI::App& app) {
  auto* sub = app.add_subcommand("calibrate", "Calibrate DEM contact parameters (default: rolling damping) against a measured angle of repose with NLopt. [not built yet]");
  sub->allow_extras();
  sub->callback([] { run(guarded([]() -> int { not_built("stockline calibrate", "calibrate/, issue 5"); })); });
}

}  // namespace stockline::app
