// Scenes on the engine through the CLI: the charging layout, determinism, a 2-rank sweep equal to the serial
// sweep, --case-index, bad scene input refused, and the trajectory test against the closed-form chute model.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "../cli/run_cli.hpp"
#include "stockline/core/store.hpp"

namespace fs = std::filesystem;
using stockline::core::H5Reader;

namespace {
const std::string kData = std::string(STOCKLINE_SOURCE_DIR) + "/tests/dem_scenes/data/";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("stockline_scenes_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Every dataset below `group` (recursively), except wall-clock times, compared bitwise.
void expect_same_datasets(const H5Reader& a, const H5Reader& b, const std::string& group, int& compared) {
  for (const auto& name : a.list(group)) {
    const std::string p = (group == "/" ? "" : group) + "/" + name;
    ASSERT_TRUE(b.exists(p)) << p;
    if (!a.has_attr(p, "units")) {  // a group
      expect_same_datasets(a, b, p, compared);
      continue;
    }
    if (name == "wall_time" || a.units(p) == "text") continue;
    std::vector<std::size_t> da, db;
    const auto va = a.doubles(p, &da), vb = b.doubles(p, &db);
    ASSERT_EQ(da, db) << p;
    for (std::size_t k = 0; k < va.size(); ++k)
      if (!(std::isnan(va[k]) && std::isnan(vb[k]))) {
        ASSERT_EQ(va[k], vb[k]) << p << "[" << k << "]";
      }
    ++compared;
  }
}
}  // namespace

TEST(Scenes, ChargingWritesTheLayoutAndIsDeterministic) {
  const fs::path d = scratch("charging");
  const std::string cmd = "simulate " + kData + "tiny-charging.toml --threads 1 -q --out ";
  auto r1 = run_stockline(cmd + (d / "a.h5").string());
  ASSERT_EQ(r1.code, 0) << r1.output;
  auto r2 = run_stockline(cmd + (d / "b.h5").string());
  ASSERT_EQ(r2.code, 0) << r2.output;
  H5Reader a(d / "a.h5"), b(d / "b.h5");
  EXPECT_EQ(a.attr_string("/", "kind"), "charging");
  EXPECT_EQ(a.attr_string("/", "case_name"), "tiny");
  for (const char* key : {"phi0_deg", "theta_ch_deg", "stock_line_depth_m", "throat_radius_m",
                          "bulk_density_kg_per_m3", "length_scale"})
    EXPECT_TRUE(a.has_attr("/", key)) << key;
  EXPECT_NEAR(a.attr_double("/", "theta_ch_deg"), 35.0, 1e-12);
  ASSERT_EQ(a.list("/circles").size(), 2u);
  const auto r = a.doubles("/radial_bins_r");
  for (const char* c : {"/circles/001", "/circles/002"}) {
    const std::string g(c);
    for (const char* key :
         {"stock_line_r", "stock_line_z", "mass_fraction", "phi_in", "phi_out", "packing_height",
          "mass_charged", "landing_r_lower", "landing_r_centroid", "landing_r_upper", "wall_time"})
      EXPECT_TRUE(a.exists(g + "/" + key)) << g << "/" << key;
    EXPECT_EQ(a.doubles(g + "/stock_line_z").size(), r.size());
    double sum = 0;
    for (double f : a.doubles(g + "/mass_fraction")) sum += f;
    EXPECT_NEAR(sum, 1.0, 1e-9) << g;
    // The sector receives mass_per_circle x sector / 360 = 0.15 x 10 / 360 kg; each of the circle's two
    // sources stops once its share is reached, overshooting by less than one particle (largest:
    // r = 2.65 mm x 1.5, 0.25 g).
    const double target = 0.15 * 10.0 / 360.0, m = a.scalar(g + "/mass_charged");
    EXPECT_GE(m, target - 1e-12) << g;
    EXPECT_LT(m, target + 2 * 2.5e-4) << g;
    const double lo = a.scalar(g + "/landing_r_lower"), c0 = a.scalar(g + "/landing_r_centroid"),
                 hi = a.scalar(g + "/landing_r_upper");
    EXPECT_LE(lo, c0);
    EXPECT_LE(c0, hi);
  }
  // The bed grows: the second circle's stock line lies nowhere below the first's by more than a particle.
  const auto z1 = a.doubles("/circles/001/stock_line_z"), z2 = a.doubles("/circles/002/stock_line_z");
  double added = 0;
  for (std::size_t k = 0; k < z1.size(); ++k) added += z2[k] - z1[k];
  EXPECT_GT(added, 0.0);
  int compared = 0;
  expect_same_datasets(a, b, "/", compared);
  EXPECT_GT(compared, 20);
}

// The same tiny case in a periodic sector: the stream keeps its circumferential velocity and crosses the
// sides; every circle still charges its share and the bed grows.
TEST(Scenes, ChargingInAPeriodicSector) {
  const fs::path d = scratch("charging-periodic");
  auto r = run_stockline("simulate " + kData +
                         "tiny-charging.toml --set furnace.side=periodic --threads 1 -q --out " +
                         (d / "p.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  H5Reader a(d / "p.h5");
  ASSERT_EQ(a.list("/circles").size(), 2u);
  const double target = 0.15 * 10.0 / 360.0;
  for (const char* c : {"/circles/001", "/circles/002"}) {
    const double m = a.scalar(std::string(c) + "/mass_charged");
    EXPECT_GE(m, target - 1e-12) << c;
    EXPECT_LT(m, target + 2 * 2.5e-4) << c;
  }
  const auto z1 = a.doubles("/circles/001/stock_line_z"), z2 = a.doubles("/circles/002/stock_line_z");
  double added = 0;
  for (std::size_t k = 0; k < z1.size(); ++k) added += z2[k] - z1[k];
  EXPECT_GT(added, 0.0);
}

// The root attributes by which a run that stopped when the heap reached the chute tip differs from a run of
// the same config asked for the circles it charged (everything else: bit for bit).
const std::string kStopAttributes =
    " --skip config_text --skip status_message --skip circles_requested --skip stop_reason --skip "
    "stop_circle "
    "--skip stop_heap_top_mm --skip stop_heap_r_mm --skip stop_release_z_min_mm --skip stop_release_z_max_mm "
    "--skip stop_release_r_mm --skip stop_chute_tip_z_mm ";

int h5_same(const std::string& args, const fs::path& a, const fs::path& b) {
  const std::string cmd =
      std::string(STOCKLINE_H5_SAME) + args + " " + a.string() + " " + b.string() + " > /dev/null";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// tiny-charging-full.toml: the chute tip 24.6 mm above the bed, 8 circles asked for. Before a circle the
// heap under the release region (z 16.6-32.5 mm) is checked: once it has reached the region's bottom the
// run ends with the circles charged, a complete result of those circles equal to a run asked for them, with
// the stop recorded; "stop" exits 0 with a warning, "fail" writes the same circles and exits 3.
TEST(Scenes, ChargingStopsWhenTheHeapReachesTheChuteTip) {
  const fs::path d = scratch("when-full");
  const std::string cmd = "simulate " + kData + "tiny-charging-full.toml --threads 1 -q ";
  auto r = run_stockline(cmd + "--out " + (d / "stop.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(
      r.output.find("warning: tiny-full: the heap has reached the chute's release region before circle"),
      std::string::npos)
      << r.output;
  for (const char* fix : {"furnace.pivot_above_zero_mm", "chute.inclination_deg", "charge.circles"})
    EXPECT_NE(r.output.find(fix), std::string::npos) << fix << ": " << r.output;
  EXPECT_FALSE(fs::exists(d / "stop.h5.resume"));
  int k = 0;
  {
    H5Reader a(d / "stop.h5");
    EXPECT_EQ(a.attr_string("/", "status"), "ok");
    EXPECT_EQ(a.attr_string("/", "stop_reason"), "heap_at_chute");
    EXPECT_EQ(a.attr_double("/", "circles_requested"), 8.0);
    k = static_cast<int>(a.attr_double("/", "circles_done"));
    // The heap of these circles (about 4 mm each) reaches the region's bottom at 16.6 mm within a few.
    EXPECT_GE(k, 2);
    EXPECT_LE(k, 6);
    EXPECT_EQ(a.attr_double("/", "stop_circle"), k + 1.0);
    EXPECT_EQ(a.list("/circles").size(), static_cast<std::size_t>(k));
    const double lo = a.attr_double("/", "stop_release_z_min_mm"),
                 hi = a.attr_double("/", "stop_release_z_max_mm");
    const double tip = a.attr_double("/", "stop_chute_tip_z_mm"),
                 heap = a.attr_double("/", "stop_heap_top_mm");
    EXPECT_NEAR(tip, 120.0 + 117.0 - 259.3 * std::cos(35.0 * std::numbers::pi / 180.0), 0.1);
    EXPECT_LT(lo, tip);
    EXPECT_GT(hi, tip);
    EXPECT_GE(heap, lo);
    EXPECT_LT(heap, hi + 10.0);
    EXPECT_GT(a.attr_double("/", "stop_heap_r_mm"), 80.0);
    EXPECT_NE(a.attr_string("/", "status_message").find("circle " + std::to_string(k + 1) + " of 8"),
              std::string::npos);
  }
  // The same config asked for k circles: charges them all (the check passed before each) and writes the
  // same file but for the stop's attributes and the config text, bit for bit.
  r = run_stockline(cmd + "--set charge.circles=" + std::to_string(k) + " --out " + (d / "k.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  {
    H5Reader b(d / "k.h5");
    EXPECT_FALSE(b.has_attr("/", "stop_reason"));
    EXPECT_FALSE(b.has_attr("/", "circles_requested"));
    EXPECT_EQ(b.list("/circles").size(), static_cast<std::size_t>(k));
  }
  EXPECT_EQ(h5_same(kStopAttributes, d / "stop.h5", d / "k.h5"), 0);
  EXPECT_NE(h5_same("", d / "stop.h5", d / "k.h5"), 0);  // the comparison does see the stop
  // "fail": the same circles written, status heap_at_chute, exit 3 with the message.
  r = run_stockline(cmd + "--set charge.when_full=fail --out " + (d / "fail.h5").string());
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("heap_at_chute"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("furnace.pivot_above_zero_mm"), std::string::npos) << r.output;
  {
    H5Reader f(d / "fail.h5");
    EXPECT_EQ(f.attr_string("/", "status"), "heap_at_chute");
    EXPECT_EQ(f.attr_double("/", "circles_done"), static_cast<double>(k));
  }
  EXPECT_EQ(h5_same(" --skip status --skip config_text --skip status_message", d / "fail.h5", d / "stop.h5"),
            0);
  // The readers take the short result and say what is missing where it matters.
  r = run_stockline("export " + (d / "stop.h5").string() + " -q --csv " + (d / "csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: "), std::string::npos) << r.output;
  {
    std::ifstream csv(d / "csv" / "stop_circles.csv");
    const std::string text((std::istreambuf_iterator<char>(csv)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("# short = charged " + std::to_string(k) + " of 8 circles"), std::string::npos)
        << text;
  }
  r = run_stockline("refit " + (d / "stop.h5").string() + " --skip-nonfinite -q --out " +
                    (d / "laws.toml").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("the law above that is extrapolated"), std::string::npos) << r.output;
  r = run_stockline("growth " + std::string(STOCKLINE_SOURCE_DIR) +
                    "/configs/growth/wu2024-scaled-furnace.toml -q --out " + (d / "model.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_stockline("validate " + (d / "model.h5").string() + " " + (d / "stop.h5").string() + " -q --out " +
                    (d / "v.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: reference " + (d / "stop.h5").string() + ": charged"), std::string::npos)
      << r.output;
  // The key is documented where check-config prints the resolved config.
  r = run_stockline("check-config " + kData + "tiny-charging-full.toml");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("when_full = \"stop\""), std::string::npos) << r.output;
  r = run_stockline("check-config " + kData + "tiny-charging-full.toml --set charge.when_full=later");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("when_full"), std::string::npos) << r.output;
}

// The heap grows into the release region during a circle (3 x the mass per circle, the tip 19.6 mm above
// the bed): its source finds no room, the circle is discarded and the run ends with the circle before it,
// equal to a run asked for that one circle.
TEST(Scenes, ChargingStopsDuringACircleAndDiscardsIt) {
  const fs::path d = scratch("when-full-during");
  const std::string cmd =
      "simulate " + kData +
      "tiny-charging-full.toml --threads 1 -q --set furnace.pivot_above_zero_mm=112 --set "
      "charge.mass_per_circle_kg=0.45 ";
  auto r = run_stockline(cmd + "--out " + (d / "stop.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("during circle 2 of 8"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("is discarded"), std::string::npos) << r.output;
  {
    H5Reader a(d / "stop.h5");
    EXPECT_EQ(a.attr_double("/", "circles_done"), 1.0);
    EXPECT_EQ(a.attr_double("/", "stop_circle"), 2.0);
  }
  r = run_stockline(cmd + "--set charge.circles=1 --out " + (d / "one.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(h5_same(kStopAttributes, d / "stop.h5", d / "one.h5"), 0);
}

// A sweep goes on after a case that stopped early and names it in its summary (also under --quiet); with
// "fail" the sweep exits 3, the other case still runs, and the stopped case's circles are written.
TEST(Scenes, SweepGoesOnAfterACaseThatStoppedAndNamesIt) {
  const fs::path d = scratch("sweep-full");
  auto r = run_stockline("study sweep " + kData + "tiny-sweep-full.toml --threads 1 -q --json --out " +
                         (d / "stop").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: [sweep tiny-sweep-full] case 0 (tiny-charging-full.toml): charged "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("could not be charged (the heap reached the chute's release region"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("case 1 (tiny-charging.toml): charged"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"short\""), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(d / "stop" / "tiny-charging.h5"));
  EXPECT_TRUE(fs::exists(d / "stop" / "tiny-charging-full.h5"));
  r = run_stockline("study sweep " + kData +
                    "tiny-sweep-full.toml --threads 1 -q --set charge.when_full=fail --out " +
                    (d / "fail").string());
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("case 0 (tiny-charging-full.toml): charged "), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(d / "fail" / "tiny-charging-full.h5"));
  H5Reader b(d / "fail" / "tiny-charging.h5");
  EXPECT_EQ(b.attr_string("/", "status"), "ok");
  EXPECT_EQ(b.list("/circles").size(), 2u);
}

TEST(Scenes, SweepOnTwoRanksEqualsSerialSweep) {
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not installed";
  const fs::path d = scratch("sweep");
  auto s = run_stockline("study sweep " + kData + "tiny-sweep.toml --threads 1 -q --json --out " +
                         (d / "serial").string());
  ASSERT_EQ(s.code, 0) << s.output;
  const std::string mpirun =
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -np 2 ";
  const std::string cmd = mpirun + STOCKLINE_BINARY + " study sweep " + kData +
                          "tiny-sweep.toml --threads 1 --json --out " + (d / "mpi").string() + " 2>&1";
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = pclose(p);
  ASSERT_EQ(WEXITSTATUS(rc), 0) << out;
  if (out.find("\"ranks\": 2") == std::string::npos) GTEST_SKIP() << "this build has no MPI: " << out;
  // Both ranks ran a case.
  EXPECT_NE(out.find("on rank 0"), std::string::npos) << out;
  EXPECT_NE(out.find("on rank 1"), std::string::npos) << out;
  for (const char* f : {"tiny-charging.h5", "tiny-charging-b.h5"}) {
    H5Reader a(d / "serial" / f), b(d / "mpi" / f);
    int compared = 0;
    expect_same_datasets(a, b, "/", compared);
    EXPECT_GT(compared, 20) << f;
  }
}

TEST(Scenes, SweepCaseIndexRunsOneCase) {
  const fs::path d = scratch("index");
  auto r = run_stockline("study sweep " + kData + "tiny-sweep.toml --threads 1 -q --case-index 1 --out " +
                         d.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "tiny-charging-b.h5"));
  EXPECT_FALSE(fs::exists(d / "tiny-charging.h5"));
  r = run_stockline("study sweep " + kData + "tiny-sweep.toml -q --case-index 2 --out " + d.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--case-index 2"), std::string::npos) << r.output;
}

TEST(Scenes, BadSceneInputIsRefusedWithFileAndKey) {
  const fs::path d = scratch("bad");
  struct Case {
    const char* text;
    const char* key;
    const char* what;
  };
  const Case cases[] = {
      {"kind = \"charging\"\n[chute]\nlength_mm = 400\n", "chute.length_mm", "longer than the furnace"},
      {"kind = \"trajectory\"\n[capture]\nplane_z_mm = 900\n", "capture.plane_z_mm",
       "not below the chute tip"},
      {"kind = \"trajectory\"\n[feed]\nmass_rate_kg_per_s = 0\n", "feed.mass_rate_kg_per_s", "> 0"},
      {"kind = \"charging\"\n[furnace]\nsector_deg = 0\n", "furnace.sector_deg", "(0.0, 360.0]"},
      {"kind = \"charging\"\n[furnace]\nsector_deg = 361\n", "furnace.sector_deg", "(0.0, 360.0]"},
      {"kind = \"charging\"\n[monitors]\nr_max_mm = 400\n", "monitors.r_max_mm", "outside the bed"},
      {"kind = \"repose\"\n[pour]\nmass_rate_kg_per_s = 0\n", "pour.mass_rate_kg_per_s", "> 0"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const fs::path f = d / ("bad" + std::to_string(i++) + ".toml");
    std::ofstream(f) << c.text;
    for (const char* sub : {"check-config ", "simulate "}) {
      auto r = run_stockline(std::string(sub) + f.string() + " --out " + (d / "x.h5").string());
      EXPECT_EQ(r.code, 2) << c.text << r.output;
      EXPECT_NE(r.output.find(f.string()), std::string::npos) << r.output;
      EXPECT_NE(r.output.find(c.key), std::string::npos) << r.output;
      EXPECT_NE(r.output.find(c.what), std::string::npos) << r.output;
    }
  }
  EXPECT_FALSE(fs::exists(d / "x.h5"));
}

// The [run] overlap limit reaches the engine: at 0.01 the tiny charging run fails as diverged (exit 3),
// naming the contact (a particle on the bed floor); at the default it runs.
TEST(Scenes, OverlapLimitReachesTheEngine) {
  const fs::path d = scratch("overlap");
  auto r = run_stockline("simulate " + kData + "tiny-charging.toml --threads 1 -q --out " +
                         (d / "c.h5").string() + " --set run.max_overlap_ratio=0.01");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("above the limit 0.01"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("and wall 'bed floor'"), std::string::npos) << r.output;
}

// The source at the chute tip releases the stream with the closed-form exit velocity; the DEM stream's
// landing maximum on the capture plane must sit at the closed-form free-fall landing radius within 2 %
// (the stream's release region and speed spread widen it, but do not shift it).
TEST(Scenes, TrajectorySourceLandsAtTheChuteModelRadius) {
  const fs::path d = scratch("trajectory");
  auto r = run_stockline("simulate " + kData + "tiny-trajectory.toml --threads 1 -q --json --out " +
                         (d / "t.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  H5Reader h(d / "t.h5");
  EXPECT_EQ(h.attr_string("/", "kind"), "trajectory");
  const double model = h.scalar("/model/landing_r_centroid");
  const double dem = h.scalar("/landing_r_centroid");
  EXPECT_NEAR(dem, model, 0.02 * model);
  EXPECT_LT(h.scalar("/landing_r_lower"), dem);
  EXPECT_GT(h.scalar("/landing_r_upper"), dem);
  EXPECT_GT(h.scalar("/captured_mass"), 0.9 * 0.004);
}

// The stream recorded at the tip by a trajectory test, replayed by a charging source: the recorded radial
// velocity is the closed-form one (source mode releases it, within its jitter), and a charging run fed
// with the recorded stream lands its first circle where the closed-form source does.
TEST(Scenes, RecordedStreamIsReplayedByTheChargingSource) {
  const fs::path d = scratch("recorded");
  // The chute of tiny-charging (35 deg), so that the recorded velocities belong to the same chute.
  auto r = run_stockline("simulate " + kData +
                         "tiny-trajectory.toml --set chute.inclination_deg=35 --threads 1 -q --out " +
                         (d / "t.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  H5Reader h(d / "t.h5");
  const auto ur = h.doubles("/stream/u_r"), vz = h.doubles("/stream/v_z");
  ASSERT_GT(ur.size(), 20u);
  EXPECT_EQ(h.units("/stream/u_r"), "m/s");
  double mean = 0;
  for (double u : ur) mean += u / static_cast<double>(ur.size());
  const double v_c = h.scalar("/model/v_c");
  const double theta = 35.0 * std::acos(-1.0) / 180.0;
  // Jitter: uniform, rms 5 % of v_c per axis; 3 standard errors of the mean.
  EXPECT_NEAR(mean, v_c * std::sin(theta),
              3.0 * 0.05 * v_c / std::sqrt(static_cast<double>(ur.size())) + 1e-3);
  for (double v : vz) EXPECT_LT(v, 0.0);  // falling
  const std::string base =
      "simulate " + kData + "tiny-charging.toml --set charge.circles=1 --threads 1 -q --out ";
  auto a = run_stockline(base + (d / "model.h5").string());
  ASSERT_EQ(a.code, 0) << a.output;
  auto b = run_stockline(base + (d / "rec.h5").string() +
                         " --set feed.exit_velocity=\"recorded\" --set feed.recorded_stream=\"" +
                         (d / "t.h5").string() + "\"");
  ASSERT_EQ(b.code, 0) << b.output;
  // The mass-weighted mean radius of the circle's material. (Not the centroid, the maximum of the radial
  // distribution: with ~25 particles in this tiny circle the histogram has ties between bins 30 mm apart.)
  auto mean_radius = [](const fs::path& f) {
    H5Reader h(f);
    const auto m = h.doubles("/circles/001/mass_fraction"), r = h.doubles("/radial_bins_r");
    double s = 0, w = 0;
    for (std::size_t k = 0; k < m.size(); ++k) s += m[k] * r[k], w += m[k];
    return s / w;
  };
  const double ca = mean_radius(d / "model.h5"), cb = mean_radius(d / "rec.h5");
  EXPECT_NEAR(
      cb, ca,
      0.03 *
          ca);  // a 40 deg chute lands ~18 % farther out (docs/scenes.md: 185 mm at 35 deg, 253 mm at 45 deg)
  // Refused: recorded without a file, and a file that is not a trajectory result.
  auto c = run_stockline(base + (d / "x.h5").string() + " --set feed.exit_velocity=\"recorded\"");
  EXPECT_EQ(c.code, 2);
  EXPECT_NE(c.output.find("feed.recorded_stream"), std::string::npos) << c.output;
  auto e = run_stockline(base + (d / "y.h5").string() +
                         " --set feed.exit_velocity=\"recorded\" --set feed.recorded_stream=\"" +
                         (d / "model.h5").string() + "\"");
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.output.find("not a trajectory-test result"), std::string::npos) << e.output;
}

// The lifted-cylinder pour (configs/scenes/repose-coke-cylinder-quick.toml with 20 g): the cylinder is
// filled, lifted and removed, and the material slumps into a heap wider than the cylinder, resting on the
// base, with a coke-like angle (40 g, 5 seeds: docs/scenes.md).
TEST(Scenes, LiftedCylinderPourSlumpsIntoAHeap) {
  const fs::path d = scratch("cylinder");
  auto r = run_stockline(
      "simulate " + std::string(STOCKLINE_SOURCE_DIR) +
      "/configs/scenes/repose-coke-cylinder-quick.toml --set pour.mass_kg=0.02 --threads 1 -q --out " +
      (d / "c.h5").string());
  ASSERT_EQ(r.code, 0) << r.output;
  H5Reader h(d / "c.h5");
  EXPECT_EQ(h.attr_string("/", "status"), "ok");
  // The column has slumped: the free surface holds material well outside the cylinder's 25 mm radius (a
  // cylinder left in place keeps every particle within it).
  const auto sr = h.doubles("/surface/r"), sz = h.doubles("/surface/z");
  double r_out = 0;
  for (std::size_t k = 0; k < sr.size(); ++k)
    if (std::isfinite(sz[k]) && sz[k] > 0) r_out = std::max(r_out, sr[k]);
  EXPECT_GT(r_out, 0.030);
  EXPECT_GT(h.scalar("/mass_on_base"), 0.8 * 0.02);
  const double a = h.scalar("/angle");
  EXPECT_GT(a, 15.0);
  EXPECT_LT(a, 40.0);
}
