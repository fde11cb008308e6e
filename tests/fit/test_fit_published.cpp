// fit/ against the published numbers of Wu et al. (Processes 2024), read from configs/published/wu2024.toml
// (Table 9 per case, Eq. 10-13 surfaces). Which published fact each test checks, and its tolerance, is said
// at the test (../shared/spec/growth-model.md section 5 lists the known inconsistencies).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "stockline/fit/angle_law.hpp"
#include "stockline/fit/models.hpp"
#include "stockline/fit/stats.hpp"
#include "stockline/fit/synthetic.hpp"

using namespace stockline::fit;

namespace {

const AngleLaw& wu2024() {
  static const AngleLaw law =
      load_angle_law(std::string(STOCKLINE_SOURCE_DIR) + "/configs/published/wu2024.toml");
  return law;
}

CaseParams params_of(const LawCase& c) { return {c.phi0_deg, c.theta_ch_deg, c.stock_line_depth_m}; }
LawCoefficients coef_of(const LawCase& c) { return {c.a_in, c.b_in, c.a_out, c.b_out}; }

double surface_value(const std::string& name, const CaseParams& p) {
  const LawSurface& s = wu2024().surfaces.at(name);
  Eigen::VectorXd c = Eigen::Map<const Eigen::VectorXd>(s.coefficients.data(),
                                                        static_cast<Eigen::Index>(s.coefficients.size()));
  return eval_surface(parse_terms(s.terms), c, p);
}

// The height range of the tests: 15 points (the paper charges 15 circles, Fig. 9-10) evenly from 0.05 to
// 0.75 m, inside the ~0-0.8 m packing heights of the paper's Fig. 8-10 (full-scale-equivalent metres).
std::vector<double> paper_heights() { return even_heights(15, 0.05, 0.75); }

}  // namespace

TEST(Published, FileHoldsTheEightPrintedCasesAndFourSurfaces) {
  EXPECT_EQ(wu2024().cases.size(), 8u);
  EXPECT_EQ(wu2024().surfaces.size(), 4u);
  EXPECT_DOUBLE_EQ(wu2024().length_scale, 15.0);
}

// Table 9: points sampled exactly from each printed curve are refitted to the printed a, b.
TEST(Published, NoiseFreeTable9CurvesRefitToPrintedCoefficients) {
  for (const auto& lc : wu2024().cases) {
    const CaseData c = synthetic_case(lc.name, params_of(lc), coef_of(lc), paper_heights(), 0.0, 1);
    const FlankFit in = fit_flank(c, kInner), out = fit_flank(c, kOuter);
    EXPECT_LT(std::fabs(in.a - lc.a_in) / std::fabs(lc.a_in), 1e-6) << lc.name;
    EXPECT_LT(std::fabs(in.b - lc.b_in) / std::fabs(lc.b_in), 1e-6) << lc.name;
    EXPECT_LT(std::fabs(out.a - lc.a_out) / std::fabs(lc.a_out), 1e-6) << lc.name;
    EXPECT_LT(std::fabs(out.b - lc.b_out) / std::fabs(lc.b_out), 1e-6) << lc.name;
    EXPECT_GT(in.r2, 1.0 - 1e-12) << lc.name;
  }
}

