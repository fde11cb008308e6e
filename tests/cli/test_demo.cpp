// The README's main job end to end: `stockline demo` on the embedded config (a few minutes on 2 cores). It
// catches a chain that breaks between steps (a refit that refuses the first circle's NaN outer angle, a
// charging run that does not take the calibrated value) and checks the step cache: a changed --set reruns
// that step and the ones after it. Label physics: not in the asan-unit preset.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_cli.hpp"
#include "stockline/core/store.hpp"

namespace fs = std::filesystem;

TEST(Demo, RunsEndToEndAndTheModelBeatsTheBaselines) {
  const fs::path d = fs::temp_directory_path() / ("stockline_demo_" + std::to_string(::getpid()));
  fs::remove_all(d);
  // One thread per step: the default suite runs beside other jobs on 2 cores, where a step's OpenMP threads
  // wait on each other (a quick charging run took 8x its single-thread CPU time so).
  const auto r = run_stockline("demo -q --threads 1 --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "report.md"));
  std::ifstream in(d / "summary.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_TRUE(s.at("ok").get<bool>());
  int pngs = 0;
  for (const auto& f : s.at("figures"))
    pngs += fs::exists(f.get<std::string>()) && fs::file_size(f.get<std::string>()) > 1000;
  EXPECT_GE(pngs, 10);
  // Validation: mean free-run Er of the self-adaption model below both baselines' (measured: 133 % against
  // 303 % and 488 %, V of the circle).
  const auto& steps = s.at("steps");
  const nlohmann::json* val = nullptr;
  for (const auto& st : steps)
    if (st.at("name").get<std::string>().find("valid") != std::string::npos) val = &st;
  ASSERT_NE(val, nullptr);
  const auto& er = val->at("summary").at("er");
  auto mean = [&](const char* model) {
    double m = 0;
    for (const auto& v : er.at(model)) m += v.get<double>() / static_cast<double>(er.at(model).size());
    return m;
  };
  EXPECT_EQ(er.at("self-adaption").size(), 12u);
  EXPECT_LT(mean("self-adaption"), mean("one-line"));
  EXPECT_LT(mean("self-adaption"), mean("two-line"));

  // The chain: the charging run used the calibrated eta_r (the value in its result is the calibration's).
  const auto& cal = steps.at(0).at("summary");
  ASSERT_EQ(cal.at("parameters")[0].at("name"), "material.particle_particle.rolling_damping");
  const double eta_r = cal.at("parameters")[0].at("value").get<double>();
  {
    stockline::core::H5Reader h(d / "charging.h5");
    EXPECT_EQ(h.doubles("/contact/particle_particle").at(3), eta_r);
    EXPECT_EQ(h.attr_string("/", "contact_from"), "calibration");
  }
  std::ifstream rep(d / "report.md");
  const std::string report((std::istreambuf_iterator<char>(rep)), std::istreambuf_iterator<char>());
  EXPECT_LT(report.find("## Headline"), report.find("## Steps"));
  // The headline gives validate's floor (from the replica run) and the one-step Er beside the free run.
  const auto& vs = val->at("summary");
  EXPECT_TRUE(vs.at("floor_known").get<bool>());
  const double floor = vs.at("mean_er_circle").at("floor").get<double>();
  const double one_step = vs.at("mean_er_circle").at("self-adaption 1step").get<double>();
  // Grown one step on the DEM's previous line, the model beats taking that line as the prediction.
  EXPECT_LT(one_step, vs.at("mean_er_circle").at("do-nothing").get<double>());
  auto pct = [](double x) {
    std::ostringstream o;
    o << std::fixed << std::setprecision(1) << 100.0 * x << " %";
    return o.str();
  };
  const auto head = report.substr(0, report.find("## Steps"));
  EXPECT_NE(head.find("| Er floor, free / one-step (DEM against DEM, V of the circle) | **" + pct(floor)),
            std::string::npos)
      << head;
  EXPECT_NE(head.find(pct(one_step)), std::string::npos) << head;
  EXPECT_EQ(head.find("not known"), std::string::npos) << head;
  // The laws were fitted on the replica, not on the run they are validated against.
  EXPECT_NE(steps.at(3).at("name").get<std::string>().find("refit"), std::string::npos);
  {
    std::ifstream cf(d / "coeffs.toml");
    const std::string coeffs((std::istreambuf_iterator<char>(cf)), std::istreambuf_iterator<char>());
    EXPECT_NE(coeffs.find("from charging-replica.h5"), std::string::npos) << coeffs;
  }

  // A changed --set reruns that step and every step after it; the steps before are reused.
  auto steps_of = [&](const std::string& args) {
    const auto r2 = run_stockline("demo -q --threads 1 --out " + d.string() + " " + args);
    std::ifstream in2(d / "summary.json");
    return std::make_pair(r2, nlohmann::json::parse(in2));
  };
  auto [r2, s2] = steps_of("--set growth.stock_line.nodes=400");
  ASSERT_EQ(r2.code, 0) << r2.output;
  const auto& st2 = s2.at("steps");
  ASSERT_EQ(st2.size(), 6u);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(st2.at(i).at("reused").get<bool>()) << i;
  for (int i = 4; i < 6; ++i) {
    EXPECT_FALSE(st2.at(i).at("reused").get<bool>()) << i;
    EXPECT_EQ(st2.at(i).at("rerun_reason"), "its inputs changed") << i;
  }
  // The same command again: everything reused.
  auto [r3, s3] = steps_of("--set growth.stock_line.nodes=400");
  ASSERT_EQ(r3.code, 0) << r3.output;
  for (const auto& st : s3.at("steps")) EXPECT_TRUE(st.at("reused").get<bool>());
  // A changed charging config reruns the charging and what follows (3 circles: the refit may then refuse
  // the run, which does not matter here), never the calibration.
  auto [r4, s4] = steps_of("--set charging.charge.circles=3");
  EXPECT_TRUE(s4.at("steps").at(0).at("reused").get<bool>());
  EXPECT_FALSE(s4.at("steps").at(1).at("reused").get<bool>());
  EXPECT_FALSE(s4.at("steps").at(2).at("reused").get<bool>());  // the replica follows its config
  {
    stockline::core::H5Reader h(d / "charging.h5");
    EXPECT_EQ(h.attr_double("/", "circles_done"), 3.0);
  }
  fs::remove_all(d);
}
