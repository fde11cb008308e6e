#include "stockline/fit/synthetic.hpp"

#include <cmath>
#include <stdexcept>

namespace stockline::fit {

std::vector<double> even_heights(int n, double h_min, double h_max) {
  if (n < 2) throw std::invalid_argument("even_heights: n >= 2");
  std::vector<double> h(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) h[static_cast<std::size_t>(i)] = h_min + (h_max - h_min) * i / (n - 1);
  return h;
}

CaseData synthetic_case(const std::string& name, const CaseParams& params, const LawCoefficients& law,
                        const std::vector<double>& heights, double sigma_deg, std::uint64_t seed) {
  CaseData c;
  c.name = name;
  c.source = "synthetic";
  c.where = "synthetic:" + name;
  c.params = params;
  NormalRng rng(seed);
  for (std::size_t i = 0; i < heights.size(); ++i) {
    const double h = heights[i];
    const double pin = law.a_in * h * h + law.b_in * h + sigma_deg * rng.normal();
    const double pout = law.a_out * h * h + law.b_out * h + sigma_deg * rng.normal();
    const std::string w = c.where + "#" + std::to_string(i + 1);
    c.flank[kInner].push_back({h, pin, 1.0, w});
    c.flank[kOuter].push_back({h, pout, 1.0, w});
  }
  return c;
}

}  // namespace stockline::fit
