#pragma once
// Validation of growth-model stock lines against DEM stock lines by the volume-ratio error (Wu et al. 2024,
// Eq. 14-18), reported so that a number can confirm or refute something (docs/growth-model.md,
// "Validation"):
//  - the reference is the mean stock line of one or more DEM `charging` runs of one case (one run: itself);
//  - the floor is the same error between the reference and independent replicas of it (further DEM runs of
//    the case grouped into ensembles of the reference's size): what two realisations of the DEM differ by;
//    or, without replicas, estimated from the spread of the reference's own members (split floor: the error
//    between the means of two halves of the ensemble, scaled to two ensembles of its full size);
//  - do-nothing takes the reference's line k - 1 as the prediction of its line k;
//  - each model in two modes: free run (each circle on the model's own previous line, as `stockline growth`
//    ran it) and one-step (each circle grown on the reference's line k - 1, run here);
//  - two readings of V in Eq. 18: the volume charged in this circle, and the volume charged up to and
//    including it.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "stockline/core/store.hpp"
#include "stockline/growth/results_io.hpp"

namespace stockline::growth {

enum class VolumeReading { kCircle, kCumulative };
const char* to_string(VolumeReading v);  // "circle", "cumulative"

// The mean stock line of DEM runs of one case, circle by circle (on the first run's radii; the circle count
// is the smallest of the runs'); masses averaged; bulk density: the mean of the runs'. One run: itself.
StockLineSet ensemble_mean(const std::vector<StockLineSet>& runs);

// V_n (Eq. 17) between two polylines, resampled onto common nodes (see volume_ratio_error).
double enclosed_between(const CircleLine& a, const CircleLine& b, std::size_t nodes);

// Line a(k-1) + [b(k) - b(k-1)] on a's radii: b's increment of circle k grafted onto a's previous line
// (the one-step analogue of comparing two DEM runs).
CircleLine grafted(const CircleLine& a_previous, const CircleLine& b_previous, const CircleLine& b);

struct Comparison {
  std::vector<double> enclosed;  // V_n per circle [m^3] (NaN where the circle was not solved)
  std::vector<double> er(const std::vector<double>& volume) const;  // V_n / V per circle
};

struct ModelValidation {
  Comparison free_run;
  std::optional<Comparison> one_step;
  std::vector<int> free_flags, one_step_flags;  // per circle: 1 negative rise, 2 reaches the wall, 4 failed
  std::vector<std::string> one_step_failures;   // per circle ("" where solved)
  std::vector<CircleLine> free_lines, one_step_lines;
};

struct FloorEstimate {
  std::vector<std::string> groups;  // the files of each replica ensemble (split floor: each half), joined
  Comparison free_run, one_step;    // mean over the replica ensembles (split floor: over the splits, scaled)
  std::size_t replicas = 0;         // replica ensembles compared (split floor: splits)
  double scale = 1.0;               // split floor: the factor applied to the halves' error (1 for replicas)
};

// The split floor of an ensemble of N >= 2 runs: each split of the members into two halves of sizes a =
// floor(N / 2) and b = N - a (contiguous in cyclic order: for even N the a distinct splits, for odd N all
// N), the halves' mean lines compared as the replica floor compares two ensembles (free run and one-step),
// averaged over the splits and scaled by sqrt((2 / N) / (1 / a + 1 / b)). The scale is what turns the
// difference of two means of a and b runs into that of two means of N runs when the runs scatter
// independently about one expectation (the difference's standard deviation goes as sqrt(1/a + 1/b), and
// V_n is linear in it): the floor two disjoint ensembles of N would give, from N runs instead of 2N.
double split_floor_scale(std::size_t n);

struct Validation {
  std::vector<std::string> reference_files;
  std::size_t circles = 0;
  std::vector<std::string> models;
  std::vector<double> charged_volume, cumulative_volume;  // V per circle, and its running sum [m^3]
  std::vector<double> apparent_volume;  // the reference's stock-line increment per circle (full ring) [m^3]
  std::string volume_source;            // "dem" or "model"
  std::optional<FloorEstimate> floor;   // absent: no replica given, no floor known
  std::optional<FloorEstimate> split_floor;  // from the reference's own members (asked for, N >= 2)
  Comparison do_nothing;
  std::map<std::string, ModelValidation> per_model;
  std::vector<CircleLine> reference;  // the reference's lines (ensemble mean)
  std::vector<std::string> warnings;

  const std::vector<double>& volume(VolumeReading r) const {
    return r == VolumeReading::kCircle ? charged_volume : cumulative_volume;
  }
};

struct ValidationInputs {
  std::map<std::string, StockLineSet> free_run;  // by model, from the growth file
  std::vector<std::string> order;
  std::map<std::string, ModelRun> one_step;  // optional, by model
  std::vector<StockLineSet> reference_runs;  // >= 1
  std::vector<StockLineSet> replica_runs;    // further runs of the same case, for the floor
  std::size_t nodes = 0;                     // 0: the finer grid of each pair
  bool split_floor = false;                  // also estimate the floor from the reference's spread
};

Validation validate(const ValidationInputs& in);

// The previous lines a one-step run grows on: the reference's initial line (flat z = 0 when it has none),
// then its line after each circle, each resampled onto `nodes` nodes on [0, radius].
std::vector<StockLine> one_step_previous(const StockLineSet& reference, double radius, std::size_t nodes);

void write_validation(core::H5Writer& w, const Validation& v, const std::filesystem::path& model_file);

}  // namespace stockline::growth
