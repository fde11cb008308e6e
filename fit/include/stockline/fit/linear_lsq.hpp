#pragma once
// The one least-squares engine behind every fit in stockline::fit: a weighted, optionally robust fit of a
// model that is linear in its parameters, y_i ~ sum_j X_ij p_j, solved with Ceres (2.1 API) and with
// parameter covariances from ceres::Covariance. The per-case law (Eq. 9), the coefficient surfaces
// (Eq. 10-13) and the joint fit are all of this form; they differ only in how X is built.
//
// Numerics: the columns of X are scaled to unit norm before solving (the surfaces mix phi0^2 ~ 1e3 with 1),
// and the design is checked for rank and condition first (check_design), so that an unidentifiable model is
// reported with the columns that cannot be separated instead of being fitted silently.
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace stockline::fit {

// Robust loss on the (weighted) residuals, by name: "none" (plain least squares), "huber", "cauchy".
// `scale` is the residual size (in the units of y, degrees for angles) where the loss leaves the quadratic.
struct LossSpec {
  std::string name = "none";
  double scale = 1.0;
};
// The loss names accepted by LossSpec.
const std::vector<std::string>& loss_names();

// Rank and conditioning of a design matrix (after scaling each column to unit Euclidean norm).
struct Identifiability {
  std::size_t rows = 0, cols = 0;
  std::size_t rank = 0;    // numerical rank: singular values above max_condition^-1 * largest
  double condition = 0.0;  // largest / smallest singular value (inf when rank-deficient)
  // For each (near-)null direction: the columns involved (|component| >= 0.05 of the unit null vector),
  // with the components, i.e. a combination of these columns vanishes (nearly) on every row.
  struct NullDirection {
    std::vector<std::size_t> columns;
    std::vector<double> weights;
  };
  std::vector<NullDirection> null_directions;
  bool ok() const { return rows >= cols && rank == cols; }
};

// Condition number above which a (column-scaled) design counts as rank-deficient. 1e10 leaves ~6 digits
// of the parameters in double precision.
inline constexpr double kMaxCondition = 1e10;

Identifiability check_design(const Eigen::MatrixXd& X, double max_condition = kMaxCondition);

struct LsqResult {
  Eigen::VectorXd params;      // p
  Eigen::MatrixXd covariance;  // sigma2 * (J^T J)^-1 in the units of p (robust loss: Ceres' linearisation)
  Eigen::VectorXd stderr_;     // sqrt(diag(covariance))
  Eigen::VectorXd fitted;      // X p
  Eigen::VectorXd residuals;   // y - X p (unweighted)
  double ss_res = 0.0;         // sum w_i r_i^2
  double sigma2 = 0.0;         // ss_res / dof: residual variance per unit weight
  double r2 = 0.0;             // stats.hpp r_squared (weighted, about the mean)
  int dof = 0;                 // rows - cols
  int iterations = 0;
  bool converged = false;
  bool covariance_ok = false;  // ceres::Covariance succeeded
};

// Solve min sum_i rho(w_i (y_i - X_i p)^2) with Ceres (DENSE_QR, Levenberg-Marquardt from p = 0) and compute
// the covariance (DENSE_SVD). `w` empty: all 1; otherwise w_i > 0 (relative weights: sigma2 is estimated
// from the residuals). Requires rows > cols and an identifiable design (std::invalid_argument otherwise;
// callers check first and phrase the error for the user).
LsqResult solve_linear(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::VectorXd& w = {},
                       const LossSpec& loss = {});

}  // namespace stockline::fit
