// A real calibration of the coke-coke rolling damping on the DEM repose test.
//  - SmallHeap (default run, label physics): configs/calibration/repose-small.toml, a few evaluations.
//  - SeedCoke (label slow): configs/calibration/repose-coke.toml, the seed's coke on a 120 mm heap.
// What is checked: the scan's verdict follows from the recorded replicate angles (recomputed here), every
// evaluation used the common seeds except the re-check, the outcome is consistent (identifiable -> a
// calibrated value with a finite uncertainty, within the bounds; not identifiable -> stopped, another
// parameter named), and a rerun of the same command runs nothing and gives the same answer.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "run_cli.hpp"
#include "stockline/calibrate/history.hpp"

namespace fs = std::filesystem;
using namespace stockline::calibrate;

namespace {
nlohmann::json parse_json(const std::string& out) {
  const auto a = out.find('{');
  const auto b = out.rfind('}');
  if (a == std::string::npos || b == std::string::npos) return {};
  return nlohmann::json::parse(out.substr(a, b - a + 1), nullptr, false);
}

void calibrate_and_check(const std::string& config, const std::string& extra) {
  const fs::path d = fs::temp_directory_path() / ("stockline_calib_dem_" + std::to_string(::getpid()));
  fs::create_directories(d);
  const fs::path h = d / (fs::path(config).stem().string() + ".h5");
  fs::remove(h);
  const std::string cmd = "calibrate --json --threads 2 " +
                          (fs::path(STOCKLINE_SOURCE_DIR) / config).string() + " --out " + h.string() + " " +
                          extra;
  auto r = run_stockline(cmd);
  const auto j = parse_json(r.output);
  ASSERT_TRUE(j.is_object()) << r.output;
  std::cerr << r.output << "\n";
  const std::string status = j["status"];
  ASSERT_NE(status, "failed") << r.output;
  const bool stopped = status == "not_identifiable" || status == "out_of_reach";
  EXPECT_EQ(r.code, stopped ? 2 : 0) << r.output;

  // The scan verdict, recomputed from the history's replicate angles.
  const History hist = History::load(h);
  ASSERT_FALSE(hist.evaluations().empty());
  const auto& first = hist.evaluations().front();
  for (const auto& e : hist.evaluations()) {
    EXPECT_EQ(e.seeds.size(), e.angle_deg.size());
    if (e.phase != kPhaseRecheck) {
      EXPECT_EQ(e.seeds, first.seeds);
    }
  }
  const auto& scan0 = j["scan"][0];
  ASSERT_EQ(scan0["name"], "material.particle_particle.rolling_damping");
  EXPECT_EQ(scan0["alias"], "eta_r");
  double amin = 1e9, amax = -1e9, se_max = 0.0;
  int n_ok = 0;
  for (const auto& e : hist.evaluations()) {
    if (e.phase != kPhaseScan || !e.ok()) continue;
    ++n_ok;
    amin = std::min(amin, e.mean_deg()), amax = std::max(amax, e.mean_deg()),
    se_max = std::max(se_max, e.stderr_deg());
  }
  ASSERT_GE(n_ok, 2) << r.output;
  EXPECT_NEAR(scan0["effect_deg"].get<double>(), amax - amin, 1e-9);
  EXPECT_NEAR(scan0["noise_deg"].get<double>(), se_max, 1e-9);
  EXPECT_EQ(scan0["identifiable"].get<bool>(), amax - amin >= 2.0 * se_max && amax > amin);

  if (stopped) {
    for (const auto& e : hist.evaluations()) EXPECT_NE(e.phase, kPhaseOptimise);
    EXPECT_NE(j["message"].get<std::string>().find(status == "out_of_reach" ? "out of its reach"
                                                                            : "not identifiable"),
              std::string::npos);
    if (status ==
        "out_of_reach") {  // recomputed: the scanned angles all miss the target by more than the floor
      double miss = 1e9;
      for (const auto& e : hist.evaluations())
        if (e.phase == kPhaseScan && e.ok())
          miss = std::min(miss, std::abs(e.mean_deg() - j["target_angle_deg"].get<double>()));
      EXPECT_GT(miss, j["noise_floor_deg"].get<double>()) << r.output;
    }
  } else {
    const auto& p = j["parameters"][0];
    EXPECT_GE(p["value"].get<double>(), p["lower"].get<double>());
    EXPECT_LE(p["value"].get<double>(), p["upper"].get<double>());
    ASSERT_TRUE(p["uncertainty"].is_number()) << r.output;
    EXPECT_GT(p["uncertainty"].get<double>(), 0.0);
    EXPECT_TRUE(j.contains("recheck")) << r.output;
  }

  // The same command again: everything is answered from the history.
  auto r2 = run_stockline(cmd);
  const auto j2 = parse_json(r2.output);
  ASSERT_TRUE(j2.is_object()) << r2.output;
  EXPECT_EQ(j2["evaluations"]["run_now"].get<int>(), 0) << r2.output;
  EXPECT_EQ(j2["evaluations"]["total"], j["evaluations"]["total"]);
  EXPECT_EQ(j2["status"], j["status"]);
  if (j.contains("parameters")) {
    EXPECT_EQ(j2["parameters"][0]["value"], j["parameters"][0]["value"]);
  }
  fs::remove_all(d);
}
}  // namespace

#ifdef STOCKLINE_CALIBRATE_SLOW
// Label slow: the seed's coke on a 120 mm heap (about an hour on 2 cores).
TEST(ReposeCalibration, SeedCoke120mmHeap) {
  calibrate_and_check("configs/calibration/repose-coke.toml", "");
}
#else
TEST(ReposeCalibration, SmallHeap) { calibrate_and_check("configs/calibration/repose-small.toml", ""); }
#endif
