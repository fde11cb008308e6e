// Scene configs: defaults are the seed's set-up; bad scene input is refused with a message naming the key.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "stockline/dem/scenes/charging.hpp"
#include "stockline/dem/scenes/chute_model.hpp"
#include "stockline/dem/scenes/repose.hpp"
#include "stockline/dem/scenes/trajectory.hpp"

using namespace stockline;
using namespace stockline::dem::scenes;

namespace {
template <class F>
auto parse(const std::string& text, F f) {
  core::Config cfg = core::Config::parse(text, "test.toml");
  core::Section root = cfg.root();
  root.string("kind", "kind");
  return f(root);
}
// Parse and expect a ConfigError whose message contains every fragment.
template <class F>
void refused(const std::string& text, F f, std::initializer_list<const char*> fragments) {
  try {
    parse(text, f);
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const core::ConfigError& e) {
    const std::string m = e.what();
    for (const char* s : fragments) EXPECT_NE(m.find(s), std::string::npos) << "'" << s << "' not in: " << m;
  }
}
auto charging = [](core::Section& r) { return parse_charging_config(r); };
auto trajectory = [](core::Section& r) { return parse_trajectory_config(r); };
auto repose = [](core::Section& r) { return parse_repose_config(r); };
}  // namespace

TEST(SceneConfig, ChargingDefaultsAreTheSeedSetup) {
  auto c = parse("kind = \"charging\"\n", charging);
  EXPECT_NEAR(c.throat_radius_m, 0.2765, 1e-12);
  EXPECT_NEAR(c.chute.length_m, 0.2593, 1e-12);
  EXPECT_NEAR(c.chute.omega_rad_per_s, 8 * 2 * M_PI / 60, 1e-12);
  EXPECT_EQ(c.columns.radial, 64);
  EXPECT_EQ(c.columns.circumferential, 15);
  EXPECT_NEAR(c.sector_deg, 90.0, 1e-12);
  // A thin sector keeps the seed's 15 monitors, over its own arc, and surface heights by default.
  const auto thin = parse(
      "kind = \"charging\"\n[furnace]\nsector_deg = 12\nside = \"periodic\"\ninner_radius_mm = "
      "60\n[monitors]\nr_min_mm = 60\n",
      charging);
  EXPECT_EQ(thin.columns.circumferential, 15);
  EXPECT_TRUE(thin.columns.periodic);
  EXPECT_FALSE(c.columns.periodic);
  EXPECT_TRUE(c.columns.cell_height == stockline::dem::monitors::CellHeight::kSurface);
  EXPECT_EQ(c.circles, 15);
  EXPECT_EQ(c.material.radii_m.size(), 5u);
  EXPECT_NEAR(c.material.particle_particle.eta_r, 0.32, 1e-12);
  EXPECT_NEAR(c.material.particle_wall.eta_r, 0.64, 1e-12);
  EXPECT_NEAR(c.chute.pivot_z_m, 1.8 / 15 + 0.150, 1e-12);
}

