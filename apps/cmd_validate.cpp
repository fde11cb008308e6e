// stockline validate: Volume-ratio error (Eq. 14-18) of growth-model stock lines against DEM stock lines, per circle.
#include "common.hpp"

namespace stockline::app {

void register_validate(CLI::App& app) {
  auto* sub = app.add_subcommand("validate", "Volume-ratio error (Eq. 14-18) of growth-model stock lines against DEM stock lines, per circle. [not built yet]");
  sub->allow_extras();
  sub->callback([] { run(guarded([]() -> int { not_built("stockline validate", "growth/, issue 7"); })); });
}

}  // namespace stockline::app
