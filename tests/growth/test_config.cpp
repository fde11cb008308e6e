// The growth config: the charging program, mass per circle from the three ways to give it, and bad input
// refused with messages that name the file, the key and what was expected.
#include <gtest/gtest.h>

#include <cstdio>

#include "stockline/core/charging_result.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/store.hpp"
#include "stockline/growth/growth_config.hpp"
#include "test_helpers.hpp"

using namespace stockline;
using namespace stockline::growth;
using growth_test::growth_config;

namespace {

GrowthConfig parse_text(const std::string& text, const std::string& name = "cfg.toml") {
  core::Config c = core::Config::parse(text, name);
  core::Section root = c.root();
  root.choice("kind", {"growth"}, "kind");
  return parse_growth_config(root);
}

std::string error_of(const std::string& text) {
  try {
    parse_text(text);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(GrowthConfig, ParsesTheDefaultsAndTheSurfaces) {
  const GrowthConfig c = parse_text(growth_config());
  const GrowthSetup& g = c.setup;
  EXPECT_NEAR(g.throat_radius_m, 0.2765, 1e-12);
  EXPECT_NEAR(g.stock_line_depth_m, 0.12, 1e-12);
  EXPECT_EQ(g.program.size(), 15u);
  EXPECT_NEAR(g.program[3].mass_kg, 0.25, 1e-12);
  EXPECT_EQ(g.length_scale, 15.0);
  EXPECT_EQ(g.nodes, 500u);
  EXPECT_EQ(g.volume_tolerance, 1e-3);
  EXPECT_EQ(g.chute.normal_load, NormalLoad::kMagnitude);
  EXPECT_EQ(g.edges, EdgeSource::kStream);
  EXPECT_EQ(g.models.size(), 3u);
  ASSERT_EQ(g.ring_laws.size(), 1u);
  // Eq. 10 at phi0 = 34.5, theta = 35 by hand: 321.3675 - 625.485 - 56.35 + 310.36 = -50.1075
  EXPECT_NEAR(g.ring_laws[0].inner.a, -50.1075, 1e-9);
}

TEST(GrowthConfig, CaseAndMatchSelection) {
  GrowthConfig c = parse_text(
      growth_config("[[charging.rings]]\nchute_angle_deg = 35.0\ncircles = 2\nmass_per_circle_kg = 0.1\n",
                    "coefficients = \"case\"\ncase = \"NA-3\"\n"));
  EXPECT_DOUBLE_EQ(c.setup.ring_laws[0].inner.a, -53.514);
  c = parse_text(
      growth_config("[[charging.rings]]\nchute_angle_deg = 35.0\ncircles = 2\nmass_per_circle_kg = 0.1\n",
                    "coefficients = \"match\"\n"));
  EXPECT_DOUBLE_EQ(c.setup.ring_laws[0].outer.b, 46.447);
  const std::string e = error_of(
      growth_config("[[charging.rings]]\nchute_angle_deg = 30.0\ncircles = 2\nmass_per_circle_kg = 0.1\n",
                    "coefficients = \"match\"\n"));
  EXPECT_NE(e.find("theta_ch = 30"), std::string::npos) << e;
  EXPECT_NE(
      error_of(
          growth_config("[[charging.rings]]\nchute_angle_deg = 35.0\ncircles = 2\nmass_per_circle_kg = 0.1\n",
                        "coefficients = \"case\"\ncase = \"XX-1\"\n"))
          .find("no case \"XX-1\""),
      std::string::npos);
}

TEST(GrowthConfig, ChargingProgramMassesFromRingRateOrBatch) {
  // Two rings; the rate gives 0.02 kg/s * 7.5 s = 0.15 kg per circle.
  GrowthConfig c = parse_text(growth_config(
      "discharge_rate_kg_per_s = 0.02\n[[charging.rings]]\nchute_angle_deg = 35.0\ncircles = 3\n"
      "[[charging.rings]]\nchute_angle_deg = 30.0\ncircles = 2\nmass_per_circle_kg = 0.4\n"));
  ASSERT_EQ(c.setup.program.size(), 5u);
  EXPECT_NEAR(c.setup.program[0].mass_kg, 0.15, 1e-12);
  EXPECT_EQ(c.setup.program[3].ring, 1);
  EXPECT_EQ(c.setup.program[3].chute_angle_deg, 30.0);
  EXPECT_NEAR(c.setup.program[4].mass_kg, 0.4, 1e-12);
  EXPECT_EQ(c.setup.ring_laws.size(), 2u);
  EXPECT_NE(c.setup.ring_laws[0].inner.a, c.setup.ring_laws[1].inner.a);  // Eq. 10 depends on theta_ch
  // Batch alone: spread evenly over the circles.
  c = parse_text(
      growth_config("batch_mass_kg = 1.0\n[[charging.rings]]\nchute_angle_deg = 35.0\ncircles = 4\n"));
  EXPECT_NEAR(c.setup.program[2].mass_kg, 0.25, 1e-12);
  // Batch and rate: circles at rate * period until the batch is used; the last one is partial.
  c =
      parse_text(growth_config("batch_mass_kg = 0.4\ndischarge_rate_kg_per_s = 0.02\n"
                               "[[charging.rings]]\nchute_angle_deg = 35.0\ncircles = 5\n"));
  ASSERT_EQ(c.setup.program.size(), 3u);
  EXPECT_NEAR(c.setup.program[2].mass_kg, 0.1, 1e-12);
  const std::string e =
      error_of(growth_config("batch_mass_kg = 1.0\ndischarge_rate_kg_per_s = 0.02\n"
                             "[[charging.rings]]\nchute_angle_deg = 35.0\ncircles = 2\n"));
  EXPECT_NE(e.find("charging.batch_mass_kg"), std::string::npos) << e;
  EXPECT_NE(e.find("add circles"), std::string::npos) << e;
}

TEST(GrowthConfig, BadInputIsRefusedWithAClearMessage) {
  struct Case {
    std::string text, key, what;
  };
  const std::string ring = "[[charging.rings]]\nchute_angle_deg = 35.0\ncircles = 3\n";
  const Case cases[] = {
      {growth_config(ring + "mass_per_circle_kg = -0.1\n"), "charging.rings[0].mass_per_circle_kg",
       "expected"},
      {growth_config("[[charging.rings]]\nchute_angle_deg = 95.0\ncircles = 3\nmass_per_circle_kg = 0.1\n"),
       "charging.rings[0].chute_angle_deg", "expected"},
      {growth_config("[[charging.rings]]\nchute_angle_deg = -5.0\ncircles = 3\nmass_per_circle_kg = 0.1\n"),
       "charging.rings[0].chute_angle_deg", "expected"},
      {growth_config(""), "charging.rings", "charging program is empty"},
      {growth_config(ring), "charging.rings[0].mass_per_circle_kg", "no mass for this ring"},
      {growth_config(ring + "mass_per_circle_kg = 0.1\nmass_per_circl_kg = 0.1\n"), "mass_per_circl_kg",
       "did you mean"},
      {growth_config(ring + "mass_per_circle_kg = 0.1\n",
                     "coefficients = \"surfaces\"\nlaw_file = \"nope.toml\"\n"),
       "angles", "exactly one"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e.find("cfg.toml:"), std::string::npos) << e;
    EXPECT_NE(e.find(c.key), std::string::npos) << c.key << ": " << e;
    EXPECT_NE(e.find(c.what), std::string::npos) << c.what << ": " << e;
  }
  // A chute whose tip is outside the throat.
  std::string t = growth_config(ring + "mass_per_circle_kg = 0.1\n");
  t.replace(t.find("throat_radius_mm = 276.5"), 24, "throat_radius_mm = 140.0");  // tip at 148.7 mm
  std::string e = error_of(t);
  EXPECT_NE(e.find("outside the throat"), std::string::npos) << e;
}

TEST(GrowthConfig, LawFileIsResolvedBesideTheConfigAndReadStrictly) {
  const auto d = growth_test::temp_dir("cfg");
  std::string law = growth_test::published_inline_law();
  // Turn the inline table into a file of its own.
  std::string file = "kind = \"angle-law\"\n";
  for (std::size_t p = 0; (p = law.find("angles.law.", p)) != std::string::npos;) law.erase(p, 11);
  law.erase(law.find("[angles.law]"), 12);
  growth_test::write_file(d / "laws.toml", file + law);
  std::string cfg = growth_config();
  const std::string inl = growth_test::published_inline_law();
  cfg.replace(cfg.find(inl), inl.size(), "law_file = \"laws.toml\"\n");
  growth_test::write_file(d / "g.toml", cfg);
  core::Config c = core::Config::load_file(d / "g.toml");
  core::Section root = c.root();
  root.choice("kind", {"growth"}, "kind");
  const GrowthConfig g = parse_growth_config(root);
  EXPECT_EQ(g.law.cases.size(), 1u);
  EXPECT_NE(g.law_origin.find("laws.toml"), std::string::npos);
  // A misspelt key inside the law file is reported at the law file.
  growth_test::write_file(d / "laws.toml", file + law + "\nlenght_scale = 3\n");
  core::Config c2 = core::Config::load_file(d / "g.toml");
  core::Section root2 = c2.root();
  root2.choice("kind", {"growth"}, "kind");
  try {
    parse_growth_config(root2);
    ADD_FAILURE() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("laws.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("lenght_scale"), std::string::npos) << e.what();
  }
  // An empty law_file, or one naming a folder, is refused at the key (not read as the config's folder).
  for (const std::string& v : {std::string(""), std::string(".")}) {
    std::string bad = cfg;
    bad.replace(bad.find("law_file = \"laws.toml\""), 22, "law_file = \"" + v + "\"");
    growth_test::write_file(d / "g.toml", bad);
    core::Config c3 = core::Config::load_file(d / "g.toml");
    core::Section root3 = c3.root();
    root3.choice("kind", {"growth"}, "kind");
    try {
      parse_growth_config(root3);
      ADD_FAILURE() << "no error for law_file = \"" << v << "\"";
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("g.toml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("angles.law_file"), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(d);
}

// charging.from_dem on a multi-ring DEM program: each circle at its own /circles/NNN/chute_angle (the root
// theta_ch_deg is the first ring's only), one ring per run of equal angles with that angle's laws.
TEST(GrowthConfig, ProgramFromDemGivesEachCircleItsOwnChuteAngle) {
  const auto d = growth_test::temp_dir("from_dem_rings");
  core::ChargingResultFile f;
  f.theta_ch_deg = 36.0;  // the first ring's angle, as the DEM scene writes it
  f.rings = 2;
  f.sector_deg = 90.0;
  const double angle[5] = {36.0, 36.0, 36.0, 30.0, 30.0};
  for (int k = 0; k < 5; ++k) {
    core::ChargingCircle c;
    char n[8];
    std::snprintf(n, sizeof n, "%03d", k + 1);
    c.name = n;
    c.mass_charged_kg = 0.05 + 0.01 * k;
    c.chute_angle_deg = angle[k];
    f.circles.push_back(c);
  }
  auto write = [&](const core::ChargingResultFile& file) {
    core::H5Writer w(d / "dem.h5");
    core::write_charging(w, file);
    w.commit();
  };
  write(f);
  std::string text = growth_config("from_dem = true\n");
  text.replace(text.find("[trajectory]\n"), 13,
               "[trajectory]\nedges = \"stream\"\ndem_file = \"" + (d / "dem.h5").string() + "\"\n");
  GrowthConfig c = parse_text(text);
  load_dem_inputs(c);
  const GrowthSetup& g = c.setup;
  ASSERT_EQ(g.program.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(g.program[k].chute_angle_deg, angle[k]) << k;
    EXPECT_EQ(g.program[k].ring, k < 3 ? 0 : 1) << k;
    EXPECT_NEAR(g.program[k].mass_kg, 4.0 * (0.05 + 0.01 * k), 1e-15) << k;  // 90 deg sector -> full ring
  }
  // The laws of each ring are the surfaces at its own angle (a_in depends on theta_ch: -1.61 per deg).
  ASSERT_EQ(g.ring_laws.size(), 2u);
  EXPECT_EQ(g.ring_laws[0].inner.a, laws_for(c, 36.0).inner.a);
  EXPECT_EQ(g.ring_laws[1].inner.a, laws_for(c, 30.0).inner.a);
  EXPECT_NEAR(g.ring_laws[1].inner.a - g.ring_laws[0].inner.a, 1.61 * 6.0, 1e-9);
  // A multi-ring file without a circle's angle is refused, naming the dataset.
  f.circles[3].chute_angle_deg.reset();
  write(f);
  GrowthConfig again = parse_text(text);
  try {
    load_dem_inputs(again);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/circles/004/chute_angle"), std::string::npos) << e.what();
  }
  // A single-ring file without per-circle angles: every circle at theta_ch_deg, one ring.
  f.rings.reset();
  for (auto& ci : f.circles) ci.chute_angle_deg.reset();
  write(f);
  GrowthConfig one = parse_text(text);
  load_dem_inputs(one);
  ASSERT_EQ(one.setup.ring_laws.size(), 1u);
  for (const auto& p : one.setup.program) EXPECT_EQ(p.chute_angle_deg, 36.0);
  std::filesystem::remove_all(d);
}