TEST(SceneConfig, BadChargingInputIsRefused) {
  refused("kind = \"charging\"\n[chute]\nlength_mm = 300\n", charging,
          {"test.toml", "chute.length_mm", "longer than the furnace throat radius"});
  refused("kind = \"charging\"\n[feed]\nmass_rate_kg_per_s = 0\n", charging, {"feed.mass_rate_kg_per_s"});
  refused("kind = \"charging\"\n[furnace]\nsector_deg = 0\n", charging, {"furnace.sector_deg"});
  refused("kind = \"charging\"\n[furnace]\nsector_deg = 400\n", charging, {"furnace.sector_deg"});
  refused("kind = \"charging\"\n[monitors]\nr_max_mm = 300\n", charging,
          {"monitors.r_max_mm", "outside the bed"});
  refused("kind = \"charging\"\n[monitors]\nr_min_mm = 290\n", charging, {"monitors.r_min_mm"});
  refused("kind = \"charging\"\n[monitors]\nflank_from = 0.9\nflank_to = 0.5\n", charging,
          {"monitors.flank_to"});
  refused("kind = \"charging\"\n[charge]\nmass_per_circle_kg = 0\n", charging, {"charge.mass_per_circle_kg"});
  refused("kind = \"charging\"\n[furnace]\nsector_deg = 200\n", charging, {"furnace.sector_deg", "180"});
  refused("kind = \"charging\"\n[feed]\nmass_rate_kg_per_s = 0.1\n", charging,
          {"feed.mass_rate_kg_per_s", "mass_per_circle"});
  refused("kind = \"charging\"\n[chute]\nspeed_rpm = 0\n", charging, {"chute.speed_rpm"});
  refused("kind = \"charging\"\n[furnace]\nsector_deg = 10\nside = \"periodic\"\ninner_radius_mm = 10\n",
          charging, {"furnace.inner_radius_mm", "at least"});
  refused("kind = \"charging\"\n[furnace]\nside = \"mirror\"\n", charging, {"furnace.side", "periodic"});
  refused("kind = \"charging\"\n[chute]\nlenght_mm = 250\n", charging,
          {"chute.lenght_mm", "did you mean 'length_mm'"});
  refused("kind = \"charging\"\n[material]\ncontact_from = \"phi0_table\"\nphi0_deg = 50\n", charging,
          {"material.phi0_deg", "outside the phi0"});
  refused(
      "kind = \"charging\"\n[material]\ncontact_from = \"phi0_table\"\n[material.particle_particle]\n"
      "rolling_friction = 0.3\n",
      charging, {"rolling_friction", "phi0_table"});
  refused("kind = \"charging\"\n[material]\nradii_mm = [1, 2]\nmass_percent = [50]\n", charging,
          {"material.mass_percent"});
}

// The health check's overlap limit is a [run] key (0.3 unless set; the paper cases set 0.5, docs/scenes.md).
TEST(SceneConfig, OverlapLimitIsARunKey) {
  EXPECT_NEAR(parse("kind = \"charging\"\n", charging).run.max_overlap_ratio, 0.3, 1e-15);
  EXPECT_NEAR(parse("kind = \"charging\"\n[run]\nmax_overlap_ratio = 0.5\n", charging).run.max_overlap_ratio,
              0.5, 1e-15);
  refused("kind = \"charging\"\n[run]\nmax_overlap_ratio = 0\n", charging,
          {"run.max_overlap_ratio", "[0.01, 1"});
  refused("kind = \"repose\"\n[run]\nmax_overlap_ratio = 1.5\n", repose, {"run.max_overlap_ratio"});
}

// Release regions that would start particles inside a wall (found otherwise only as a diverged run, exit 3)
// are refused when the config is read, naming the key to change.
TEST(SceneConfig, ReleaseRegionsMustClearTheWalls) {
  const std::string thin = "[furnace]\nsector_deg = 10\ninner_radius_mm = 80\n[monitors]\nr_min_mm = 80\n";
  // At 5 deg the tip stands at r = 22.6 mm, inside the 80 mm inner wall; at 35 deg (148.7 mm) it is clear.
  refused("kind = \"charging\"\n" + thin + "[chute]\ninclination_deg = 5\n", charging,
          {"chute.inclination_deg", "inside the inner wall"});
  EXPECT_NO_THROW(parse("kind = \"charging\"\n" + thin + "[chute]\ninclination_deg = 35\n", charging));
  // A 3 deg sector is 7.8 mm wide at r = 148.7 mm: the 7.95 mm release region overlaps the side walls.
  refused("kind = \"charging\"\n[furnace]\nsector_deg = 3\ninner_radius_mm = 80\n[monitors]\nr_min_mm = 80\n",
          charging, {"furnace.sector_deg", "side walls"});
  refused("kind = \"charging\"\n[chute]\ninclination_deg = 80\n", charging,
          {"chute.inclination_deg", "no exit speed"});
  // In a multi-ring program the ring whose angle is wrong is named.
  refused("kind = \"charging\"\n" + thin +
              "[[charge.rings]]\nchute_angle_deg = 35\ncircles = 1\nmass_per_circle_kg = 0.15\n"
              "[[charge.rings]]\nchute_angle_deg = 5\ncircles = 1\nmass_per_circle_kg = 0.15\n",
          charging, {"charge.rings[1].chute_angle_deg", "inside the inner wall"});
}

