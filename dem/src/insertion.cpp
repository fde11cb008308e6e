#include "stockline/dem/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "stockline/core/errors.hpp"

namespace stockline::dem {

SizeDistribution SizeDistribution::coke_table2(double s) {
  SizeDistribution d;
  d.radii_m = {0.6e-3 * s, 1.125e-3 * s, 1.7e-3 * s, 2.325e-3 * s, 2.65e-3 * s};
  d.mass_fractions = {0.04, 0.21, 0.46, 0.24, 0.05};
  return d;
}

SizeDistribution SizeDistribution::mono(double r) {
  SizeDistribution d;
  d.radii_m = {r};
  d.mass_fractions = {1.0};
  return d;
}

void SizeDistribution::validate() const {
  if (radii_m.empty() || radii_m.size() != mass_fractions.size())
    throw core::InputError(
        "size distribution: radii and mass fractions must be non-empty and of equal length");
  double sum = 0.0;
  for (std::size_t k = 0; k < radii_m.size(); ++k) {
    if (!(radii_m[k] > 0.0)) throw core::InputError("size distribution: radii must be > 0");
    if (!(mass_fractions[k] >= 0.0)) throw core::InputError("size distribution: mass fractions must be >= 0");
    sum += mass_fractions[k];
  }
  if (!(sum > 0.0)) throw core::InputError("size distribution: mass fractions sum to zero");
}

double SizeDistribution::min_radius() const { return *std::min_element(radii_m.begin(), radii_m.end()); }
double SizeDistribution::max_radius() const { return *std::max_element(radii_m.begin(), radii_m.end()); }

std::vector<double> SizeDistribution::number_fractions() const {
  std::vector<double> n(radii_m.size());
  double sum = 0.0;
  for (std::size_t k = 0; k < n.size(); ++k)
    sum += n[k] = mass_fractions[k] / (radii_m[k] * radii_m[k] * radii_m[k]);
  for (double& x : n) x /= sum;
  return n;
}

double SizeDistribution::mean_mass(double rho) const {
  const auto nf = number_fractions();
  double m = 0.0;
  for (std::size_t k = 0; k < nf.size(); ++k)
    m += nf[k] * rho * 4.0 / 3.0 * std::numbers::pi * std::pow(radii_m[k], 3);
  return m;
}

}  // namespace stockline::dem
