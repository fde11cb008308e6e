// `stockline growth` and `stockline validate` end to end: the shipped scaled-furnace config, CSV export, a
// synthetic DEM `charging` file following the layout contract (docs/hdf5-layout.md), Er against it, figures.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "../cli/run_cli.hpp"
#include "stockline/core/charging_result.hpp"
#include "stockline/core/store.hpp"
#include "stockline/growth/growth_config.hpp"
#include "stockline/growth/growth_model.hpp"
#include "test_helpers.hpp"

namespace fs = std::filesystem;
using stockline::core::H5Reader;
using stockline::core::H5Writer;

namespace {

const fs::path kShipped = fs::path(STOCKLINE_SOURCE_DIR) / "configs/growth/wu2024-scaled-furnace.toml";

nlohmann::json last_json(const std::string& out) {
  const auto b = out.find('{');
  const auto e = out.rfind('}');
  if (b == std::string::npos || e == std::string::npos) return {};
  return nlohmann::json::parse(out.substr(b, e - b + 1));
}

// A DEM charging file whose stock lines are the model's own self-adaption lines raised by `offset` (m), on
// the model's nodes, with Gaussian radial mass fractions around `centre`; a 90 deg sector (as the DEM scene
// runs it), so its mass per circle is a quarter of the model's.
void write_synthetic_charging(const fs::path& file, const fs::path& model, double offset, double centre) {
  H5Reader m(model);
  H5Writer w(file);
  w.attr("/", "kind", std::string("charging"));
  w.attr("/", "phi0_deg", 34.5);
  w.attr("/", "theta_ch_deg", 35.0);
  w.attr("/", "stock_line_depth_m", 1.8);
  w.attr("/", "throat_radius_m", 0.2765);
  w.attr("/", "bulk_density_kg_per_m3", 600.0);
  w.attr("/", "length_scale", 15.0);
  w.attr("/", "case_name", std::string("synthetic"));
  w.attr("/", "sector_deg", 90.0);
  w.write("/initial/stock_line_r", m.doubles("/initial/stock_line_r"), "m");
  w.write("/initial/stock_line_z", m.doubles("/initial/stock_line_z"), "m");
  std::vector<double> bins;
  for (int i = 0; i < 64; ++i) bins.push_back((i + 0.5) * 0.2765 / 64);
  w.write("/radial_bins_r", bins, "m");
  for (const auto& c : m.list("/models/self-adaption/circles")) {
    const std::string b = "/models/self-adaption/circles/" + c + "/";
    auto z = m.doubles(b + "stock_line_z");
    for (double& x : z) x += offset;
    w.write("/circles/" + c + "/stock_line_r", m.doubles(b + "stock_line_r"), "m");
    w.write("/circles/" + c + "/stock_line_z", z, "m");
    std::vector<double> f;
    double s = 0.0;
    for (double r : bins) f.push_back(std::exp(-0.5 * std::pow((r - centre) / 0.015, 2))), s += f.back();
    for (double& x : f) x /= s;
    w.write("/circles/" + c + "/mass_fraction", f, "1");
    w.write_scalar("/circles/" + c + "/mass_charged", 0.25 * m.scalar(b + "mass_charged"), "kg");
  }
  w.commit();
}

}  // namespace

