// stockline study: case sweeps (`study sweep`, issue 4) and accuracy-versus-time studies (`study accuracy`,
// apps/study_accuracy.cpp).
#include "common.hpp"
#include "study_accuracy.hpp"

namespace stockline::app {

void register_study(CLI::App& app) {
  auto* sub = app.add_subcommand("study", "Case sweeps (study sweep) and accuracy-versus-time studies (study accuracy).");
  sub->require_subcommand(1);
  add_study_accuracy(*sub);
  // `study sweep` (issue 4) is registered here by the scenes code.
  auto* sweep = sub->add_subcommand("sweep", "Run a set of charging cases, one HDF5 file per case. [not built yet]");
  sweep->allow_extras();
  sweep->callback([] { run(guarded([]() -> int { not_built("stockline study sweep", "dem/ scenes, issue 4"); })); });
}

}  // namespace stockline::app
