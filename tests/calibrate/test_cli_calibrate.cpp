// `stockline calibrate` end to end on the analytic objective: refusals before any run, a real SIGKILL in
// the middle of a calibration and a restart with the same command, --json, and the convergence figure.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "run_cli.hpp"
#include "stockline/core/store.hpp"

namespace fs = std::filesystem;

namespace {
fs::path dir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("stockline_calib_cli_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}
const fs::path kConfig = fs::path(STOCKLINE_SOURCE_DIR) / "configs/calibration/analytic_demo.toml";

nlohmann::json parse_json(const std::string& out) {
  const auto a = out.find('{');
  const auto b = out.rfind('}');
  if (a == std::string::npos || b == std::string::npos) return {};
  return nlohmann::json::parse(out.substr(a, b - a + 1), nullptr, false);
}

std::int64_t evaluations_in(const fs::path& h) {
  try {
    stockline::core::H5Reader r(h);
    return static_cast<std::int64_t>(r.attr_double("/evaluations", "count"));
  } catch (...) {
    return -1;
  }
}
}  // namespace

TEST(CalibrateCli, BadInputRefusedBeforeAnyRun) {
  struct Case {
    std::string set;
    std::string expect;
  };
  const Case cases[] = {
      {"--set parameter.eta_r.lower=0.9 --set parameter.eta_r.upper=0.2", "bounds reversed"},
      {"--set target_angle_deg=91", "target_angle_deg"},
      {"--set 'optimizer.algorithm=\"LN_FOO\"'", "expected one of"},
      {"--set 'calibrate=[\"eta_x\"]'", "unknown parameter name"},
      {"--set optimizer.max_evaluations=0", "max_evaluations"},
  };
  for (const auto& c : cases) {
    const fs::path h = dir() / "bad.h5";
    fs::remove(h);
    auto r = run_stockline("calibrate --quiet " + kConfig.string() + " --out " + h.string() + " " + c.set);
    EXPECT_EQ(r.code, 2) << c.set << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.set << "\n" << r.output;
    EXPECT_NE(r.output.find("--set: key '"), std::string::npos) << r.output;  // where the bad value came from
    EXPECT_FALSE(fs::exists(h)) << "a history was written for refused input: " << c.set;
  }
}

TEST(CalibrateCli, KilledCalibrationResumesWithTheSameCommand) {
  const fs::path ref = dir() / "ref.h5", h = dir() / "killed.h5";
  fs::remove(ref), fs::remove(h);
  // Reference, uninterrupted.
  auto r0 = run_stockline("calibrate --quiet --json " + kConfig.string() + " --out " + ref.string());
  ASSERT_EQ(r0.code, 0) << r0.output;
  const auto j0 = parse_json(r0.output);
  ASSERT_TRUE(j0.contains("parameters")) << r0.output;
  const int total = j0["evaluations"]["total"];
  ASSERT_GE(total, 4);

  // Same command with a slow objective, SIGKILLed once two evaluations are on disk.
  const std::string slow = " --set analytic.delay_s=0.3 --threads 2";
  const std::string cmd = std::string(STOCKLINE_BINARY) + " calibrate --quiet " + kConfig.string() +
                          " --out " + h.string() + slow;
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " > /dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (evaluations_in(h) < 2 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st)) << "the calibration finished before it could be killed";
  const auto done = evaluations_in(h);
  ASSERT_GE(done, 2);
  ASSERT_LT(done, total);

  auto r1 = run_stockline("calibrate --quiet --json " + kConfig.string() + " --out " + h.string() + slow);
  ASSERT_EQ(r1.code, 0) << r1.output;
  const auto j1 = parse_json(r1.output);
  EXPECT_EQ(j1["evaluations"]["total"], total);
  EXPECT_EQ(j1["evaluations"]["run_now"].get<int>(), total - done);
  EXPECT_EQ(j1["parameters"][0]["value"].get<double>(), j0["parameters"][0]["value"].get<double>());
  EXPECT_EQ(j1["parameters"][0]["uncertainty"].get<double>(),
            j0["parameters"][0]["uncertainty"].get<double>());
}

TEST(CalibrateCli, JsonSummaryAndConvergenceFigure) {
  const fs::path h = dir() / "plot.h5";
  fs::remove(h);
  auto r = run_stockline("calibrate --quiet --json " + kConfig.string() + " --out " + h.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = parse_json(r.output);
  ASSERT_TRUE(j.is_object()) << r.output;
  EXPECT_EQ(j["status"], "converged");
  EXPECT_EQ(j["parameters"][0]["name"], "eta_r");
  EXPECT_TRUE(j["recheck"]["agrees"].get<bool>());
  EXPECT_TRUE(j["scan"][0]["identifiable"].get<bool>());
  const fs::path out = dir() / "png";
  auto p = run_stockline("plot " + h.string() + " --out " + out.string());
  ASSERT_EQ(p.code, 0) << p.output;
  EXPECT_TRUE(fs::exists(out / "plot_convergence.png")) << p.output;
  EXPECT_TRUE(fs::exists(out / "plot_response.png")) << p.output;
}