TEST(GrowthCli, ShippedScaledFurnaceCaseRunsWithCsvAndJson) {
  const fs::path d = growth_test::temp_dir("cli");
  auto r = run_stockline("growth " + kShipped.string() + " --out " + (d / "model.h5").string() + " --csv " +
                         (d / "csv").string() + " --json --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = last_json(r.output);
  EXPECT_EQ(j["circles"], 15);
  for (const char* m : {"self-adaption", "one-line", "two-line"}) {
    ASSERT_TRUE(j["models"].contains(m)) << m;
    EXPECT_LT(j["models"][m]["max_rel_volume_error"].get<double>(), 1e-3) << m;
  }
  H5Reader h(d / "model.h5");
  EXPECT_EQ(h.attr_string("/", "kind"), "growth");
  EXPECT_EQ(h.list("/models/self-adaption/circles").size(), 15u);
  EXPECT_EQ(h.units("/models/self-adaption/circles/015/phi_in"), "deg");
  EXPECT_NE(h.attr_string("/", "config_text").find("wu2024-scaled-furnace"), std::string::npos);
  std::ifstream csv(d / "csv" / "self-adaption_stock_lines.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 16) << header;  // r, initial, 15 circles
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 500);
  fs::remove_all(d);
}

TEST(GrowthCli, ValidateOnASyntheticChargingFileGivesTheHandComputedEr) {
  const fs::path d = growth_test::temp_dir("val");
  ASSERT_EQ(run_stockline("growth " + kShipped.string() + " --out " + (d / "model.h5").string() + " -q").code,
            0);
  const double c = 0.004;  // the DEM lines are the self-adaption lines raised by 4 mm
  write_synthetic_charging(d / "dem.h5", d / "model.h5", c, 0.23);
  auto r = run_stockline("validate " + (d / "model.h5").string() + " " + (d / "dem.h5").string() + " --out " +
                         (d / "validation.h5").string() + " --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = last_json(r.output);
  // Eq. 14-18 for a constant gap c over [0, R] on the same nodes: V_n = pi c R^2 (midpoint rule exact), V = m
  // / rho with m the sector's mass scaled to the full ring (x 360 / 90).
  const double R = 0.2765, V = 0.25 / 600.0;
  const double hand = std::numbers::pi * c * R * R / V;
  ASSERT_EQ(j["er"]["self-adaption"].size(), 15u);
  for (const auto& e : j["er"]["self-adaption"]) EXPECT_NEAR(e.get<double>(), hand, 1e-9 * hand);
  // The baselines differ from the DEM by more than the constant gap somewhere.
  EXPECT_GT(j["mean_er"]["one-line"].get<double>(), 0.0);
  H5Reader v(d / "validation.h5");
  EXPECT_EQ(v.attr_string("/", "kind"), "validation");
  EXPECT_EQ(v.attr_string("/", "volume_source"), "dem");
  EXPECT_FALSE(v.exists("/warnings"));  // the scaled sector masses equal the model's
  EXPECT_EQ(v.doubles("/er/two-line").size(), 15u);
  // The table on stdout (without --json).
  r = run_stockline("validate " + (d / "model.h5").string() + " " + (d / "dem.h5").string() + " --out " +
                    (d / "v2.h5").string());
  EXPECT_NE(r.output.find("self-adaption"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mean"), std::string::npos) << r.output;
  // Figures from both files.
  r = run_stockline("plot " + (d / "validation.h5").string() + " " + (d / "model.h5").string() + " --out " +
                    (d / "fig").string());
  ASSERT_EQ(r.code, 0) << r.output;
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(d / "fig")) pngs += e.path().extension() == ".png";
  EXPECT_GE(pngs, 4);
  // Swapped arguments are refused with a clear message.
  r = run_stockline("validate " + (d / "dem.h5").string() + " " + (d / "model.h5").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("expected a `growth` result"), std::string::npos) << r.output;
  // The same charging file drives the DEM edges of the growth model.
  r = run_stockline("growth " + kShipped.string() +
                    " --set trajectory.edges=\\\"dem\\\" --set trajectory.dem_file=\\\"" +
                    (d / "dem.h5").string() + "\\\" --out " + (d / "dem_edges.h5").string() + " -q --json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NEAR(last_json(r.output)["models"]["self-adaption"]["landing_r_centroid_m"][0].get<double>(), 0.23,
              1e-4);
  // The program taken from the DEM file: one circle per DEM circle at its chute angle, the 90 deg sector's
  // masses scaled by 4 to the full ring.
  std::string cfg = growth_test::growth_config("from_dem = true\n");
  cfg.replace(cfg.find("[trajectory]\n"), 13, "[trajectory]\ndem_file = \"dem.h5\"\n");
  growth_test::write_file(d / "from_dem.toml", cfg);
  r = run_stockline("growth " + (d / "from_dem.toml").string() + " --out " + (d / "from_dem.h5").string() +
                    " -q");
  ASSERT_EQ(r.code, 0) << r.output;
  H5Reader fd(d / "from_dem.h5");
  const auto masses = fd.doubles("/program/mass_charged");
  ASSERT_EQ(masses.size(), 15u);
  EXPECT_NEAR(masses[4], 0.25, 1e-12);
  EXPECT_EQ(fd.doubles("/program/chute_angle")[0], 35.0);
  fs::remove_all(d);
}

TEST(GrowthCli, BadInputExitsTwoNamingTheKey) {
  auto r = run_stockline("growth " + kShipped.string() + " --set charging.rings[0].mass_per_circle_kg=-1 -q");
  // --set cannot address array elements; either way the run is refused with exit 2 and a key named.
  EXPECT_EQ(r.code, 2) << r.output;
  r = run_stockline("growth " + kShipped.string() + " --set angles.coefficients=\\\"tables\\\" -q");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("angles.coefficients"), std::string::npos) << r.output;
  r = run_stockline("check-config " + kShipped.string() + " --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
}

namespace {

// A growth config in the geometry of the DEM charging scene's defaults (configs/demo/growth.toml) that takes
// its program, edges and bulk density from `dem`, with the published NA-3 law.
std::string chain_config(const fs::path& dem) {
  return "kind = \"growth\"\nname = \"chain\"\n[furnace]\nthroat_radius_mm = 276.5\npivot_height_mm = 150.0\n"
         "stock_line_depth_mm = 120.0\n[material]\nbulk_density_from_dem = true\nphi0_deg = 34.5\n"
         "[chute]\nlength_mm = 259.3\nspeed_rpm = 8.0\nfriction = 0.5\nentry_speed_m_per_s = 1.0\n"
         "normal_load = \"floor\"\n[trajectory]\ndem_file = \"" +
         dem.string() +
         "\"\n[stock_line]\nnodes = 500\nlanding_outside = \"clip\"\n[charging]\nfrom_dem = true\n"
         "[angles]\ncoefficients = \"case\"\ncase = \"NA-3\"\n" +
         growth_test::published_inline_law();
}

}  // namespace

// The model's set volume is the DEM's charged volume at the DEM's bulk density
// (material.bulk_density_from_dem with the program from the DEM), so V of Eq. 18 is the same on both sides.
TEST(GrowthCli, SetVolumeIsTheDemChargedVolumeAtTheDemDensity) {
  const fs::path d = growth_test::temp_dir("density");
  ASSERT_EQ(run_stockline("growth " + kShipped.string() + " --out " + (d / "model.h5").string() + " -q").code,
            0);
  write_synthetic_charging(d / "dem.h5", d / "model.h5", 0.0, 0.2);
  {  // give it a density other than the shipped config's 600
    stockline::core::ChargingResultFile f = stockline::core::read_charging(d / "dem.h5");
    f.bulk_density_kg_per_m3 = 523.0;
    f.circles.resize(6);  // the chain geometry's chute tip is only 270 mm above the bed
    H5Writer w(d / "dem523.h5");
    stockline::core::write_charging(w, f);
    w.commit();
  }
  growth_test::write_file(d / "chain.toml", chain_config(d / "dem523.h5"));
  auto r = run_stockline("growth " + (d / "chain.toml").string() + " --out " + (d / "chain.h5").string() +
                         " -q --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto f = stockline::core::read_charging(d / "dem523.h5");
  H5Reader g(d / "chain.h5");
  EXPECT_DOUBLE_EQ(g.attr_double("/", "bulk_density_kg_per_m3"), 523.0);
  const auto vset = g.doubles("/program/set_volume");
  ASSERT_EQ(vset.size(), f.circles.size());
  for (std::size_t k = 0; k < vset.size(); ++k)
    EXPECT_NEAR(vset[k], *f.circles[k].mass_charged_kg * 4.0 / 523.0, 1e-15 * vset[k]) << k;
  // A fixed density beside bulk_density_from_dem is refused, naming the key.
  r = run_stockline("growth " + (d / "chain.toml").string() +
                    " --set material.bulk_density_kg_per_m3=500 -q");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("bulk_density_from_dem"), std::string::npos) << r.output;
  fs::remove_all(d);
}

// trajectory.dem_edge_files: the edges come from the mean radial mass fraction of dem_file and the further
// runs, circle by circle (two Gaussian landings 10 mm apart: the mean's centroid lies between them).
TEST(GrowthCli, DemEdgeFilesTakeTheEdgesFromTheMeanMassFraction) {
  const fs::path d = growth_test::temp_dir("edgefiles");
  ASSERT_EQ(run_stockline("growth " + kShipped.string() + " --out " + (d / "model.h5").string() + " -q").code,
            0);
  write_synthetic_charging(d / "a.h5", d / "model.h5", 0.0, 0.200);
  write_synthetic_charging(d / "b.h5", d / "model.h5", 0.0, 0.210);
  std::string cfg = chain_config(d / "a.h5");
  const std::string key = "[trajectory]\n";
  growth_test::write_file(d / "one.toml", cfg);
  cfg.insert(cfg.find(key) + key.size(), "dem_edge_files = [\"b.h5\"]\n");
  growth_test::write_file(d / "two.toml", cfg);
  using namespace stockline;
  const growth::GrowthConfig one = growth::growth_config_from_file(d / "one.toml", {});
  const growth::GrowthConfig two = growth::growth_config_from_file(d / "two.toml", {});
  const auto a = core::read_charging(d / "a.h5"), b = core::read_charging(d / "b.h5");
  ASSERT_EQ(two.setup.dem_landing.size(), a.circles.size());
  for (std::size_t k = 0; k < a.circles.size(); ++k) {
    std::vector<double> mean(a.circles[k].mass_fraction.size());
    for (std::size_t i = 0; i < mean.size(); ++i)
      mean[i] = 0.5 * (a.circles[k].mass_fraction[i] + b.circles[k].mass_fraction[i]);
    const auto want = growth::landing_from_mass_fraction(a.radial_bins_r, mean, 0.03);
    EXPECT_DOUBLE_EQ(two.setup.dem_landing[k].lower, want.lower) << k;
    EXPECT_DOUBLE_EQ(two.setup.dem_landing[k].centroid, want.centroid) << k;
    EXPECT_DOUBLE_EQ(two.setup.dem_landing[k].upper, want.upper) << k;
    // The mean's centroid lies between the two runs' (200 and 210 mm), a's alone at 200 mm.
    EXPECT_NEAR(one.setup.dem_landing[k].centroid, 0.200, 1e-3) << k;
    EXPECT_NEAR(two.setup.dem_landing[k].centroid, 0.205, 1.5e-3) << k;
  }
  // dem_edge_average = "edges": the mean of the two runs' own edges instead.
  cfg.insert(cfg.find(key) + key.size(), "dem_edge_average = \"edges\"\n");
  growth_test::write_file(d / "mean-of-edges.toml", cfg);
  const growth::GrowthConfig moe = growth::growth_config_from_file(d / "mean-of-edges.toml", {});
  for (std::size_t k = 0; k < a.circles.size(); ++k) {
    const auto la = growth::landing_from_mass_fraction(a.radial_bins_r, a.circles[k].mass_fraction, 0.03);
    const auto lb = growth::landing_from_mass_fraction(b.radial_bins_r, b.circles[k].mass_fraction, 0.03);
    EXPECT_NEAR(moe.setup.dem_landing[k].lower, 0.5 * (la.lower + lb.lower), 1e-15) << k;
    EXPECT_NEAR(moe.setup.dem_landing[k].centroid, 0.5 * (la.centroid + lb.centroid), 1e-15) << k;
    EXPECT_NEAR(moe.setup.dem_landing[k].upper, 0.5 * (la.upper + lb.upper), 1e-15) << k;
    // Two equal shapes 10 mm apart: the mean fraction is wider than either, so its edges are further apart.
    EXPECT_GT(two.setup.dem_landing[k].upper - two.setup.dem_landing[k].lower,
              moe.setup.dem_landing[k].upper - moe.setup.dem_landing[k].lower)
        << k;
  }
  // Program, density and initial line stay dem_file's.
  EXPECT_EQ(two.setup.program.size(), one.setup.program.size());
  EXPECT_EQ(two.setup.bulk_density, one.setup.bulk_density);
  // A run with fewer circles is refused, naming the file and the key.
  {
    core::ChargingResultFile f = core::read_charging(d / "b.h5");
    f.circles.resize(3);
    H5Writer w(d / "short.h5");
    core::write_charging(w, f);
    w.commit();
  }
  std::string bad = chain_config(d / "a.h5");
  bad.insert(bad.find(key) + key.size(), "dem_edge_files = [\"short.h5\"]\n");
  growth_test::write_file(d / "bad.toml", bad);
  try {
    growth::growth_config_from_file(d / "bad.toml", {});
    ADD_FAILURE() << "a shorter run was accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("short.h5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("dem_edge_files"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

// A short demo-like chain: a tiny DEM charging run (seconds), the growth model on its program, edges and
// density, then validate with a replica run of another seed: every reading is reported, the floor is known,
// and the self-adaption model grown one step on the DEM's previous line beats doing nothing.
TEST(GrowthCli, DemoLikeChainOneStepSelfAdaptionBeatsDoNothing) {
  const fs::path d = growth_test::temp_dir("chain");
  const fs::path tiny = fs::path(STOCKLINE_SOURCE_DIR) / "tests/dem_scenes/data/tiny-charging.toml";
  for (const char* seed : {"3", "5"}) {
    auto r = run_stockline("simulate " + tiny.string() + " --seed " + seed +
                           " --set charge.circles=4 --threads 1 -q --out " +
                           (d / (std::string("s") + seed + ".h5")).string());
    ASSERT_EQ(r.code, 0) << r.output;
  }
  growth_test::write_file(d / "chain.toml", chain_config(d / "s3.h5"));
  // The laws held below 0.3 m at the law scale (20 mm in the model, a few of the tiny case's particle
  // layers): without the hold the first circles' angles fall towards phi(0) = 0 and their heaps spread to the
  // wall.
  auto r = run_stockline("growth " + (d / "chain.toml").string() +
                         " --set angles.min_law_height_m=0.3 --out " + (d / "model.h5").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_stockline("validate " + (d / "model.h5").string() + " " + (d / "s3.h5").string() + " --replica " +
                    (d / "s5.h5").string() + " --out " + (d / "v.h5").string() + " --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = last_json(r.output);
  EXPECT_TRUE(j["floor_known"].get<bool>());
  ASSERT_TRUE(j["mean_er_circle"].contains("self-adaption 1step")) << r.output;
  for (const char* reading : {"mean_er_circle", "mean_er_cumulative"})
    for (const char* col :
         {"floor", "floor-1step", "do-nothing", "self-adaption free", "one-line 1step", "two-line free"})
      EXPECT_TRUE(j[reading].contains(col)) << reading << " " << col;
  EXPECT_LT(j["mean_er_circle"]["self-adaption 1step"].get<double>(),
            j["mean_er_circle"]["do-nothing"].get<double>())
      << r.output;
  H5Reader v(d / "v.h5");
  EXPECT_EQ(v.doubles("/per_model/self-adaption/one_step/er").size(), 4u);
  EXPECT_EQ(v.doubles("/floor/free_run/er_cumulative").size(), 4u);
  // Both runs as the reference ensemble, its floor estimated from its own spread (one split: s3 against
  // s5, scaled by sqrt(1/2)): the replica floor of s3 against s5 times sqrt(1/2).
  r = run_stockline("validate " + (d / "model.h5").string() + " " + (d / "s3.h5").string() + " " +
                    (d / "s5.h5").string() + " --split-floor --mode free --out " + (d / "v2.h5").string() +
                    " --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j2 = last_json(r.output);
  EXPECT_FALSE(j2["floor_known"].get<bool>());
  EXPECT_TRUE(j2["split_floor"].get<bool>());
  EXPECT_EQ(j2["split_floor_splits"].get<int>(), 1);
  {
    H5Reader v2(d / "v2.h5");
    const auto split = v2.doubles("/split_floor/free_run/enclosed_volume");
    const auto pair = v.doubles("/floor/free_run/enclosed_volume");
    ASSERT_EQ(split.size(), pair.size());
    for (std::size_t k = 0; k < split.size(); ++k)
      EXPECT_NEAR(split[k], std::sqrt(0.5) * pair[k], 1e-12 * pair[k] + 1e-18) << k;
  }
  // A single DEM file: no floor known, said plainly.
  r = run_stockline("validate " + (d / "model.h5").string() + " " + (d / "s3.h5").string() +
                    " --mode free --out " + (d / "v1.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("no floor is known"), std::string::npos) << r.output;
  fs::remove_all(d);
}
