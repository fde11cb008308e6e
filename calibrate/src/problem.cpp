// The calibration config as a whole: the objective named by `objective`, then the driver settings.
#include "stockline/calibrate/analytic_objective.hpp"
#include "stockline/calibrate/config.hpp"
#if STOCKLINE_CALIBRATE_WITH_DEM
#include "stockline/calibrate/repose_objective.hpp"
#endif

namespace stockline::calibrate {

bool has_repose_objective() { return STOCKLINE_CALIBRATE_WITH_DEM != 0; }

CalibrationProblem parse_calibration(core::Section& root) {
  CalibrationProblem p;
  const std::string kind =
      root.choice_or("objective", "repose", {"repose", "analytic"},
                     "what is calibrated: the DEM repose test, or the analytic stand-in");
  if (kind == "analytic") {
    auto t = root.table("analytic", "the analytic objective (objective = \"analytic\")");
    p.objective = std::make_unique<AnalyticObjective>(AnalyticObjective::parse(t));
  } else {
#if STOCKLINE_CALIBRATE_WITH_DEM
    auto t = root.table("scene", "the repose-test scene, as in configs/scenes/ (objective = \"repose\")");
    p.objective = std::make_unique<ReposeObjective>(ReposeObjective::parse(t));
#else
    root.fail("objective",
              "objective \"repose\" runs the DEM repose test, and the DEM module is not part of this "
              "build (configure with -DSTOCKLINE_WITH_DEM=ON), or use objective = \"analytic\"");
#endif
  }
  p.settings = parse_settings(root, *p.objective);
  root.finish();
  return p;
}

}  // namespace stockline::calibrate
