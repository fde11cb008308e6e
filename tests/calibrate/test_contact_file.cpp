// The contact-parameter file: written by `stockline calibrate`, taken by reference by scene configs
// (contact_from = "calibration"). Round trip, the values a charging config takes from it, the refusals (a
// file of another material, a key it lacks, a key given twice) and the fidelity warning.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "run_cli.hpp"
#include "stockline/core/config.hpp"
#include "stockline/core/contact_file.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/phi0_table_file.hpp"
#include "stockline/core/store.hpp"
#include "stockline/dem/scenes/charging.hpp"

namespace fs = std::filesystem;
using namespace stockline;

namespace {
fs::path dir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("stockline_contact_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

// A calibration of eta_r at the quick fidelity (coarse classes, dt 0.3 of the bound). The value has all
// 17 digits so that a lossy round trip would show.
core::ContactFile quick_file(const std::string& material = "coke") {
  core::ContactFile f;
  f.material = material;
  f.status = "converged";
  f.target_angle_deg = 34.5;
  f.angle_deg = 34.31;
  f.angle_stderr_deg = 0.52;
  f.evaluations = 6;
  f.replicate_runs = 24;
  f.cpu_s = 151.25;
  f.calibration_config = "configs/demo/calibration.toml";
  f.history = "calibration.h5";
  f.parameters.push_back(
      {"material.particle_particle.rolling_damping", "eta_r", 0.61234567890123456, 0.21, "1"});
  f.fidelity.radii_mm = {1.7, 2.325, 2.65};
  f.fidelity.mass_percent = {46.0 / 75.0 * 100.0, 24.0 / 75.0 * 100.0, 5.0 / 75.0 * 100.0};
  f.fidelity.radius_scale = 1.0;
  f.fidelity.dt_fraction = 0.3;
  f.fidelity.heap = "funnel pour of 0.04 kg onto a 80 mm disk";
  f.fidelity.base_diameter_mm = 80;
  f.fidelity.mass_kg = 0.04;
  return f;
}

const char* kCharging = R"(kind = "charging"
case_name = "tiny"
seed = 3
[material]
contact_from = "calibration"
calibration_file = "cal.toml"
min_radius_mm = 1.7
[furnace]
sector_deg = 10
inner_radius_mm = 80
[chute]
inclination_deg = 35
[charge]
circles = 1
mass_per_circle_kg = 0.15
[monitors]
r_min_mm = 80
[run]
dt_fraction = 0.3
settle_ke_J_per_kg = 1e-3
min_settle_s = 0.05
max_time_s = 3.0
)";

// Parse a charging config written beside its calibration file (the file path is relative to the config).
dem::scenes::ChargingConfig parse_charging(const std::string& text,
                                           const std::vector<std::string>& sets = {}) {
  const fs::path p = dir() / "case.toml";
  std::ofstream(p) << text;
  auto cfg = core::Config::load_file(p);
  for (const auto& s : sets) cfg.set(s);
  auto root = cfg.root();
  root.string("kind", "kind");
  return dem::scenes::parse_charging_config(root);
}

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parse_charging(text, sets);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ContactFile, RoundTripIsExact) {
  const auto f = quick_file();
  core::write_contact_file(dir() / "rt.toml", f);
  std::string text;
  const auto g = core::read_contact_file(dir() / "rt.toml", &text);
  EXPECT_NE(text.find("material.particle_particle.rolling_damping"), std::string::npos);
  EXPECT_EQ(g.material, "coke");
  EXPECT_EQ(g.status, "converged");
  ASSERT_EQ(g.parameters.size(), 1u);
  EXPECT_EQ(g.parameters[0].value, f.parameters[0].value);  // bit for bit
  EXPECT_EQ(g.parameters[0].uncertainty, 0.21);
  EXPECT_EQ(g.fidelity.radii_mm, f.fidelity.radii_mm);
  EXPECT_EQ(g.fidelity.mass_percent, f.fidelity.mass_percent);
  EXPECT_EQ(g.fidelity.dt_fraction, 0.3);
  EXPECT_EQ(g.find("eta_r"), &g.parameters[0]);
  EXPECT_EQ(g.find("mu_r"), nullptr);
}