// With Gaussian noise (sigma 0.5 deg), the 95 % t-intervals a +- t_{0.975,13} se_a must contain the printed
// value in 95 % of 400 seeds. Binomial sd of a count is sqrt(400 * 0.95 * 0.05) = 4.36. The precise check is
// the pooled rate over the 32 counts (8 cases x 2 flanks x {a, b}; a and b of a flank are strongly
// correlated, so ~16 independent counts, sd of the rate ~0.0027): 0.95 +- 0.01 (intervals with z = 1.96
// instead of t_{0.975,13} = 2.16 cover 0.928 and fail it). Each count must also lie in 380 +- 20 (4.5 sd), a
// gross check for a case- or flank-specific error. At these seeds the lowest count is 363 (NA-3 b_in,
// z = -3.9); the coverage of a linear fit does not depend on the true coefficients, so the 8 cases are 8
// repetitions of one experiment and such a count is chance, not a property of NA-3.
TEST(Published, NoisyRefitConfidenceIntervalsCoverPrintedValues) {
  constexpr int kSeeds = 400;
  constexpr double kSigma = 0.5;
  const auto h = paper_heights();
  const double tf = t_factor(0.95, static_cast<double>(h.size() - 2));
  int pooled = 0, total = 0;
  for (std::size_t k = 0; k < wu2024().cases.size(); ++k) {
    const auto& lc = wu2024().cases[k];
    int hit[4] = {0, 0, 0, 0};
    for (int s = 0; s < kSeeds; ++s) {
      const CaseData c = synthetic_case(lc.name, params_of(lc), coef_of(lc), h, kSigma, 1000003ull * k + s);
      const FlankFit in = fit_flank(c, kInner), out = fit_flank(c, kOuter);
      hit[0] += std::fabs(in.a - lc.a_in) <= tf * in.se_a;
      hit[1] += std::fabs(in.b - lc.b_in) <= tf * in.se_b;
      hit[2] += std::fabs(out.a - lc.a_out) <= tf * out.se_a;
      hit[3] += std::fabs(out.b - lc.b_out) <= tf * out.se_b;
    }
    RecordProperty(lc.name + "_coverage_counts", std::to_string(hit[0]) + " " + std::to_string(hit[1]) + " " +
                                                     std::to_string(hit[2]) + " " + std::to_string(hit[3]));
    std::printf("%s coverage counts of 400: a_in %d b_in %d a_out %d b_out %d\n", lc.name.c_str(), hit[0],
                hit[1], hit[2], hit[3]);
    for (int q = 0; q < 4; ++q) {
      EXPECT_GE(hit[q], 360) << lc.name << " coefficient " << q;
      EXPECT_LE(hit[q], 400) << lc.name << " coefficient " << q;
      pooled += hit[q];
      total += kSeeds;
    }
  }
  const double rate = static_cast<double>(pooled) / total;
  RecordProperty("pooled_coverage", std::to_string(rate));
  std::printf("pooled coverage %.4f over %d intervals\n", rate, total);
  EXPECT_NEAR(rate, 0.95, 0.01);
}

// Fact: Eq. 10-12 reproduce the printed Table 9 values within ~10 % (spec section 5). Measured on the 8
// printed cases the largest deviation is 13.0 % (a_in of NA-4); tolerance 15 %.
TEST(Published, Eq10to12PredictTable9WithinFifteenPercent) {
  double worst = 0.0;
  for (const auto& lc : wu2024().cases) {
    const CaseParams p = params_of(lc);
    const double dev[3] = {(surface_value("a_in", p) - lc.a_in) / lc.a_in,
                           (surface_value("b_in", p) - lc.b_in) / lc.b_in,
                           (surface_value("a_out", p) - lc.a_out) / lc.a_out};
    for (double d : dev) {
      EXPECT_LT(std::fabs(d), 0.15) << lc.name;
      worst = std::max(worst, std::fabs(d));
    }
  }
  RecordProperty("worst_relative_deviation", std::to_string(worst));
}

// Fact: Eq. 13 gives b_out ~38 at phi0 = 34.5 where Table 9 has ~46. This documents the mismatch: Eq. 13 is
// 14-20 % below Table 9 at every printed case and exactly 38.00 at phi0 = 34.5. A corrected Eq. 13 or
// corrected Table 9 in wu2024.toml makes this test fail, and the correction shows up.
TEST(Published, Eq13MismatchWithTable9IsDocumented) {
  for (const auto& lc : wu2024().cases) {
    const double eq13 = surface_value("b_out", params_of(lc));
    const double low = (lc.b_out - eq13) / lc.b_out;
    EXPECT_GT(low, 0.14) << lc.name << ": Eq. 13 " << eq13 << " vs Table 9 " << lc.b_out;
    EXPECT_LT(low, 0.20) << lc.name;
    if (lc.phi0_deg == 34.5) {
      EXPECT_NEAR(eq13, 38.0, 0.01) << lc.name;
    }
  }
}

