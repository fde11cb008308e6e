#pragma once
// The calibration driver: fits objective parameters (default: the coke-coke rolling viscous damping
// ratio eta_r, the seed's Eq. (8)) so that the mean simulated angle of repose matches a target angle
// (default 34 deg, the seed's natural repose angle of coke, Table 2).
//
//   f(x) = (mean_r angle(x, s_r) - target)^2          [deg^2], r = 1..R replicates
//
// Noise is handled with common random numbers (the same seeds s_1..s_R at every point) and each
// evaluation carries the standard error of its mean. Steps:
//   1. sensitivity scan across the bounds of each calibrated parameter (and, if one is not
//      identifiable, of the other candidate parameters, to name the one that is); stop unless forced;
//   2. NLopt (algorithm by name) on f within the bounds, with an evaluation and time budget, a parameter
//      tolerance and a stop once |mean - target| <= stop_within_noise x standard error;
//   3. the best point re-checked with fresh seeds; calibrated value +- (noise / local slope).
// Every evaluation is appended to the history file as it finishes; a restart with the same settings
// answers already finished evaluations from the history (NLopt's derivative-free algorithms are
// deterministic, so it asks for the same points again) and continues where the run stopped.
#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "stockline/calibrate/history.hpp"
#include "stockline/calibrate/objective.hpp"
#include "stockline/core/store.hpp"

namespace stockline::calibrate {

// The NLopt algorithms the driver offers (names as NLopt spells them).
const std::vector<std::string>& supported_algorithms();

// Penalty returned to NLopt for a failed evaluation (deg^2): (90 deg)^2 is above any reachable f.
inline constexpr double kFailurePenalty = 8100.0;

struct FreeParameter {
  std::size_t index = 0;  // into Objective::parameters()
  double lower = 0.0, upper = 1.0;
  double start = 0.0;
  double tolerance = 0.0;  // absolute stopping tolerance on the parameter (NLopt xtol_abs)
};

struct Settings {
  double target_deg = 34.0;  // in (0, 90)
  std::vector<FreeParameter> free;
  // Values of every objective parameter when not calibrated (size = objective parameters).
  std::vector<double> fixed_values;
  std::vector<std::uint64_t> seeds;          // common random numbers: one seed per replicate
  std::vector<std::uint64_t> recheck_seeds;  // fresh seeds for the final re-check (disjoint from seeds)
  // Optimiser.
  std::string algorithm = "LN_BOBYQA";
  int max_evaluations = 12;   // NLopt's budget (optimise phase); > 0
  double max_time_s = 0.0;    // NLopt wall-time budget of this invocation; 0: none
  double initial_step = 0.1;  // fraction of each parameter's range
  double stop_within_noise =
      1.0;  // stop when |mean - target| <= this x noise floor (2 standard errors; 0: never)
  bool start_from_scan = true;  // one free parameter: start where the scan line crosses the target
  // Sensitivity scan.
  bool scan = true;
  int scan_points = 2;               // points across [lower, upper] incl. both bounds (>= 2), plus the start
  double identifiable_factor = 2.0;  // identifiable iff effect >= factor x noise
  std::vector<std::size_t> candidates;  // other parameters to scan when one is not identifiable
  // Calibrated instead, with their default bounds, when the scan stops the run (not identifiable, out of
  // reach); see fallback_settings().
  std::vector<std::size_t> fallback;
  bool force = false;  // optimise even when not identifiable
  // Execution.
  int threads = 0;  // replicates run in parallel on this many threads (0: hardware concurrency)
};

// Result of the sensitivity scan for one parameter.
struct ScanLine {
  std::size_t index = 0;
  std::string name;
  bool calibrated = false;  // one of the free parameters (else a candidate)
  double lower = 0.0, upper = 0.0;
  std::vector<double> x, angle_deg, stderr_deg;  // ok points along the line, sorted by x
  int failed_points = 0;
  double effect_deg = 0.0;  // max - min of the angle over the line
  double noise_deg = 0.0;   // largest standard error over the line's points
  bool assessed = false;    // at least two ok points
  bool identifiable = false;
};

struct Summary {
  std::string status;   // "converged" (best within the noise floor of the target), "not_reached",
                        // "not_identifiable" (stopped after the scan), "out_of_reach" (identifiable, but
                        // the scan misses the target by more than the noise floor; stopped after the
                        // candidate scan), "failed" (no usable evaluation)
  std::string message;  // plain-language account (also printed)
  std::string nlopt_result;
  std::vector<ScanLine> scan;
  std::string suggestion;  // an identifiable candidate, when the calibrated one is not (or is out of reach)
  double pooled_sd_deg = 0.0;    // pooled replicate standard deviation of the scan evaluations
  double noise_floor_deg = 0.0;  // 2 x pooled_sd / sqrt(R): "within the noise" means |mean - target| <= this
  // Best point (among common-seed evaluations).
  std::vector<double> best_values;  // full vector
  double best_mean_deg = 0.0, best_stderr_deg = 0.0, best_objective = 0.0;
  // Re-check with fresh seeds.
  bool rechecked = false;
  double recheck_mean_deg = 0.0, recheck_stderr_deg = 0.0;
  bool recheck_agrees =
      false;  // |recheck - best| <= 3 sqrt(se_fresh^2 + se_common^2): fresh seeds confirm the best
  // Per free parameter: calibrated value, uncertainty sqrt(se_fresh^2 + (best - target)^2) / |local slope|,
  // slope.
  std::vector<double> value, uncertainty, slope_deg_per_unit;
  std::vector<std::string> slope_source;
  // Counts.
  int evaluations_total = 0;  // in the history
  int evaluations_run = 0;    // run in this invocation (the rest were replayed)
  int evaluations_replayed = 0;
  int evaluations_to_target =
      0;  // evaluations (all phases, in order) until one was within the noise floor; 0: never
  int replicate_runs_total = 0;
  int failed_evaluations = 0;
  double wall_s = 0.0;  // this invocation
};

// Thrown by an objective (or the on_evaluation hook) to stop the calibration at once, as a kill would:
// the history so far stays on disk, nothing is turned into a penalty.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Hooks {
  // After each evaluation (replayed = answered from the history).
  std::function<void(const Evaluation&, bool replayed, int index)> on_evaluation;
  // Log lines (scan report, warnings); default: none.
  std::function<void(const std::string&)> log;
};

