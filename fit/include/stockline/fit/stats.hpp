#pragma once
// Small statistics helpers of the fits: R^2 as stockline defines it, Student-t quantiles (Boost.Math) for
// confidence intervals. Pure functions, no Ceres.
#include <span>

namespace stockline::fit {

// Coefficient of determination as used throughout stockline (docs/fit.md):
//   R^2 = 1 - SS_res / SS_tot,  SS_res = sum w_i (y_i - yhat_i)^2,  SS_tot = sum w_i (y_i - ybar_w)^2,
// with ybar_w the (weighted) mean of y. SS_tot is taken about the mean even though Eq. 9 has no intercept,
// so R^2 compares the fit with the constant model and can be negative for a poor fit (it is NOT the
// "uncentred" R^2 = 1 - SS_res / sum y^2 that some packages report for models without intercept).
// Empty `w` means all weights 1. Returns NaN when SS_tot == 0 (all y equal).
double r_squared(std::span<const double> y, std::span<const double> yhat, std::span<const double> w = {});

// CDF of Student's t distribution with `dof` degrees of freedom (dof > 0), Boost.Math.
double student_t_cdf(double t, double dof);

// Quantile: the t with student_t_cdf(t, dof) = p, 0 < p < 1 (Boost.Math).
double student_t_quantile(double p, double dof);

// Half-width factor of a two-sided confidence interval at `level` (e.g. 0.95): t_{(1+level)/2, dof}.
double t_factor(double level, double dof);

}  // namespace stockline::fit
