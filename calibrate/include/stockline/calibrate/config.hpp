#pragma once
// The `kind = "calibration"` config (docs/calibration.md has the full reference):
//
//   kind = "calibration"
//   objective = "repose"            # or "analytic" (a noisy analytic stand-in, for trying the driver)
//   target_angle_deg = 34.0         # the measured angle of repose, in (0, 90)
//   replicates = 4                  # R: replicates per evaluation (common random numbers)
//   seed = 1                        # seeds seed .. seed+R-1 at every point
//   recheck_seed = 1001             # fresh seeds for the final re-check
//   [[parameter]]                   # default: one entry, eta_r with its default bounds
//   name = "eta_r"  lower = 0.05  upper = 1.0  start = 0.32  tolerance = 0.005
//   [optimizer]  algorithm, max_evaluations, max_time_s, initial_step, stop_within_noise, start_from_scan
//   [scan]       enabled, points, identifiable_factor, candidates
//   [scene]      the repose-test scene (objective = "repose"), as in configs/scenes/
//   [analytic]   the analytic objective (objective = "analytic")
#include <memory>

#include "stockline/calibrate/driver.hpp"
#include "stockline/calibrate/objective.hpp"
#include "stockline/core/config.hpp"

namespace stockline::calibrate {

// Everything except `objective` and the objective's own table, validated against `objective`'s
// parameters: names, bounds inside the allowed range, lower < upper, start inside, budget > 0, ...
Settings parse_settings(core::Section& root, const Objective& objective);

struct CalibrationProblem {
  std::unique_ptr<Objective> objective;
  Settings settings;
};

// The whole config: builds the objective named by `objective` from its table, then the settings.
// Defined in stockline::calibrate (the repose objective needs the DEM module; without it, objective =
// "repose" is refused with a message saying so).
CalibrationProblem parse_calibration(core::Section& root);

// True when this build has the repose-test objective (the DEM module was built).
bool has_repose_objective();

}  // namespace stockline::calibrate