class Driver {
 public:
  // `history_path`: where the history lives; an existing file there is resumed (InputError if it belongs
  // to another problem). `prov`: provenance written into the file.
  Driver(const Objective& objective, Settings settings, std::filesystem::path history_path,
         core::Provenance prov);
  // Check settings against the objective (bounds, names, budget...); InputError with a clear message.
  // Called by run() before anything is evaluated.
  void validate() const;
  Summary run(const Hooks& hooks = {});
  const History& history() const { return history_; }

 private:
  Evaluation evaluate(const std::vector<double>& values, const std::vector<std::uint64_t>& seeds,
                      const std::string& phase, bool& replayed);
  const Evaluation& evaluate_logged(const std::vector<double>& values,
                                    const std::vector<std::uint64_t>& seeds, const std::string& phase);
  void save(const Summary* summary) const;
  std::vector<double> full(const std::vector<double>& x) const;
  double objective_value(const Evaluation& e) const;

  const Objective& objective_;
  Settings s_;
  std::filesystem::path path_;
  core::Provenance prov_;
  History history_;
  std::deque<Evaluation>
      session_;  // evaluations of this invocation in request order (incl. replays); stable references
  Hooks hooks_;
  int run_count_ = 0, replay_count_ = 0;
};

// The settings of the fallback calibration: the `fallback` parameters free (default bounds, start at the
// nominal value kept inside them, tolerance 1 % of the range), everything else at its nominal value, the
// rest of `s` unchanged. Its evaluations share the history of the first run (same objective and seeds).
Settings fallback_settings(const Settings& s, const Objective& objective);

// JSON form of a summary (for --json).
nlohmann::json to_json(const Summary& s, const Objective& objective, const Settings& settings);
// Human-readable report.
std::string to_text(const Summary& s, const Objective& objective, const Settings& settings);

}  // namespace stockline::calibrate