// The surfaces refitted to the 8 printed cases (the paper fitted 16, so Eq. 10-13 cannot be re-derived):
//  - they are identifiable (phi0 and theta_ch both vary) and fit the 8 values with R^2 > 0.95;
//  - their predictions at the 8 cases agree with Eq. 10-12's within the 15 % of the test above;
//  - for b_out they agree with Table 9 (within 3 % at phi0 = 34.5) and NOT with Eq. 13 (> 15 % apart):
//    the Eq. 13 mismatch is in the printed equation, not in the form of the surface.
TEST(Published, SurfacesRefittedToPrintedCasesVersusEq10to13) {
  std::vector<CaseData> cases;
  for (const auto& lc : wu2024().cases) {
    CaseData c;
    c.name = lc.name;
    c.where = "wu2024.toml";
    c.params = params_of(lc);
    cases.push_back(c);
  }
  for (std::size_t s = 0; s < 4; ++s) {
    const std::string name = kSurfaceNames[s];
    std::vector<double> v;
    for (const auto& lc : wu2024().cases)
      v.push_back(s == 0 ? lc.a_in : s == 1 ? lc.b_in : s == 2 ? lc.a_out : lc.b_out);
    const SurfaceFit sf = fit_surface(name, parse_terms(default_terms(name)), cases, v);
    EXPECT_GT(sf.r2, 0.95) << name;
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const double refit = sf.fitted[i];
      const double eq = surface_value(name, cases[i].params);
      if (s < 3) {
        EXPECT_LT(std::fabs(refit - eq) / std::fabs(eq), 0.15) << name << " " << cases[i].name;
      } else if (cases[i].params.phi0_deg == 34.5) {
        EXPECT_LT(std::fabs(refit - v[i]) / v[i], 0.03) << cases[i].name;
        EXPECT_GT((refit - eq) / eq, 0.15) << cases[i].name;
      }
    }
  }
}

// R^2 as docs/fit.md defines it (about the mean), on a case computed by hand:
// h = 1, 2, 3 and phi = 2 h + 0.1 (3, -3, 1): the residual pattern (3, -3, 1) is orthogonal to the columns
// h^2 = (1, 4, 9) and h = (1, 2, 3), so a = 0, b = 2, SS_res = 0.19, SS_tot = 56.19 - 146.41/3 = 7.386667,
// R^2 = 1 - 0.19 / 7.386667 = 0.9742780; sigma^2 = 0.19 / 1, (X^T X)^-1 = [[14, -36], [-36, 98]] / 76, so
// se_a = sqrt(0.19 * 14 / 76) = sqrt(0.035), se_b = sqrt(0.19 * 98 / 76) = sqrt(0.245).
TEST(Published, RSquaredAndStandardErrorsOnAHandComputedCase) {
  CaseData c;
  c.name = "hand";
  c.where = "test";
  const double phi[3] = {2.3, 3.7, 6.1};
  for (int i = 0; i < 3; ++i) {
    c.flank[kInner].push_back({i + 1.0, phi[i], 1.0, "test"});
    c.flank[kOuter].push_back({i + 1.0, phi[i], 1.0, "test"});
  }
  const FlankFit f = fit_flank(c, kInner);
  EXPECT_NEAR(f.a, 0.0, 1e-10);
  EXPECT_NEAR(f.b, 2.0, 1e-10);
  EXPECT_NEAR(f.r2, 1.0 - 0.19 / (56.19 - 146.41 / 3.0), 1e-10);
  EXPECT_NEAR(f.r2, 0.9742780, 1e-7);
  EXPECT_NEAR(f.se_a, std::sqrt(0.035), 1e-9);
  EXPECT_NEAR(f.se_b, std::sqrt(0.245), 1e-9);
  EXPECT_NEAR(f.residuals[0], 0.3, 1e-10);
  EXPECT_NEAR(f.residuals[1], -0.3, 1e-10);
  EXPECT_NEAR(f.residuals[2], 0.1, 1e-10);
}
