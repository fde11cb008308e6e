// stockline simulate: Run a DEM scene (repose test, trajectory test, charging) from a TOML config into an HDF5 result.
#include "common.hpp"

namespace stockline::app {

void register_simulate(CLI::App& app) {
  auto* sub = app.add_subcommand("simulate", "Run a DEM scene (repose test, trajectory test, charging) from a TOML config into an HDF5 result. [not built yet]");
  sub->allow_extras();
  sub->callback([] { run(guarded([]() -> int { not_built("stockline simulate", "dem/ scenes, issue 4"); })); });
}

}  // namespace stockline::app
