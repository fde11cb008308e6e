// The angle-law file (docs/angle-law-format.md): the ranges of a case row at their edges, the term grammar,
// the all-four-surfaces rule and the writer's round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "stockline/core/angle_law_file.hpp"
#include "stockline/core/errors.hpp"

using namespace stockline;

namespace {

std::string one_case(const std::string& phi0, const std::string& theta) {
  return "kind = \"angle-law\"\n[[cases]]\nname = \"x\"\nphi0_deg = " + phi0 + "\ntheta_ch_deg = " + theta +
         "\na_in = -40.0\nb_in = 70.0\na_out = -6.0\nb_out = 30.0\n";
}

core::AngleLawFile parse(const std::string& text) {
  core::Config cfg = core::Config::parse(text, "law.toml");
  core::Section root = cfg.root();
  root.choice("kind", {"angle-law"}, "kind");
  return core::parse_angle_law_file(root);
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(AngleLawFile, ChuteAngleFromVerticalUpToButNotIncludingHorizontal) {
  EXPECT_EQ(parse(one_case("30", "0")).cases.at(0).theta_ch_deg, 0.0);  // vertical chute
  EXPECT_EQ(parse(one_case("30", "89.99")).cases.at(0).theta_ch_deg, 89.99);
  // 90 deg from the vertical is a horizontal chute: it throws nothing down, so no law belongs to it.
  const std::string e = error_of(one_case("30", "90"));
  EXPECT_NE(e.find("law.toml:"), std::string::npos) << e;
  EXPECT_NE(e.find("cases[0].theta_ch_deg"), std::string::npos) << e;
  EXPECT_NE(error_of(one_case("30", "-0.5")).find("theta_ch_deg"), std::string::npos);
  EXPECT_FALSE(core::theta_ch_range_deg().contains(90.0));
  EXPECT_TRUE(core::theta_ch_range_deg().contains(0.0));
}

TEST(AngleLawFile, ReposeAngleStrictlyBetweenFlatAndVertical) {
  EXPECT_EQ(parse(one_case("0.5", "35")).cases.at(0).phi0_deg, 0.5);
  EXPECT_NE(error_of(one_case("0", "35")).find("cases[0].phi0_deg"), std::string::npos);
  EXPECT_NE(error_of(one_case("90", "35")).find("cases[0].phi0_deg"), std::string::npos);
}

TEST(AngleLawFile, TermGrammarIsCanonicalAndClosed) {
  EXPECT_EQ(core::LawTerm::parse("theta_ch * phi0").text(), "phi0*theta_ch");
  EXPECT_EQ(core::LawTerm::parse("phi0^2").powers(), (std::array<int, 3>{2, 0, 0}));
  EXPECT_DOUBLE_EQ(core::LawTerm::parse("phi0*theta_ch").eval({30.0, 40.0, 2.0}), 1200.0);
  EXPECT_DOUBLE_EQ(core::LawTerm::parse("1").eval({30.0, 40.0, 2.0}), 1.0);
  EXPECT_THROW(core::LawTerm::parse("phi0^3"), std::invalid_argument);              // grammar yes, format no
  EXPECT_THROW(core::LawTerm::parse("phi0^5"), std::invalid_argument);              // power beyond 4
  EXPECT_THROW(core::LawTerm::parse("theta"), std::invalid_argument);               // unknown variable
  EXPECT_THROW(core::parse_terms({"phi0^2", "phi0*phi0"}), std::invalid_argument);  // same term twice
  for (const auto& t : core::angle_law_terms()) EXPECT_EQ(core::LawTerm::parse(t).text(), t);
  // A file must spell a term canonically.
  const std::string head = "kind = \"angle-law\"\n";
  std::string surf;
  for (const char* n : core::kSurfaceNames)
    surf += std::string("[surfaces.") + n + "]\nterms = [\"theta_ch*phi0\"]\ncoefficients = [1.0]\n";
  EXPECT_NE(error_of(head + surf).find("must be spelt \"phi0*theta_ch\""), std::string::npos);
}

TEST(AngleLawFile, AllFourSurfacesOrNoneAndSomething) {
  const std::string head = "kind = \"angle-law\"\n";
  const std::string e = error_of(head + "[surfaces.a_in]\nterms = [\"phi0\"]\ncoefficients = [1.0]\n");
  EXPECT_NE(e.find("surfaces.b_in"), std::string::npos) << e;  // the first one missing is named
  EXPECT_NE(e.find("all four"), std::string::npos) << e;
  EXPECT_NE(error_of(head).find("neither"), std::string::npos);
}

TEST(AngleLawFile, WriterRoundTripsBitForBit) {
  core::AngleLawFile law;
  law.source = "a \"quoted\" source\nover two lines";
  law.length_scale = 15.0;
  law.angle_ceiling_deg = 60.0;
  core::AngleLawCase c;
  c.name = "NA-1";
  c.phi0_deg = 28.5;
  c.theta_ch_deg = 35.0;
  c.a_in = -44.845000000000006;
  c.b_in = 0.1 + 0.2;
  c.a_out = -6.433;
  c.b_out = 1e-300;
  c.r2_in = 0.999;
  law.cases.push_back(c);
  for (const char* n : core::kSurfaceNames) {
    law.surfaces[n].terms = {"phi0^2", "phi0", "1"};
    law.surfaces[n].coefficients = {0.27, -1.0 / 3.0, 310.0};
  }
  const core::AngleLawFile back = parse(core::angle_law_toml(law));
  EXPECT_EQ(back.source, law.source);
  EXPECT_EQ(back.angle_ceiling_deg, 60.0);
  ASSERT_EQ(back.cases.size(), 1u);
  EXPECT_EQ(back.cases[0].a_in, c.a_in);
  EXPECT_EQ(back.cases[0].b_in, c.b_in);
  EXPECT_EQ(back.cases[0].b_out, c.b_out);
  EXPECT_EQ(back.cases[0].r2_in, 0.999);
  EXPECT_TRUE(std::isnan(back.cases[0].r2_out));
  EXPECT_TRUE(std::isnan(back.cases[0].stock_line_depth_m));
  EXPECT_EQ(back.surfaces.at("b_out").coefficients, law.surfaces.at("b_out").coefficients);
}
