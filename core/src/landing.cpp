#include "stockline/core/landing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "stockline/core/errors.hpp"

namespace stockline::core {

LandingMethod landing_method(std::string_view name) {
  if (name == "walk" || name == "bin") return LandingMethod::kWalk;
  if (name == "cumulative") return LandingMethod::kCumulative;
  throw InputError("unknown landing-edge method \"" + std::string(name) + "\" (known: walk, cumulative)");
}

const char* to_string(LandingMethod m) { return m == LandingMethod::kWalk ? "walk" : "cumulative"; }

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

LandingEdges walk(std::span<const double> r, const std::vector<double>& f, double e) {
  const std::size_t n = r.size();
  LandingEdges out;
  const std::size_t k = static_cast<std::size_t>(std::max_element(f.begin(), f.end()) - f.begin());
  out.centroid = r[k];
  if (k > 0 && k + 1 < n) {
    const double den = f[k - 1] - 2.0 * f[k] + f[k + 1];
    if (den < 0.0) {
      const double off = 0.5 * (f[k - 1] - f[k + 1]) / den;
      const double half = 0.5 * (r[k + 1] - r[k - 1]);
      out.centroid = r[k] + std::clamp(off, -0.5, 0.5) * half;
    }
  }
  if (!(f[k] > e)) {
    out.lower = out.upper = kNaN;
    return out;
  }
  out.lower = r[0] - 0.5 * (r[1] - r[0]);
  for (std::size_t i = k; i > 0; --i) {
    if (f[i - 1] <= e) {
      const double w = (f[i] - e) / (f[i] - f[i - 1]);
      out.lower = r[i] + w * (r[i - 1] - r[i]);
      break;
    }
  }
  out.upper = r[n - 1] + 0.5 * (r[n - 1] - r[n - 2]);
  for (std::size_t i = k; i + 1 < n; ++i) {
    if (f[i + 1] <= e) {
      const double w = (f[i] - e) / (f[i] - f[i + 1]);
      out.upper = r[i] + w * (r[i + 1] - r[i]);
      break;
    }
  }
  out.valid = true;
  return out;
}

LandingEdges cumulative_bins(std::span<const double> r, const std::vector<double>& f, double e) {
  const std::size_t n = r.size();
  std::vector<double> edge(n + 1);
  edge[0] = r[0] - 0.5 * (r[1] - r[0]);
  for (std::size_t i = 1; i < n; ++i) edge[i] = 0.5 * (r[i - 1] + r[i]);
  edge[n] = r[n - 1] + 0.5 * (r[n - 1] - r[n - 2]);
  auto quantile = [&](double q) {
    double acc = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (f[i] > 0.0 && acc + f[i] >= q) return edge[i] + (q - acc) / f[i] * (edge[i + 1] - edge[i]);
      acc += f[i];
    }
    return edge[n];
  };
  LandingEdges out;
  out.lower = quantile(e);
  out.centroid = quantile(0.5);
  out.upper = quantile(1.0 - e);
  out.valid = true;
  return out;
}

}  // namespace

LandingEdges landing_edges(std::span<const double> bin_r, std::span<const double> mass, double edge_fraction,
                           LandingMethod method) {
  if (bin_r.size() != mass.size() || bin_r.size() < 3)
    throw InputError("radial mass fraction: need at least 3 bins and as many radii as fractions");
  for (std::size_t i = 1; i < bin_r.size(); ++i)
    if (!(bin_r[i] > bin_r[i - 1])) throw InputError("radial mass fraction: bin radii are not increasing");
  double total = 0.0;
  for (double m : mass) {
    if (!(m >= 0.0)) throw InputError("radial mass fraction: a bin holds a negative or non-finite mass");
    total += m;
  }
  if (!(total > 0.0)) return {kNaN, kNaN, kNaN, false};
  std::vector<double> f(mass.begin(), mass.end());
  for (double& x : f) x /= total;
  return method == LandingMethod::kWalk ? walk(bin_r, f, edge_fraction)
                                        : cumulative_bins(bin_r, f, edge_fraction);
}

LandingEdges landing_edges_of_samples(std::span<const double> r, std::span<const double> mass,
                                      double edge_fraction) {
  const std::size_t n = std::min(r.size(), mass.size());
  std::vector<std::pair<double, double>> s;
  s.reserve(n);
  double total = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    s.emplace_back(r[k], mass[k]);
    total += mass[k];
  }
  if (!(total > 0.0)) return {kNaN, kNaN, kNaN, false};
  std::sort(s.begin(), s.end());
  auto quantile = [&](double q) {
    double acc = 0.0;
    for (const auto& [rk, mk] : s) {
      acc += mk;
      if (acc >= q * total) return rk;
    }
    return s.back().first;
  };
  return {quantile(edge_fraction), quantile(0.5), quantile(1.0 - edge_fraction), true};
}

}  // namespace stockline::core
