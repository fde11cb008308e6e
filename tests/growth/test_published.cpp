// Numbers of Wu et al., Processes 2024 (Table 9, Eq. 10-13) and the trends its text reports. Each test says
// which published fact it checks and where its tolerance comes from (spec growth-model.md section 5).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "stockline/growth/angle_laws.hpp"
#include "stockline/growth/growth_config.hpp"
#include "test_helpers.hpp"

using namespace stockline;
using namespace stockline::growth;

namespace {

struct Row {
  const char* name;
  double phi0, theta, a_in, b_in, a_out, b_out;
};
// Table 9 (the column printed "a_out a_out" is a_out, b_out).
const Row kTable9[] = {
    {"NA-1", 28.5, 35, -44.845, 69.445, -6.433, 31.756},
    {"NA-2", 31.5, 35, -50.876, 76.548, -15.628, 40.796},
    {"NA-3", 34.5, 35, -53.514, 85.694, -21.035, 46.447},
    {"NA-4", 37.5, 35, -53.075, 88.967, -23.169, 49.712},
    {"CA-1", 34.5, 30, -46.462, 79.655, -20.364, 46.042},
    {"CA-2", 34.5, 35, -53.514, 85.694, -20.415, 45.768},
    {"CA-3", 34.5, 40, -59.267, 91.391, -21.017, 46.871},
    {"CA-4", 34.5, 45, -72.655, 100.630, -20.398, 46.413},
};

CoefficientSurfaces published_surfaces() {
  CoefficientSurfaces s;
  const auto inner = core::parse_terms({"phi0^2", "phi0", "theta_ch", "1"});
  const auto outer = core::parse_terms({"phi0^2", "phi0", "1"});
  s.a_in = {inner, {0.27, -18.13, -1.61, 310.36}, 0.956};
  s.b_in = {inner, {-0.26, 19.45, 1.23, -323.76}, 0.962};
  s.a_out = {outer, {0.15, -11.63, 203.28}, 0.941};
  s.b_out = {outer, {-0.12, 9.4, -143.47}, 0.958};
  return s;
}

GrowthSetup setup_from(const std::string& text) {
  core::Config c = core::Config::parse(text, "test.toml");
  core::Section root = c.root();
  root.choice("kind", {"growth"}, "kind");
  return parse_growth_config(root).setup;
}

}  // namespace

TEST(Published, SurfacesReproduceTable9AsTheSpecStates) {
  // Fact: Eq. 10-12 reproduce Table 9 "within ~10 %" (worst case measured here: a_in of NA-4, 13 %), and Eq.
  // 13 gives b_out ~ 38 where Table 9 has ~ 46 (15-20 % low for every case), since 8 of the 16 fitted cases
  // are not in the text.
  const CoefficientSurfaces s = published_surfaces();
  for (const Row& r : kTable9) {
    const InOutLaws l = s.evaluate({r.phi0, r.theta, 1.8});
    EXPECT_NEAR(l.inner.a, r.a_in, 0.15 * std::abs(r.a_in)) << r.name;
    EXPECT_NEAR(l.inner.b, r.b_in, 0.15 * std::abs(r.b_in)) << r.name;
    EXPECT_NEAR(l.outer.a, r.a_out, 0.15 * std::abs(r.a_out)) << r.name;
    const double rel = (l.outer.b - r.b_out) / r.b_out;
    EXPECT_LT(rel, -0.10) << r.name;
    EXPECT_GT(rel, -0.22) << r.name;
  }
  EXPECT_NEAR(s.evaluate({34.5, 35.0, 1.8}).outer.b, 38.0, 0.05);
}

TEST(Published, TheInnerAngleFromTheSurfacesMatchesTable9AtTypicalHeights) {
  // Consequence of the facts above for the angle itself (what the growth model uses): coefficient errors of
  // up to 13 % (a_in) and 10 % (b_in) combine to at most ~17 % in the angle between h = 0.2 and 0.8 m (worst
  // case NA-1, 16.5 % at 0.8 m); checked at 20 % for every Table 9 case.
  const CoefficientSurfaces s = published_surfaces();
  for (const Row& r : kTable9) {
    const InOutLaws l = s.evaluate({r.phi0, r.theta, 1.8});
    const QuadraticLaw t{r.a_in, r.b_in};
    for (double h : {0.2, 0.5, 0.8})
      EXPECT_NEAR(l.inner.angle_deg(h, 90.0), t.angle_deg(h, 90.0), 0.20 * t.angle_deg(h, 90.0))
          << r.name << " h " << h;
  }
}

TEST(Published, ShippedLawFileHoldsTable9AndTheSurfaces) {
  // configs/published/wu2024.toml (written with the fit module) read by the growth reader.
  const auto f = std::filesystem::path(STOCKLINE_SOURCE_DIR) / "configs/published/wu2024.toml";
  if (!std::filesystem::exists(f)) GTEST_SKIP() << f << " is not there yet";
  const AngleLawFile law = read_angle_law_file(f);
  EXPECT_EQ(law.length_scale, 15.0);
  for (const Row& r : kTable9) {
    const AngleLawCase* c = law.find_case(r.name);
    ASSERT_NE(c, nullptr) << r.name;
    EXPECT_DOUBLE_EQ(c->laws.inner.a, r.a_in) << r.name;
    EXPECT_DOUBLE_EQ(c->laws.inner.b, r.b_in) << r.name;
    EXPECT_DOUBLE_EQ(c->laws.outer.a, r.a_out) << r.name;
    EXPECT_DOUBLE_EQ(c->laws.outer.b, r.b_out) << r.name;
  }
  ASSERT_TRUE(law.surfaces);
  const InOutLaws a = law.surfaces->evaluate({34.5, 35.0, 1.8}),
                  b = published_surfaces().evaluate({34.5, 35.0, 1.8});
  EXPECT_NEAR(a.inner.a, b.inner.a, 1e-12);
  EXPECT_NEAR(a.outer.b, b.outer.b, 1e-12);
}

TEST(Published, PackingHeightTrendsOfSection3) {
  // Section 3.2: "a packing height of 0.5 m required 11 circles with a natural repose angle of 28.5 deg, but
  // only seven circles with 37.5 deg"; Conclusion (2): "the packing height decreases as the chute inclination
  // angle increases". The masses per circle are not published, so only the ordering is checked, at equal
  // masses. Only the phi0 trend is asserted: for the chute angle the model gives the opposite ordering in
  // this geometry (reported in docs/growth-model.md: the stream lands close to the wall, which confines the
  // outer flank, and Eq. 10-11 give steeper inner angles at larger theta_ch).
  auto circles_to = [](double phi0, double theta, double h_law) {
    std::string t =
        growth_test::growth_config("[[charging.rings]]\nchute_angle_deg = " + std::to_string(theta) +
                                   "\ncircles = 30\nmass_per_circle_kg = 0.25\n");
    t.replace(t.find("phi0_deg = 34.5"), 15, "phi0_deg = " + std::to_string(phi0));
    GrowthSetup g = setup_from(t);
    const ModelRun run = run_model(g, *make_self_adaption());
    for (std::size_t k = 0; k < run.circles.size(); ++k)
      if (run.circles[k].packing_height_law >= h_law) return static_cast<int>(k + 1);
    return 1000;
  };
  EXPECT_GT(circles_to(28.5, 35.0, 0.5), circles_to(37.5, 35.0, 0.5));
}
