#pragma once
// Synthetic angle-height data for tests, benchmarks and the 16-case demonstration: points sampled from
// Eq. 9 curves with optional Gaussian noise, drawn from core's random streams (the same numbers for a seed
// on every platform and standard library).
#include <cstdint>
#include <string>
#include <vector>

#include "stockline/core/random.hpp"
#include "stockline/fit/inputs.hpp"

namespace stockline::fit {

// The noise generator: core's portable SplitMix64 stream (stockline/core/random.hpp).
using NormalRng = core::SplitMix64;

// n evenly spaced heights from h_min to h_max (inclusive), n >= 2.
std::vector<double> even_heights(int n, double h_min, double h_max);

struct LawCoefficients {
  double a_in = 0.0, b_in = 0.0, a_out = 0.0, b_out = 0.0;
};

// A case with the points phi = a h^2 + b h + sigma * N(0, 1) on both flanks at `heights`.
CaseData synthetic_case(const std::string& name, const CaseParams& params, const LawCoefficients& law,
                        const std::vector<double>& heights, double sigma_deg, std::uint64_t seed);

}  // namespace stockline::fit
