// `stockline design` end to end: recovery of the shipped known four-ring program, the written program and
// growth config reproduce the prediction, a rerun resumes from the history, figures, check-config, and bad
// input (an unreachable target, bounds that exclude every feasible program, a target outside the throat)
// refused with a clear message and exit 2.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../cli/run_cli.hpp"
#include "design_test_util.hpp"
#include "stockline/growth/results_io.hpp"
#include "stockline/growth/volume_error.hpp"

using namespace design_test;
using stockline::core::H5Reader;

namespace {

const fs::path kConfigs = fs::path(STOCKLINE_SOURCE_DIR) / "configs/design";

nlohmann::json last_json(const std::string& out) {
  const auto b = out.find("\n{");
  const auto e = out.rfind('}');
  if (e == std::string::npos) return {};
  const std::size_t s = b == std::string::npos ? out.find('{') : b + 1;
  return nlohmann::json::parse(out.substr(s, e - s + 1));
}

const fs::path& dir() {
  static const fs::path d = temp_dir("cli");
  return d;
}

// The known program's growth result, made by the CLI from the shipped config.
const fs::path& known() {
  static const fs::path f = [] {
    const fs::path p = dir() / "known-4-rings.h5";
    const auto r =
        run_stockline("growth " + (kConfigs / "known-4-rings.toml").string() + " -q --out " + p.string());
    EXPECT_EQ(r.code, 0) << r.output;
    return p;
  }();
  return f;
}

std::string design_cmd(const std::string& out, const std::string& sets = "") {
  return "design " + (kConfigs / "recover-4-rings.toml").string() + " -q --json --out " + out +
         " --set 'target.source=\"growth\"' --set 'target.file=\"" + known().string() + "\"' " + sets;
}

}  // namespace

TEST(DesignCli, RecoversTheKnownProgramAndItsGrowthConfigReproducesThePrediction) {
  const std::string out = (dir() / "recover.h5").string();
  fs::remove(out);
  const auto r = run_stockline(design_cmd(out));
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = last_json(r.output);
  EXPECT_EQ(j["status"], "converged") << r.output;
  EXPECT_LT(j["error"].get<double>(), 0.01);
  ASSERT_EQ(j["program"].size(), 4u);
  for (std::size_t k = 1; k < 4; ++k)
    EXPECT_GE(j["program"][k - 1]["chute_angle_deg"].get<double>() -
                  j["program"][k]["chute_angle_deg"].get<double>(),
              1.0 - 1e-9);
  EXPECT_TRUE(j["identifiability"].contains("unique"));
  EXPECT_NE(r.output.find("identifiable"), std::string::npos) << r.output;

  // The growth config written beside it charges the program; its line is within 1 % of the target.
  const std::string gcfg = j["growth_config"];
  const std::string gout = (dir() / "designed-growth.h5").string();
  const auto g = run_stockline("growth " + gcfg + " -q --out " + gout);
  ASSERT_EQ(g.code, 0) << g.output;
  const auto designed = stockline::growth::read_growth_models(gout).at("self-adaption");
  const auto target = stockline::growth::read_growth_models(known()).at("self-adaption");
  const auto& a = designed.circles.back();
  const auto& t = target.circles.back();
  const auto er = stockline::growth::volume_ratio_error(t.r, t.z, a.r, a.z, 10 * 0.25 / 600.0);
  EXPECT_LT(er.er, 0.0101) << "the written program does not reproduce the design's prediction";
  EXPECT_NEAR(er.er, j["error"].get<double>(), 1e-3);

  // The program file is a [[charging.rings]] list.
  std::ifstream pf(j["program_file"].get<std::string>());
  std::stringstream ps;
  ps << pf.rdbuf();
  EXPECT_NE(ps.str().find("[[charging.rings]]"), std::string::npos);

  // A rerun of the same command answers every evaluation from the history and gives the same program.
  const auto again = run_stockline(design_cmd(out));
  ASSERT_EQ(again.code, 0) << again.output;
  const auto j2 = last_json(again.output);
  EXPECT_EQ(j2["evaluations"].get<int>(), 0);
  EXPECT_EQ(j2["replayed"].get<int>(), j["evaluations"].get<int>());
  EXPECT_EQ(j2["program"], j["program"]);

  // Figures: target and prediction, the program, the convergence.
  const auto p = run_stockline("plot " + out + " --out " + (dir() / "fig").string());
  ASSERT_EQ(p.code, 0) << p.output;
  for (const char* f :
       {"recover-4-rings_profile.png", "recover-4-rings_program.png", "recover-4-rings_convergence.png"})
    EXPECT_TRUE(fs::exists(dir() / "fig" / f)) << f;

  // The file records the history, status and units.
  H5Reader h(out);
  EXPECT_EQ(h.attr_string("/", "kind"), "design");
  EXPECT_EQ(h.attr_string("/", "state"), "finished");
  EXPECT_EQ(h.units("/result/chute_angle_deg"), "deg");
  EXPECT_GT(h.doubles("/history/error").size(), 100u);
}

