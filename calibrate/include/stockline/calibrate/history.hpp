#pragma once
// The evaluation history of a calibration: every evaluation (parameters, seeds, per-replicate angles,
// times and statuses) in the order it finished. Saved as an HDF5 file of kind "calibration"
// (docs/hdf5-layout.md) after every evaluation, atomically (core::H5Writer), so a killed calibration
// leaves the last complete history behind and a restart with the same command replays it.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stockline/core/signature.hpp"
#include "stockline/core/store.hpp"

namespace stockline::calibrate {

// The signature of a history holds the resolved config keys of the objective (core::Config::resolved()).
inline constexpr const char* kSignatureResolved = "resolved-config";

// Phases of a calibration, in the order they run.
inline constexpr const char* kPhaseScan = "scan";  // sensitivity scan of the calibrated parameters
inline constexpr const char* kPhaseCandidates =
    "candidate-scan";  // scan of the other candidates (not identifiable case)
inline constexpr const char* kPhaseOptimise = "optimise";  // points NLopt asked for
inline constexpr const char* kPhaseRecheck = "recheck";    // best point with fresh seeds

// One evaluation: R replicates at one parameter vector.
struct Evaluation {
  std::string phase;
  std::vector<double> values;         // one per objective parameter (full vector, fixed ones included)
  std::vector<std::uint64_t> seeds;   // one per replicate
  std::vector<double> angle_deg;      // per replicate (NaN where failed)
  std::vector<double> time_s;         // per replicate wall time
  std::vector<std::int64_t> status;   // per replicate: 0 ok, 1 failed
  std::vector<std::string> messages;  // per replicate ("" when ok)
  double wall_s = 0.0;                // wall time of the whole evaluation (replicates run in parallel)
  double cpu_s = 0.0;                 // CPU time of the whole evaluation, all threads (NaN: not recorded)

  bool ok() const;            // every replicate succeeded
  double mean_deg() const;    // mean angle over the replicates (NaN unless ok)
  double stderr_deg() const;  // standard error of that mean: sample sd / sqrt(R) (NaN unless ok, 0 for R = 1)
  double sd_deg() const;      // sample standard deviation over replicates
};

class History {
 public:
  // Header: what the history belongs to. `signature` identifies the objective; `parameter_names` and
  // `parameter_units` name the entries of Evaluation::values.
  struct Header {
    std::string objective;
    core::Signature signature;
    // How the signature was made: kSignatureResolved (the objective's resolved config keys); "" in a
    // history written before that (a hand-made key list), which is read but never resumed.
    std::string signature_source = kSignatureResolved;
    std::vector<std::string> parameter_names;
    std::vector<std::string> parameter_units;
  };

  History() = default;
  explicit History(Header h) : header_(std::move(h)) {}

  // Load a history file written by save(). InputError if it is not a calibration history.
  static History load(const std::filesystem::path& path);

  const Header& header() const { return header_; }
  const std::vector<Evaluation>& evaluations() const { return evals_; }
  // The first evaluation with exactly these values (bitwise) and seeds, if any.
  const Evaluation* find(const std::vector<double>& values, const std::vector<std::uint64_t>& seeds) const;
  void append(Evaluation e) { evals_.push_back(std::move(e)); }

  // Write the whole history to `path` atomically, with provenance; `extra` adds the settings and, at the
  // end, the summary.
  void save(const std::filesystem::path& path, const core::Provenance& prov,
            const std::function<void(core::H5Writer&)>& extra = {}) const;

 private:
  Header header_;
  std::vector<Evaluation> evals_;
};

}  // namespace stockline::calibrate
