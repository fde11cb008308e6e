// stockline refit: Fit the quadratic angle-height law (Eq. 9) per case and the coefficient surfaces (Eq. 10-13) with Ceres.
#include "common.hpp"

namespace stockline::app {

void register_refit(CLI::App& app) {
  auto* sub = app.add_subcommand("refit", "Fit the quadratic angle-height law (Eq. 9) per case and the coefficient surfaces (Eq. 10-13) with Ceres. [not built yet]");
  sub->allow_extras();
  sub->callback([] { run(guarded([]() -> int { not_built("stockline refit", "fit/, issue 6"); })); });
}

}  // namespace stockline::app