TEST(DesignCli, ACheckConfigListsEveryDesignKeyWithItsMeaning) {
  const auto r = run_stockline("check-config " + (kConfigs / "recover-4-rings.toml").string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* k : {"min_angle_step_deg", "circles", "integers", "unreachable_above",
                        "chute_clearance_mm", "angle_resolution_deg", "local_evaluations"})
    EXPECT_NE(r.output.find(k), std::string::npos) << k;
}

TEST(DesignCli, AnUnreachableTargetIsRefusedWithExit2) {
  // Four rings of one circle charge 1 kg; the target holds 2.5 kg.
  const auto r =
      run_stockline(design_cmd((dir() / "unreachable.h5").string(), "--set 'program.circles=[1, 1]'"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("unreachable"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at most 1 kg"), std::string::npos) << r.output;
}

TEST(DesignCli, ATargetNoProgramComesCloseToIsReportedUnreachableWithExit2) {
  // A thick layer on the axis only, while the chute angles keep the stream near the wall.
  const fs::path csv = dir() / "axis.csv";
  write_file(csv, "# a layer on the axis\nr_mm,thickness_mm\n0,60\n90,60\n100,0\n276.5,0\n");
  const auto r =
      run_stockline("design " + (kConfigs / "recover-4-rings.toml").string() + " -q --json --out " +
                    (dir() / "axis.h5").string() + " --set 'target.file=\"" + csv.string() +
                    "\"' --set 'target.source=\"csv\"' --set 'target.profile=\"thickness\"' --set "
                    "target.r_max_mm=276.5 --set 'program.chute_angle_deg=[33.0, 38.0]' --set "
                    "program.rings=2 --set program.min_angle_step_deg=0.5 --set 'program.circles=[1, 4]' "
                    "--set 'optimizer.starts=2' --set 'optimizer.polish=1'");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("unreachable"), std::string::npos) << r.output;
  EXPECT_EQ(last_json(r.output)["status"], "unreachable");
}

TEST(DesignCli, BoundsThatExcludeEveryFeasibleProgramAreRefusedWithExit2) {
  // Four rings 8 deg apart do not fit in 20-38 deg.
  auto r = run_stockline(design_cmd((dir() / "order.h5").string(), "--set program.min_angle_step_deg=8"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("exclude every program"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("min_angle_step_deg"), std::string::npos) << r.output;
  // Above ~39 deg the stream reaches the throat wall above the bed: no angle in 41-44 deg is feasible.
  r = run_stockline(design_cmd((dir() / "wall.h5").string(), "--set 'program.chute_angle_deg=[41.0, 44.0]'"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("exclude every feasible program"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("throat wall"), std::string::npos) << r.output;
  // A chute tip outside the throat (a 300 mm chute at 80 deg reaches r = 295 mm > 276.5 mm).
  r = run_stockline(design_cmd((dir() / "tip.h5").string(),
                               "--set chute.length_mm=300 --set 'program.chute_angle_deg=[20.0, 80.0]'"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("outside the throat"), std::string::npos) << r.output;
}

TEST(DesignCli, ATargetOutsideTheThroatIsRefusedWithExit2) {
  auto r = run_stockline(design_cmd((dir() / "range.h5").string(), "--set target.r_max_mm=300"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("outside the throat"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("r_max_mm"), std::string::npos) << r.output;
  const fs::path csv = dir() / "wide.csv";
  write_file(csv, "r_mm,z_mm\n0,10\n150,20\n320,5\n");
  r = run_stockline("design " + (kConfigs / "recover-4-rings.toml").string() + " -q --out " +
                    (dir() / "wide.h5").string() + " --set 'target.file=\"" + csv.string() +
                    "\"' --set 'target.source=\"csv\"' --set target.r_max_mm=200");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("r = 320 mm, outside the throat"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wide.csv"), std::string::npos) << r.output;
}

TEST(DesignCli, ABadCsvTargetNamesTheFileAndLine) {
  const fs::path csv = dir() / "bad.csv";
  write_file(csv, "r_mm,z_mm\n0,10\n100,abc\n");
  const auto r = run_stockline("design " + (kConfigs / "recover-4-rings.toml").string() + " -q --out " +
                               (dir() / "bad.h5").string() + " --set 'target.file=\"" + csv.string() +
                               "\"' --set 'target.source=\"csv\"'");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.csv:3"), std::string::npos) << r.output;
}
