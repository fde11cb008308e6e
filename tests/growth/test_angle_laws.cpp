// The angle-law reader (docs/angle-law-format.md) and the quadratic law with its vertex clamp and ceiling.
#include <gtest/gtest.h>

#include <cmath>

#include "stockline/core/errors.hpp"
#include "stockline/growth/angle_laws.hpp"
#include "test_helpers.hpp"

using namespace stockline;
using namespace stockline::growth;

namespace {

const char* kDocExample = R"(kind = "angle-law"
source = "Wu et al., Processes 2024, Table 9 and Eq. 10-13"
length_scale = 15.0
angle_ceiling_deg = 60.0
[[cases]]
name = "NA-1"
phi0_deg = 28.5
theta_ch_deg = 35.0
stock_line_depth_m = 1.8
a_in = -44.845
b_in = 69.445
a_out = -6.433
b_out = 31.756
r2_in = 0.999
r2_out = 0.998
[surfaces.a_in]
terms = ["phi0^2", "phi0", "theta_ch", "1"]
coefficients = [0.27, -18.13, -1.61, 310.36]
r2 = 0.956
[surfaces.b_in]
terms = ["phi0^2", "phi0", "theta_ch", "1"]
coefficients = [-0.26, 19.45, 1.23, -323.76]
[surfaces.a_out]
terms = ["phi0^2", "phi0", "1"]
coefficients = [0.15, -11.63, 203.28]
[surfaces.b_out]
terms = ["phi0^2", "phi0", "1"]
coefficients = [-0.12, 9.4, -143.47]
)";

AngleLawFile parse_text(const std::string& text) {
  core::Config c = core::Config::parse(text, "law.toml");
  core::Section root = c.root();
  root.choice("kind", {"angle-law"}, "kind");
  return parse_angle_law(root);
}

