// stockline study: Case sweeps and accuracy-versus-time studies.
#include "common.hpp"

namespace stockline::app {

void register_study(CLI::App& app) {
  auto* sub = app.add_subcommand("study", "Case sweeps and accuracy-versus-time studies. [not built yet]");
  sub->allow_extras();
  sub->callback([] { run(guarded([]() -> int { not_built("stockline study", "issues 4 and 8"); })); });
}

}  // namespace stockline::app