TEST(ContactFile, ChargingConfigTakesTheCalibratedValues) {
  core::write_contact_file(dir() / "cal.toml", quick_file());
  const auto c = parse_charging(kCharging);
  EXPECT_EQ(c.material.contact_from, "calibration");
  EXPECT_EQ(c.material.particle_particle.eta_r, quick_file().parameters[0].value);
  // The rest stays at the seed's Table 4.
  EXPECT_EQ(c.material.particle_particle.mu_r, 0.35);
  EXPECT_EQ(c.material.particle_wall.eta_r, 0.64);
  // phi0 defaults to the calibration's target; same fidelity: no warning.
  EXPECT_EQ(c.material.phi0_deg, 34.5);
  EXPECT_TRUE(c.material.warnings.empty()) << c.material.warnings.front();
}

TEST(ContactFile, AnotherFidelityWarnsNamingBoth) {
  core::write_contact_file(dir() / "cal.toml", quick_file());
  // All five size classes (a paper case) against the calibration's three coarse ones.
  const auto c = parse_charging(kCharging, {"material.min_radius_mm=0", "run.dt_fraction=0.2"});
  ASSERT_EQ(c.material.warnings.size(), 2u);
  EXPECT_NE(c.material.warnings[0].find("0.6, 1.125, 1.7, 2.325, 2.65 mm"), std::string::npos)
      << c.material.warnings[0];
  EXPECT_NE(c.material.warnings[0].find("1.7, 2.325, 2.65 mm"), std::string::npos);
  EXPECT_NE(c.material.warnings[1].find("dt_fraction 0.2 here, dt_fraction 0.3 in the calibration"),
            std::string::npos)
      << c.material.warnings[1];
}

TEST(ContactFile, MismatchesAreRefusedNamingFileAndKey) {
  // A file of another material.
  core::write_contact_file(dir() / "ore.toml", quick_file("iron-ore"));
  std::string e = error_of(kCharging, {"material.calibration_file=\"ore.toml\""});
  EXPECT_NE(e.find("ore.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("key 'material' is \"iron-ore\""), std::string::npos) << e;
  // A parameter the file lacks.
  core::write_contact_file(dir() / "cal.toml", quick_file());
  e = error_of(kCharging,
               {"material.calibration_parameters=[\"material.particle_particle.rolling_friction\"]"});
  EXPECT_NE(e.find("cal.toml: has no parameter 'material.particle_particle.rolling_friction'"),
            std::string::npos)
      << e;
  // A coefficient given in the config and in the file.
  e = error_of(kCharging, {"material.particle_particle.rolling_damping=0.3"});
  EXPECT_NE(e.find("material.particle_particle.rolling_damping"), std::string::npos) << e;
  EXPECT_NE(e.find("given together with contact_from = \"calibration\""), std::string::npos) << e;
  // A file key that is no contact coefficient.
  auto odd = quick_file();
  odd.parameters[0].key = "base.diameter_mm";
  core::write_contact_file(dir() / "odd.toml", odd);
  e = error_of(kCharging, {"material.calibration_file=\"odd.toml\""});
  EXPECT_NE(e.find("key 'base.diameter_mm' is not a contact coefficient"), std::string::npos) << e;
  // A missing file.
  e = error_of(kCharging, {"material.calibration_file=\"none.toml\""});
  EXPECT_NE(e.find("none.toml"), std::string::npos) << e;
}

