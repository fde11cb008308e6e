#pragma once
// The `kind = "calibration"` config (docs/calibration.md has the full reference):
//
//   kind = "calibration"
//   objective = "repose"            # or "analytic" (a noisy analytic stand-in, for trying the driver)
//   target_angle_deg = 34.0         # the measured angle of repose, in (0, 90)
//   replicates = 4                  # R: replicates per evaluation (common random numbers)
//   seed = 1                        # seeds seed .. seed+R-1 at every point
//   recheck_seed = 1001             # fresh seeds for the final re-check
//   calibrate = ["material.particle_particle.rolling_damping"]   # key paths (or aliases: "eta_r")
//   [parameter."material.particle_particle.rolling_damping"]     # or [parameter.eta_r]; optional
//   lower = 0.05  upper = 1.0  start = 0.32  tolerance = 0.005
//   [optimizer]  algorithm, max_evaluations, max_time_s, initial_step, stop_within_noise, start_from_scan
//   [scan]       enabled, points, identifiable_factor, candidates
//   [scene]      the repose-test scene (objective = "repose"), as in configs/scenes/
//   [analytic]   the analytic objective (objective = "analytic")
#include <memory>

#include "stockline/calibrate/driver.hpp"
#include "stockline/calibrate/objective.hpp"
#include "stockline/core/config.hpp"
#include "stockline/core/contact_file.hpp"

namespace stockline::calibrate {

// Everything except `objective`, `calibrate` (`wanted`, already read) and the objective's own table,
// validated against `objective`'s parameters: names (key paths or aliases), bounds inside the allowed
// range, lower < upper, start inside, budget > 0, ...
Settings parse_settings(core::Section& root, const Objective& objective,
                        const std::vector<std::string>& wanted);

struct CalibrationProblem {
  std::unique_ptr<Objective> objective;
  Settings settings;
};

// The whole config: builds the objective named by `objective` from its table, then the settings.
// Defined in stockline::calibrate (the repose objective needs the DEM module; without it, objective =
// "repose" is refused with a message saying so).
CalibrationProblem parse_calibration(core::Section& root);

// `kind = "phi0-calibration"` (docs/calibration.md, "The calibrated phi0 table"): one calibration per phi0
// level, the base calibration config with the level as its target angle.
//   calibration = "phi0/base.toml"     # a kind = "calibration" config (relative to this one)
//   levels_deg = [28.5, 31.5, 34.5, 37.5]
//   runs = "phi0/runs"                 # per level: phi0-<level>.h5 (history) and phi0-<level>-contact.toml
//   table = "phi0-table.toml"          # the table written
struct Phi0Calibration {
  std::string calibration;  // paths resolved against the config's folder
  std::vector<double> levels_deg;
  std::string runs_dir, table;
  std::string heap;  // the base scene's heap, in words
  // The base scene's coke-coke rolling coefficients: a row keeps the one its level did not calibrate.
  double nominal_mu_r = 0.35, nominal_eta_r = 0.32;
};
// Reads the root (not `kind`; calls finish()) and validates the base calibration config by parsing it.
Phi0Calibration parse_phi0_calibration(core::Section& root);

// True when this build has the repose-test objective (the DEM module was built).
bool has_repose_objective();

// The contact-parameter file of a calibration that ended with a value (core/contact_file.hpp): the
// calibrated values and uncertainties by key path, the angle reached (the fresh-seed re-check when there is
// one), the cost from the history, and for the repose objective the scene's material and fidelity.
core::ContactFile contact_file_of(const Summary& s, const Objective& objective, const Settings& settings,
                                  const History& history);

}  // namespace stockline::calibrate