std::string error_of(const std::string& text) {
  try {
    parse_text(text);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(AngleLaws, ReadsTheDocumentedExample) {
  const AngleLawFile f = parse_text(kDocExample);
  EXPECT_EQ(f.length_scale, 15.0);
  ASSERT_TRUE(f.angle_ceiling_deg);
  EXPECT_EQ(*f.angle_ceiling_deg, 60.0);
  ASSERT_EQ(f.cases.size(), 1u);
  EXPECT_EQ(f.cases[0].name, "NA-1");
  EXPECT_DOUBLE_EQ(f.cases[0].laws.inner.a, -44.845);
  EXPECT_DOUBLE_EQ(f.cases[0].laws.outer.b, 31.756);
  ASSERT_TRUE(f.cases[0].stock_line_depth_m);
  ASSERT_TRUE(f.surfaces);
  // Eq. 10 at phi0 = 28.5, theta = 35: 219.3075 - 516.705 - 56.35 + 310.36 = -43.3875 by hand
  const InOutLaws l = f.surfaces->evaluate({28.5, 35.0, 1.8});
  EXPECT_NEAR(l.inner.a, 0.27 * 812.25 - 18.13 * 28.5 - 1.61 * 35 + 310.36, 1e-12);
  EXPECT_NEAR(l.inner.a, -43.3875, 1e-9);
  EXPECT_NEAR(l.outer.b, -0.12 * 812.25 + 9.4 * 28.5 - 143.47, 1e-12);
  EXPECT_EQ(f.find_case("NA-1"), &f.cases[0]);
  EXPECT_EQ(f.find_case("NA-9"), nullptr);
  EXPECT_EQ(f.match_case({28.5, 35.0, 1.8}), &f.cases[0]);
  EXPECT_EQ(f.match_case({28.5, 40.0, 1.8}), nullptr);
}

TEST(AngleLaws, EveryTermEvaluates) {
  const CaseParameters p{30.0, 40.0, 2.0};
  const double expect[] = {1.0, 30.0, 900.0, 40.0, 1600.0, 1200.0, 2.0, 4.0};
  const auto& names = core::angle_law_terms();
  ASSERT_EQ(names.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    const CoefficientSurface one{core::parse_terms({names[i]}), {2.0}, std::nullopt};
    EXPECT_DOUBLE_EQ(one.evaluate(p), 2.0 * expect[i]) << names[i];
  }
}

TEST(AngleLaws, VertexClampAndCeiling) {
  const QuadraticLaw l{-53.514, 85.694};  // NA-3 inner
  const double hv = 85.694 / (2 * 53.514);
  EXPECT_NEAR(l.vertex_height(), hv, 1e-12);
  const double top = l.raw_deg(hv);
  EXPECT_NEAR(l.angle_deg(0.5, 90.0), -53.514 * 0.25 + 85.694 * 0.5, 1e-12);
  EXPECT_NEAR(l.angle_deg(hv, 90.0), top, 1e-12);
  EXPECT_NEAR(l.angle_deg(2.0 * hv, 90.0), top,
              1e-12);  // beyond the vertex the raw law falls; the clamp holds
  EXPECT_LT(l.raw_deg(2.0 * hv), top - 1.0);
  EXPECT_NEAR(l.angle_deg(2.0 * hv, 30.0), 30.0, 1e-12);
  EXPECT_EQ(l.angle_deg(-1.0, 90.0), 0.0);
  // A rising law (a >= 0) has no vertex.
  EXPECT_TRUE(std::isinf((QuadraticLaw{1.0, 2.0}).vertex_height()));
}

TEST(AngleLaws, StrictErrorsNameFileKeyAndWhat) {
  std::string t = kDocExample;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = t;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  std::string e = error_of(with("\"phi0^2\", \"phi0\", \"1\"]\ncoefficients = [0.15",
                                "\"phi0^3\", \"phi0\", \"1\"]\ncoefficients = [0.15"));
  EXPECT_NE(e.find("law.toml:"), std::string::npos) << e;
  EXPECT_NE(e.find("surfaces.a_out.terms"), std::string::npos) << e;
  EXPECT_NE(e.find("phi0^3"), std::string::npos) << e;
  e = error_of(with("coefficients = [0.15, -11.63, 203.28]", "coefficients = [0.15, -11.63]"));
  EXPECT_NE(e.find("surfaces.a_out.coefficients"), std::string::npos) << e;
  e = error_of(with("b_out = 31.756", "b_outt = 31.756"));  // a required key missing is named first
  EXPECT_NE(e.find("cases[0].b_out"), std::string::npos) << e;
  EXPECT_NE(e.find("missing required key"), std::string::npos) << e;
  e = error_of(with("source = ", "sourse = "));
  EXPECT_NE(e.find("'sourse'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean"), std::string::npos) << e;
  e = error_of(with("phi0_deg = 28.5", "phi0_deg = 95.0"));
  EXPECT_NE(e.find("cases[0].phi0_deg"), std::string::npos) << e;
  e = error_of("kind = \"angle-law\"\nlength_scale = 15.0\n");
  EXPECT_NE(e.find("neither"), std::string::npos) << e;
  e = error_of(std::string(kDocExample) +
               "[[cases]]\nname = \"NA-1\"\nphi0_deg = 30.0\ntheta_ch_deg = 35.0\n"
               "a_in = 1\nb_in = 1\na_out = 1\nb_out = 1\n");
  EXPECT_NE(e.find("twice"), std::string::npos) << e;
  e = error_of(with(
      "[surfaces.b_out]\nterms = [\"phi0^2\", \"phi0\", \"1\"]\ncoefficients = [-0.12, 9.4, -143.47]\n", ""));
  EXPECT_NE(e.find("surfaces.b_out"), std::string::npos) << e;
}

TEST(AngleLaws, ReadsAFileAndChecksItsKind) {
  const auto d = growth_test::temp_dir("laws");
  growth_test::write_file(d / "ok.toml", kDocExample);
  EXPECT_EQ(read_angle_law_file(d / "ok.toml").cases.size(), 1u);
  std::string wrong = kDocExample;
  wrong.replace(0, std::string("kind = \"angle-law\"").size(), "kind = \"growth\"");
  growth_test::write_file(d / "wrong.toml", wrong);
  EXPECT_THROW(read_angle_law_file(d / "wrong.toml"), core::ConfigError);
  EXPECT_THROW(read_angle_law_file(d / "missing.toml"), core::ConfigError);
  std::filesystem::remove_all(d);
}
