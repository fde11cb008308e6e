#include "stockline/fit/stats.hpp"

#include <boost/math/distributions/students_t.hpp>
#include <limits>
#include <stdexcept>

namespace stockline::fit {

double r_squared(std::span<const double> y, std::span<const double> yhat, std::span<const double> w) {
  if (y.size() != yhat.size() || (!w.empty() && w.size() != y.size()))
    throw std::invalid_argument("r_squared: size mismatch");
  double sw = 0.0, swy = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double wi = w.empty() ? 1.0 : w[i];
    sw += wi;
    swy += wi * y[i];
  }
  const double mean = swy / sw;
  double ss_res = 0.0, ss_tot = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double wi = w.empty() ? 1.0 : w[i];
    ss_res += wi * (y[i] - yhat[i]) * (y[i] - yhat[i]);
    ss_tot += wi * (y[i] - mean) * (y[i] - mean);
  }
  if (ss_tot <= 0.0) return std::numeric_limits<double>::quiet_NaN();
  return 1.0 - ss_res / ss_tot;
}

double student_t_cdf(double t, double dof) {
  if (!(dof > 0.0)) throw std::invalid_argument("student_t_cdf: dof must be > 0");
  return boost::math::cdf(boost::math::students_t_distribution<double>(dof), t);
}

double student_t_quantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0)) throw std::invalid_argument("student_t_quantile: p must be in (0, 1)");
  if (!(dof > 0.0)) throw std::invalid_argument("student_t_quantile: dof must be > 0");
  return boost::math::quantile(boost::math::students_t_distribution<double>(dof), p);
}

double t_factor(double level, double dof) { return student_t_quantile(0.5 * (1.0 + level), dof); }

}  // namespace stockline::fit
