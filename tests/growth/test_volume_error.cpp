// The volume-ratio error (Eq. 14-18) on line pairs whose enclosed volume is computed by hand, and the
// revolved volume between stock lines.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "stockline/core/errors.hpp"
#include "stockline/growth/stock_line.hpp"
#include "stockline/growth/volume_error.hpp"

using namespace stockline;
using namespace stockline::growth;
constexpr double kPi = std::numbers::pi;

TEST(VolumeError, ConstantOffsetIsAnAnnulusCylinder) {
  // y_D = 0, y_M = 0.1 on [0.2, 1.0]: h_i = 0.1 everywhere, sum 2 pi r_i 0.1 dx = 0.1 pi (1.0^2 - 0.2^2)
  // exactly (the midpoint rule is exact for the linear integrand r).
  std::vector<double> x, yd, ym;
  for (int i = 0; i <= 8; ++i) x.push_back(0.2 + 0.1 * i), yd.push_back(0.0), ym.push_back(0.1);
  EXPECT_NEAR(enclosed_volume(x, yd, ym), 0.1 * kPi * (1.0 - 0.04), 1e-12);
  const auto v = volume_ratio_error(x, yd, x, ym, 0.5);
  EXPECT_NEAR(v.er, 0.1 * kPi * 0.96 / 0.5, 1e-12);
}

TEST(VolumeError, HandComputedThreeNodeCases) {
  // Nodes 0, 0.5, 1; y_M = r, y_D = 0: h = 0.25, 0.75; a = 0.125, 0.375; r = 0.25, 0.75;
  // V = 2 pi (0.25 * 0.125 + 0.75 * 0.375) = 2 pi * 0.3125.
  const std::vector<double> x = {0.0, 0.5, 1.0};
  EXPECT_NEAR(enclosed_volume(x, std::vector<double>{0, 0, 0}, std::vector<double>{0.0, 0.5, 1.0}),
              2 * kPi * 0.3125, 1e-12);
  // Crossing lines y_D = r - 0.5, y_M = 0: |d| = 0.5, 0, 0.5 -> h = 0.25, 0.25; V = 2 pi 0.25 0.5 (0.25 +
  // 0.75)
  EXPECT_NEAR(enclosed_volume(x, std::vector<double>{-0.5, 0.0, 0.5}, std::vector<double>{0, 0, 0}),
              2 * kPi * 0.125, 1e-12);
  // Symmetric in the two lines.
  EXPECT_NEAR(enclosed_volume(x, std::vector<double>{0.0, 0.5, 1.0}, std::vector<double>{0, 0, 0}),
              enclosed_volume(x, std::vector<double>{0, 0, 0}, std::vector<double>{0.0, 0.5, 1.0}), 1e-15);
}

TEST(VolumeError, ResamplingOntoCommonNodes) {
  // A DEM line on 5 nodes over [0, 1] and a model line on 3 nodes over [0, 0.8], both linear:
  // common range [0, 0.8]; with 9 nodes, y_D - y_M = 0.2 r + 0.1 is positive, so V_n = sum 2 pi r_i h_i dx
  // with h_i = 0.2 r_i + 0.1: exact for the midpoint rule plus 2 pi 0.2 dx^3/12 per interval... computed here
  // directly.
  const std::vector<double> rd = {0.0, 0.25, 0.5, 0.75, 1.0},
                            zd = {0.1, 0.35, 0.6, 0.85, 1.1};              // 1.0 r + 0.1
  const std::vector<double> rm = {0.0, 0.4, 0.8}, zm = {0.0, 0.32, 0.64};  // 0.8 r
  const auto v = volume_ratio_error(rd, zd, rm, zm, 1.0, 9);
  ASSERT_EQ(v.nodes.size(), 9u);
  EXPECT_DOUBLE_EQ(v.nodes.front(), 0.0);
  EXPECT_DOUBLE_EQ(v.nodes.back(), 0.8);
  double hand = 0.0;
  const double dx = 0.1;
  for (int i = 0; i < 8; ++i) {
    const double r = (i + 0.5) * dx;
    hand += 2 * kPi * r * (0.2 * r + 0.1) * dx;
  }
  EXPECT_NEAR(v.enclosed_volume, hand, 1e-12);
  // ... which approaches the exact integral 2 pi (0.2 r^3/3 + 0.1 r^2/2) on [0, 0.8] as the nodes get finer.
  const double exact = 2 * kPi * (0.2 * 0.512 / 3 + 0.1 * 0.64 / 2);
  EXPECT_NEAR(volume_ratio_error(rd, zd, rm, zm, 1.0, 2001).enclosed_volume, exact, 1e-6);
  EXPECT_THROW(volume_ratio_error(rd, zd, std::vector<double>{2.0, 3.0}, std::vector<double>{0, 0}, 1.0),
               core::InputError);
  EXPECT_THROW(volume_ratio_error(rd, zd, rm, zm, 0.0), core::InputError);
}

TEST(StockLine, RevolvedVolumeIsExactForPiecewiseLinearLines) {
  // A cone of height H over radius a: z = H (1 - r / a) for r < a. Its volume pi a^2 H / 3 is reproduced
  // exactly when a falls on a node.
  const double a = 0.5, H = 0.2;
  StockLine base = StockLine::flat(1.0, 101), cone = StockLine::flat(1.0, 101);
  for (std::size_t i = 0; i < cone.size(); ++i) cone.z[i] = std::max(0.0, H * (1.0 - cone.r[i] / a));
  EXPECT_NEAR(revolved_volume(cone, base), kPi * a * a * H / 3.0, 1e-12);
  EXPECT_NEAR(revolved_volume(base, cone), -kPi * a * a * H / 3.0, 1e-12);
  EXPECT_TRUE(cone.even());
  EXPECT_NEAR(cone.height_at(0.25), 0.1, 1e-12);
  EXPECT_EQ(cone.height_at(-1.0), H);
  EXPECT_EQ(cone.height_at(5.0), 0.0);
}
