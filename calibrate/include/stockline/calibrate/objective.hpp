#pragma once
// What the calibration driver evaluates: one replicate of a measurement (an angle of repose) at a
// parameter vector and a random seed. The driver knows nothing about the DEM; the repose-test adapter
// (repose_objective.hpp) and the noisy analytic objective used by the tests (analytic_objective.hpp)
// both implement this interface.
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace stockline::calibrate {

// One parameter an objective can vary (e.g. the coke-coke rolling viscous damping ratio eta_r, the
// seed's Eq. (8) and Table 4). Values are dimensionless unless `unit` says otherwise.
struct ParameterSpec {
  std::string name;            // config name: the objective's TOML key path, e.g. for the repose test
                               // "material.particle_particle.rolling_damping" (a key of the scene table)
  std::string alias;           // a short name accepted in its place, e.g. "eta_r" ("" when none)
  std::string description;     // one line, for messages and the docs
  std::string unit = "1";      // HDF5 units string
  double nominal = 0.0;        // value used when the parameter is not calibrated (the seed's Table 4)
  double default_lower = 0.0;  // default search bounds
  double default_upper = 1.0;
  // Default search bounds may be NaN (a parameter without defaults: the config must give both bounds).
  double allowed_min = 0.0;  // bounds given in a config must lie within [allowed_min, allowed_max]
  double allowed_max = 1.0;
  bool scan_candidate = true;  // scanned by default when a calibrated parameter is not identifiable
};

// Outcome of one replicate. A failed run is a status, never an exception the driver must see (the
// driver nevertheless catches everything an objective throws and records it as a failure).
struct ReplicateResult {
  bool ok = false;
  double angle_deg = 0.0;  // the measured angle of repose (deg); meaningful only when ok
  double time_s = 0.0;     // wall time of the run as the objective measured it (0: the driver measures)
  std::string message;     // why it failed, or a short note
};

class Objective {
 public:
  virtual ~Objective() = default;
  // "repose" or "analytic".
  virtual std::string name() const = 0;
  // The parameters this objective understands, in the order of the `values` passed to run().
  virtual const std::vector<ParameterSpec>& parameters() const = 0;
  // Run one replicate. `values` has one entry per parameters() element. Must be safe to call from
  // several threads at once with different seeds (the driver runs the R replicates in parallel).
  virtual ReplicateResult run(std::span<const double> values, std::uint64_t seed) const = 0;
  // Identity of the measurement set-up (resolved scene keys and values). A history written for another
  // identity is not resumed: its evaluations would not belong to this problem.
  virtual std::vector<std::pair<std::string, std::string>> signature() const = 0;
  // The signature keys whose value is the reader's default (not written in the config). A history that
  // lacks such a key was written before the key existed, when the behaviour was its default's: it is
  // still the same set-up.
  virtual std::vector<std::string> signature_defaults() const { return {}; }
  // Refuse (core::InputError, naming the key) a parameter vector the objective cannot run, before any
  // run; the driver calls it with the start point and every bound. Default: everything is accepted.
  virtual void check(std::span<const double> /*values*/) const {}
};

}  // namespace stockline::calibrate
