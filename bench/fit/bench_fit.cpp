// Benchmarks of fit/: report ratios against the Eigen baseline measured in the same run.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>

#include "stockline/fit/models.hpp"
#include "stockline/fit/refit.hpp"
#include "stockline/fit/synthetic.hpp"

using namespace stockline::fit;

namespace {
CaseData one_case() {
  return synthetic_case("B", {34.5, 35, 1.8}, {-53.514, 85.694, -21.035, 46.447},
                        even_heights(15, 0.05, 0.75), 0.3, 1);
}

std::vector<CaseData> sixteen_cases() {
  const double pts[16][3] = {{28.5, 35, 1.8}, {31.5, 35, 1.8}, {34.5, 35, 1.8}, {37.5, 35, 1.8},
                             {34.5, 30, 1.8}, {34.5, 35, 1.8}, {34.5, 40, 1.8}, {34.5, 45, 1.8},
                             {28.5, 30, 1.8}, {31.5, 30, 1.8}, {37.5, 30, 1.8}, {28.5, 45, 1.8},
                             {31.5, 45, 1.8}, {37.5, 45, 1.8}, {34.5, 35, 1.6}, {34.5, 35, 2.0}};
  std::vector<CaseData> cs;
  for (int k = 0; k < 16; ++k) {
    const double p = pts[k][0], t = pts[k][1];
    const LawCoefficients lc{0.27 * p * p - 18.13 * p - 1.61 * t + 310.36,
                             -0.26 * p * p + 19.45 * p + 1.23 * t - 323.76, 0.15 * p * p - 11.63 * p + 203.28,
                             -0.12 * p * p + 9.4 * p - 143.47};
    cs.push_back(synthetic_case(std::string("C").append(std::to_string(k)), {p, t, pts[k][2]}, lc,
                                even_heights(15, 0.05, 0.6 + 0.01 * k), 0.3,
                                10 + static_cast<std::uint64_t>(k)));
  }
  return cs;
}
}  // namespace

// Baseline: the same least-squares problem solved by Eigen's column-pivoting QR, with (X^T X)^-1 for errors.
static void BM_FlankFitEigenBaseline(benchmark::State& st) {
  const CaseData c = one_case();
  for (auto _ : st) {
    const auto& pts = c.flank[kInner];
    Eigen::MatrixXd X(static_cast<Eigen::Index>(pts.size()), 2);
    Eigen::VectorXd y(X.rows());
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const double h = pts[static_cast<std::size_t>(i)].h_m;
      X(i, 0) = h * h;
      X(i, 1) = h;
      y(i) = pts[static_cast<std::size_t>(i)].phi_deg;
    }
    Eigen::Vector2d p = X.colPivHouseholderQr().solve(y);
    Eigen::Matrix2d cov = (X.transpose() * X).inverse() * ((y - X * p).squaredNorm() / (X.rows() - 2.0));
    benchmark::DoNotOptimize(p);
    benchmark::DoNotOptimize(cov);
  }
}
BENCHMARK(BM_FlankFitEigenBaseline);

static void BM_FlankFitCeres(benchmark::State& st) {
  const CaseData c = one_case();
  for (auto _ : st) benchmark::DoNotOptimize(fit_flank(c, kInner));
}
BENCHMARK(BM_FlankFitCeres);

static void BM_Refit16Cases(benchmark::State& st) {
  const auto cs = sixteen_cases();
  const RefitOptions o;
  for (auto _ : st) benchmark::DoNotOptimize(refit(cs, o));
}
BENCHMARK(BM_Refit16Cases)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
