#pragma once
// One design problem for a fixed number of rings: the map from the unit cube of decision variables to a
// charging program, and the evaluation of a program by the growth model against the target.
//
// Variables (each in [0, 1]), per ring k = 1..K in charging order:
//   t_k  the chute angle within what the ring order leaves it: with descending order and step d,
//        L_k = max(lo_k, L_{k+1} + d) (L_K = lo_K), U_1 = hi_1, U_k = min(hi_k, a_{k-1} - d),
//        a_k = L_k + t_k (U_k - L_k). Every point of the cube is an ordered program (ascending: mirrored;
//        free: a_k = lo_k + t_k (hi_k - lo_k)), so the order needs no penalty.
//   c_k  the circles, n_k = n_min + c_k (n_max - n_min), present when n_min < n_max. In the relaxation a real
//        n_k is floor(n_k) full circles and one partial circle of frac(n_k) of the mass; fixed integers drop
//        these variables.
//   m_k  the mass per circle within its bounds (mass mode per-ring only).
// Batch mode: the mass per circle is batch / sum(n_k), the same in every circle.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stockline/design/config.hpp"
#include "stockline/growth/growth_model.hpp"
#include "stockline/growth/stock_line.hpp"

namespace stockline::design {

// A charging program: per ring in charging order its chute angle, circles (real in the relaxation) and mass
// per circle.
struct Ring {
  double chute_angle_deg = 0.0;
  double circles = 0.0;
  double mass_per_circle_kg = 0.0;
};
using Program = std::vector<Ring>;

// Outcome of one evaluation.
enum class EvalStatus : int {
  kOk = 0,        // feasible
  kViolated = 1,  // ran, but a constraint is violated (bed at the chute, a line clipped at the wall)
  kFailed = 2,    // the growth model failed (the stream reaches the wall above the bed, ...)
};

struct Evaluation {
  double error = 0.0;    // what NLopt minimises (objective.search), or a penalty above every feasible value
  double measure = 0.0;  // the measure of the prediction (objective.measure; NaN when failed)
  EvalStatus status = EvalStatus::kOk;
  std::string message;   // why infeasible
  growth::ModelRun run;  // the predicted circles (kept only on request)
};

// The target on the design's grid: nodes within [r_min, r_max], target and initial line there.
struct TargetGrid {
  std::vector<double> x;        // radii [m]
  std::vector<double> target;   // the target profile at x (z or thickness)
  std::vector<double> initial;  // the design's initial line at x
  std::vector<double> weight;   // trapezoid weights of 2 pi r dr at x [m^2]
  double volume_m3 = 0.0;       // target thickness revolved over the range
  double mean_square_m2 = 0.0;  // area-weighted mean square of the target thickness
};
// Penalties: infeasible programs rank above every feasible one, violated ones by how much they violate.
inline constexpr double kViolatedPenalty = 1e3;
inline constexpr double kFailedPenalty = 1e4;

class Problem {
 public:
  // rings: K in [rings_min, rings_max] of cfg.program. `circles`: fixed integer circles per ring (empty:
  // circles are variables when the bounds differ).
  Problem(const DesignConfig& cfg, int rings, std::vector<int> circles = {});

  int rings() const { return K_; }
  std::size_t dimension() const { return dim_; }
  bool circles_variable() const { return circles_var_; }
  const std::vector<int>& fixed_circles() const { return fixed_; }

  // The program at a point of the unit cube.
  Program program(const std::vector<double>& x) const;
  // The same point with circles fixed: the continuous part of x (angles, masses) for a Problem with fixed
  // circles, from a point of this (relaxed) problem.
  std::vector<double> continuous_part(const std::vector<double>& x) const;
  // The relaxed circles n_k at x (empty when circles are not variables).
  std::vector<double> relaxed_circles(const std::vector<double>& x) const;

  // Evaluate a program: run the growth model, apply the constraints, compare with the target.
  Evaluation evaluate(const Program& p, bool keep_run = false) const;
  Evaluation evaluate(const std::vector<double>& x, bool keep_run = false) const {
    return evaluate(program(x), keep_run);
  }

  // The growth set-up that charges a program (for output and `stockline growth`).
  growth::GrowthSetup setup_for(const Program& p) const;
  const TargetGrid& grid() const { return grid_; }

 private:
  const DesignConfig& cfg_;
  int K_;
  std::vector<int> fixed_;
  bool circles_var_ = false;
  bool mass_var_ = false;
  std::size_t dim_ = 0;
  std::vector<AngleBounds> bounds_;  // in the order the angle map walks (ascending: reversed)
  std::vector<double> lower_;        // L_k of the angle map
  std::unique_ptr<growth::StackingModel> model_;
  TargetGrid grid_;
  double tip_z_pivot_ = 0.0;  // chute pivot height above z = 0
};

TargetGrid target_grid(const DesignConfig& cfg);

// The design's initial stock line (flat at z = 0, or the DEM's).
growth::StockLine initial_line(const DesignConfig& cfg);

// A predicted final line against the target.
struct ProfileError {
  double volume_ratio = 0.0;  // Eq. 14-17 over the target's volume [1]
  double rms_m = 0.0;         // area-weighted RMS of the difference [m]
  double mean_square = 0.0;  // area-weighted mean square of the difference / that of the target thickness [1]
  double measure(const DesignConfig& cfg) const {
    return cfg.objective.measure == Measure::kVolume ? volume_ratio : rms_m;
  }
};
ProfileError profile_error(const DesignConfig& cfg, const TargetGrid& t, const growth::StockLine& final_line);

// The expanded circle list of a program (whole circles, then the partial one of a real count).
std::vector<growth::ProgramCircle> expand(const Program& p);

// A program as text: "37.2 deg x 3 @ 0.25 kg, ..."
std::string describe(const Program& p);

}  // namespace stockline::design