TEST(SceneConfig, AMultiRingProgramGivesEachRingItsAngleCirclesAndMass) {
  const std::string rings =
      "[[charge.rings]]\nchute_angle_deg = 36.0\ncircles = 3\nmass_per_circle_kg = 0.3\n"
      "[[charge.rings]]\nchute_angle_deg = 30.0\ncircles = 2\nmass_per_circle_kg = 0.2\n";
  auto c = parse("kind = \"charging\"\n[charge]\n" + rings, charging);
  ASSERT_EQ(c.rings.size(), 2u);
  EXPECT_EQ(c.circles, 5);
  EXPECT_NEAR(c.rings[1].inclination_rad, 30.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(c.rings[1].circles, 2);
  EXPECT_DOUBLE_EQ(c.rings[1].mass_per_circle_kg, 0.2);
  EXPECT_NEAR(c.chute.inclination_rad, 36.0 * std::numbers::pi / 180.0, 1e-12);  // the first ring's
  refused("kind = \"charging\"\n[charge]\ncircles = 4\n" + rings, charging,
          {"charge.circles", "[[charge.rings]]"});
  refused("kind = \"charging\"\n[chute]\ninclination_deg = 35\n[charge]\n" + rings, charging,
          {"chute.inclination_deg", "[[charge.rings]]"});
}

TEST(SceneConfig, Phi0TableSetsRollingFriction) {
  auto lo =
      parse("kind = \"charging\"\n[material]\ncontact_from = \"phi0_table\"\nphi0_deg = 28.5\n", charging);
  auto mid =
      parse("kind = \"charging\"\n[material]\ncontact_from = \"phi0_table\"\nphi0_deg = 34\n", charging);
  auto hi =
      parse("kind = \"charging\"\n[material]\ncontact_from = \"phi0_table\"\nphi0_deg = 37.5\n", charging);
  EXPECT_NEAR(mid.material.particle_particle.mu_r, 0.35, 1e-12);  // the seed's coke point
  EXPECT_LT(lo.material.particle_particle.mu_r, mid.material.particle_particle.mu_r);
  EXPECT_GT(hi.material.particle_particle.mu_r, mid.material.particle_particle.mu_r);
  auto own = parse(
      "kind = \"charging\"\n[material]\ncontact_from = \"phi0_table\"\nphi0_deg = 30\n"
      "phi0_table_deg = [25, 35]\nphi0_table_mu_r = [0.1, 0.3]\nphi0_table_eta_r = [0.2, 0.4]\n",
      charging);
  EXPECT_NEAR(own.material.particle_particle.mu_r, 0.2, 1e-12);
  EXPECT_NEAR(own.material.particle_particle.eta_r, 0.3, 1e-12);
}

TEST(SceneConfig, TruncatedAndCoarseGrainedDistribution) {
  auto c = parse("kind = \"charging\"\n[material]\nmin_radius_mm = 1.7\nradius_scale = 1.5\n", charging);
  ASSERT_EQ(c.material.radii_m.size(), 3u);
  EXPECT_NEAR(c.material.radii_m[0], 1.7e-3 * 1.5, 1e-12);
  double s = 0;
  for (double f : c.material.mass_fractions) s += f;
  EXPECT_NEAR(s, 1.0, 1e-12);
  EXPECT_NEAR(c.material.mass_fractions[0], 46.0 / 75.0, 1e-12);
}

TEST(SceneConfig, BadTrajectoryInputIsRefused) {
  refused("kind = \"trajectory\"\n[chute]\npivot_height_mm = 400\n[capture]\nplane_z_mm = 250\n", trajectory,
          {"capture.plane_z_mm", "not below the chute tip"});
  refused("kind = \"trajectory\"\n[chute]\nlength_mm = 280\n", trajectory, {"chute.length_mm", "longer"});
  refused("kind = \"trajectory\"\n[feed]\nmass_rate_kg_per_s = 0\n", trajectory, {"feed.mass_rate_kg_per_s"});
  refused("kind = \"trajectory\"\n[capture]\nedge_percent = 0\n", trajectory, {"capture.edge_percent"});
  auto t = parse("kind = \"trajectory\"\n[chute]\ninclination_deg = 40\n", trajectory);
  EXPECT_NEAR(t.chute.inclination_rad, 40 * M_PI / 180, 1e-12);
  EXPECT_EQ(t.landing.bins, 64);
  EXPECT_NEAR(t.landing.edge_fraction, 0.03, 1e-12);
}

TEST(SceneConfig, BadReposeInputIsRefused) {
  refused("kind = \"repose\"\n[pour]\nmass_rate_kg_per_s = 0\n", repose, {"pour.mass_rate_kg_per_s"});
  refused("kind = \"repose\"\n[pour.funnel]\noutlet_diameter_mm = 120\n", repose,
          {"outlet_diameter_mm", "narrower"});
  refused("kind = \"repose\"\n[pour.funnel]\noutlet_diameter_mm = 10\n", repose,
          {"outlet_diameter_mm", "arch"});
  // A lifted cylinder too narrow or too low for its fill region to hold a largest particle.
  refused("kind = \"repose\"\n[pour]\nmethod = \"cylinder\"\n[pour.cylinder]\ndiameter_mm = 12\n", repose,
          {"pour.cylinder.diameter_mm", "fill region"});
  refused("kind = \"repose\"\n[pour]\nmethod = \"cylinder\"\n[pour.cylinder]\nheight_mm = 6\n", repose,
          {"pour.cylinder.height_mm", "fill region"});
  refused("kind = \"repose\"\n[pour]\nmethod = \"cylinder\"\n[pour.cylinder]\ndiameter_mm = 250\n", repose,
          {"pour.cylinder.diameter_mm", "inside the base"});
  refused("kind = \"repose\"\n[measure]\nflank_from = 0.8\nflank_to = 0.3\n", repose, {"measure.flank_to"});
  refused("kind = \"repose\"\n[pour]\nmethod = \"bucket\"\n", repose, {"pour.method"});
}

// growth-model.md section 1: omega = 0 and mu = 0 reduce the chute to a frictionless incline, and the free
// fall to plain projectile motion.
TEST(ChuteModel, ReducesToIncline) {
  ChuteGeometry g;
  g.omega_rad_per_s = 0;
  g.friction = 0;
  g.entry_speed_m_per_s = 0;
  g.inclination_rad = 0.6;
  auto e = chute_exit(g);
  EXPECT_NEAR(e.v_c, std::sqrt(2 * 9.81 * g.length_m * std::cos(0.6)), 1e-12);
  EXPECT_NEAR(e.rho_t, g.length_m * std::sin(0.6), 1e-12);
  const double drop = 0.3;
  const double t = (-e.w_down + std::sqrt(e.w_down * e.w_down + 2 * 9.81 * drop)) / 9.81;
  EXPECT_NEAR(landing_radius_on_plane(e, e.z_t - drop), e.rho_t + e.u_r * t, 1e-12);
  // Friction slows, rotation speeds up.
  g.friction = 0.5;
  const double slow = chute_exit(g).v_c;
  EXPECT_LT(slow, e.v_c);
  g.omega_rad_per_s = 5;
  EXPECT_GT(chute_exit(g).v_c, slow);
  // A flat, rough, still chute cannot deliver.
  g.omega_rad_per_s = 0;
  g.inclination_rad = 1.4;
  g.friction = 1.0;
  EXPECT_THROW(chute_exit(g), core::InputError);
}
