#pragma once
// The three fits of `stockline refit` (Wu et al. 2024, Section 3.3):
//  1. per case and flank, Eq. 9:  phi = a h^2 + b h  (no intercept; phi in deg, h in m at the law's scale);
//  2. coefficient surfaces over the cases, Eq. 10-13:  a = sum_k c_k term_k(phi0, theta_ch, depth);
//  3. the joint fit (not in the paper): all points of a flank at once with the surfaces substituted into
//     Eq. 9:  phi_ij = (sum_k c^a_k t_k(case_i)) h_ij^2 + (sum_k c^b_k t_k(case_i)) h_ij.
// All are linear in their parameters and solved by solve_linear (Ceres), with standard errors from
// ceres::Covariance scaled by the residual variance. Unidentifiable models (too few points or cases,
// collinear cases) raise core::InputError naming the case or the terms that cannot be separated.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "stockline/fit/inputs.hpp"
#include "stockline/fit/linear_lsq.hpp"
#include "stockline/fit/terms.hpp"

namespace stockline::fit {

// Eq. 9 for one flank of one case.
struct FlankFit {
  double a = 0.0, b = 0.0;        // deg/m^2, deg/m
  double se_a = 0.0, se_b = 0.0;  // standard errors
  double cov_ab = 0.0;
  double r2 = 0.0;   // stats.hpp r_squared (about the mean)
  double rms = 0.0;  // sqrt(mean r^2), deg (unweighted)
  int n = 0, dof = 0;
  bool converged = false;
  std::vector<double> fitted, residuals;  // per point, deg
};

// Fit Eq. 9 to the points of `c`'s flank `f`. `what` names it in errors ("case NA-1 (file:line), inner
// flank").
FlankFit fit_flank(const CaseData& c, Flank f, const LossSpec& loss = {});

// One coefficient surface fitted over the cases' per-case coefficients (unweighted, as in the paper).
struct SurfaceFit {
  std::string name;  // a_in, b_in, a_out, b_out
  std::vector<Term> terms;
  Eigen::VectorXd coefficients, stderr_;
  Eigen::MatrixXd covariance;
  double r2 = 0.0;
  double condition = 0.0;              // of the column-scaled design
  std::vector<double> values, fitted;  // per case: the per-case coefficient and the surface's value
};

// Fit `terms` to `values` (one per case). InputError when unidentifiable: fewer cases than terms + 1, or
// a rank-deficient design, naming the terms that cannot be separated and the variables that do not vary.
SurfaceFit fit_surface(const std::string& name, const std::vector<Term>& terms,
                       const std::vector<CaseData>& cases, const std::vector<double>& values);

// Joint fit of one flank.
struct JointFit {
  Flank flank = kInner;
  std::vector<Term> terms_a, terms_b;
  Eigen::VectorXd coef_a, coef_b, se_a, se_b;
  Eigen::MatrixXd covariance;  // of (coef_a, coef_b) stacked
  double r2 = 0.0, rms = 0.0;
  int n = 0, dof = 0;
  double condition = 0.0;
  bool converged = false;
  std::vector<std::vector<double>> residuals;  // [case][point], deg
};

JointFit fit_joint(Flank f, const std::vector<Term>& terms_a, const std::vector<Term>& terms_b,
                   const std::vector<CaseData>& cases, const LossSpec& loss = {});

// Value of a surface sum_k c_k t_k(c).
double eval_surface(const std::vector<Term>& terms, const Eigen::VectorXd& coef, const CaseParams& c);

// The explanation used in the errors above: which columns cannot be separated. `names` are column names.
std::string explain_unidentifiable(const std::string& what, const std::vector<std::string>& names,
                                   const Identifiability& id);

}  // namespace stockline::fit