// End to end: `stockline simulate` of a charging config that references a calibration file runs with the
// file's values (read back from the result's /contact group) and records the file; a file of another
// material is refused with exit 2 before anything runs.
TEST(ContactFile, SimulateUsesTheFileAndRecordsIt) {
  core::write_contact_file(dir() / "cal.toml", quick_file());
  core::write_contact_file(dir() / "ore.toml", quick_file("iron-ore"));
  const fs::path cfg = dir() / "sim.toml";
  std::ofstream(cfg) << kCharging;
  const fs::path out = dir() / "sim.h5";
  auto r = run_stockline("simulate " + cfg.string() + " --threads 1 -q --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  core::H5Reader h(out);
  const auto pp = h.doubles("/contact/particle_particle");
  ASSERT_EQ(pp.size(), 4u);
  EXPECT_EQ(pp[3], quick_file().parameters[0].value);  // eta_r, bit for bit
  EXPECT_EQ(pp[2], 0.35);                              // mu_r: Table 4
  EXPECT_EQ(h.attr_string("/", "contact_from"), "calibration");
  EXPECT_NE(h.string("/contact/calibration_file").find("cal.toml"), std::string::npos);
  EXPECT_NE(h.string("/contact/calibration_text").find("rolling_damping"), std::string::npos);

  r = run_stockline("simulate " + cfg.string() +
                    " --threads 1 -q --set material.calibration_file=ore.toml --out " +
                    (dir() / "ore.h5").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("ore.toml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'material'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir() / "ore.h5"));
}

// The phi0 table: a case config takes mu_r and eta_r for its phi0 from the calibrated table file; a row
// that is not calibrated yet, or the built-in provisional table, gives a warning.
TEST(Phi0TableFile, CaseTakesTheCalibratedRowAndWarnsOnProvisionalOnes) {
  core::Phi0TableFile t;
  t.material = "coke";
  t.heap = "funnel pour of 0.04 kg onto a 80 mm disk";
  t.levels.push_back({28.5, "provisional", "", 0.2817, 0.32, 0, "", 0, 0, "", ""});
  t.levels.push_back({34.5, "calibrated", "material.particle_particle.rolling_damping", 0.35, 0.8125, 0.3,
                      "converged", 5, 90.5, "phi0-runs/phi0-34.5-contact.toml", ""});
  t.levels.push_back({37.5, "calibrated", "material.particle_particle.rolling_friction", 0.4375, 0.32, 0.05,
                      "converged", 9, 160, "phi0-runs/phi0-37.5-contact.toml", "eta_r out of reach"});
  core::write_phi0_table(dir() / "phi0-table.toml", t);
  const auto back = core::read_phi0_table(dir() / "phi0-table.toml");
  ASSERT_EQ(back.levels.size(), 3u);
  EXPECT_EQ(back.levels[1].eta_r, 0.8125);
  EXPECT_EQ(back.levels[2].note, "eta_r out of reach");

  const std::string base =
      "kind = \"charging\"\n[material]\ncontact_from = \"phi0_table\"\nphi0_table_file = "
      "\"phi0-table.toml\"\n";
  // A calibrated row: its values, no warning.
  auto c = parse_charging(base + "phi0_deg = 34.5\n");
  EXPECT_EQ(c.material.particle_particle.eta_r, 0.8125);
  EXPECT_EQ(c.material.particle_particle.mu_r, 0.35);
  EXPECT_TRUE(c.material.warnings.empty());
  // Between two calibrated rows: interpolated, no warning.
  c = parse_charging(base + "phi0_deg = 36\n");
  EXPECT_NEAR(c.material.particle_particle.mu_r, 0.5 * (0.35 + 0.4375), 1e-15);
  EXPECT_NEAR(c.material.particle_particle.eta_r, 0.5 * (0.8125 + 0.32), 1e-15);
  EXPECT_TRUE(c.material.warnings.empty());
  // Next to a provisional row: a warning naming it.
  c = parse_charging(base + "phi0_deg = 31.5\n");
  ASSERT_EQ(c.material.warnings.size(), 1u);
  EXPECT_NE(c.material.warnings[0].find("phi0 = 28.5 deg"), std::string::npos) << c.material.warnings[0];
  EXPECT_NE(c.material.warnings[0].find("provisional"), std::string::npos);
  // Outside the table: refused, naming the file.
  const std::string e = [&] {
    try {
      parse_charging(base + "phi0_deg = 40\n");
    } catch (const core::InputError& x) {
      return std::string(x.what());
    }
    return std::string();
  }();
  EXPECT_NE(e.find("phi0-table.toml"), std::string::npos) << e;
  // No table file: the built-in provisional table, with a warning.
  c = parse_charging("kind = \"charging\"\n[material]\ncontact_from = \"phi0_table\"\nphi0_deg = 34.5\n");
  ASSERT_EQ(c.material.warnings.size(), 1u);
  EXPECT_NE(c.material.warnings[0].find("built-in phi0 table, which is provisional"), std::string::npos);
}
