#pragma once
// A noisy analytic stand-in for the repose test, so the driver can be tested (and demonstrated) without
// a DEM run. The "angle" of parameter vector x and seed s is
//   angle(x, s) = base_deg + sum_i gain_deg_i * tanh((x_i - center_i) / width_i)
//               + common_noise_deg * N(s) + noise_deg * N(s, x)
// where N(s) is a standard normal drawn from the seed alone (what common random numbers share between
// points) and N(s, x) one drawn from the seed and the exact bits of x (what they do not). A replicate
// fails (status, not exception) when x lies in a configured failure interval of a parameter, and each
// run can sleep `delay_s` to imitate a slow simulation (used by the kill-and-resume test of the CLI).
#include <memory>
#include <optional>

#include "stockline/calibrate/objective.hpp"
#include "stockline/core/config.hpp"

namespace stockline::calibrate {

struct AnalyticTerm {
  ParameterSpec spec;
  double gain_deg = 0.0;  // half the angle change across the tanh (deg)
  double center = 0.0;
  double width = 1.0;                                      // > 0
  std::optional<std::pair<double, double>> fail_interval;  // runs fail for x in [a, b]
};

struct AnalyticConfig {
  double base_deg = 30.0;
  double noise_deg = 0.0;         // independent per (seed, x)
  double common_noise_deg = 0.0;  // shared by all points at the same seed
  double delay_s = 0.0;
  std::vector<AnalyticTerm> terms;
  // The `[analytic]` table's resolved config (key path, value), the history signature; when empty (a
  // config built in code) the signature lists the fields above.
  std::vector<std::pair<std::string, std::string>> resolved;
};

class AnalyticObjective final : public Objective {
 public:
  explicit AnalyticObjective(AnalyticConfig cfg);
  // Reads the `[analytic]` table (base_deg, noise_deg, common_noise_deg, delay_s, [[analytic.parameter]]).
  static AnalyticConfig parse(core::Section& table);

  std::string name() const override { return "analytic"; }
  const std::vector<ParameterSpec>& parameters() const override { return specs_; }
  ReplicateResult run(std::span<const double> values, std::uint64_t seed) const override;
  std::vector<std::pair<std::string, std::string>> signature() const override;

  // The noise-free angle (deg) at `values`.
  double mean_angle(std::span<const double> values) const;
  const AnalyticConfig& config() const { return cfg_; }

 private:
  AnalyticConfig cfg_;
  std::vector<ParameterSpec> specs_;
};

}  // namespace stockline::calibrate
