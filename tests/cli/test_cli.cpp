// The stockline binary: subcommands, exit codes, check-config on bad files and on every shipped config, and
// the resume rule of `study accuracy`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "run_cli.hpp"

namespace fs = std::filesystem;

TEST(Cli, HelpListsSubcommands) {
  auto r = run_stockline("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* s :
       {"check-config", "simulate", "calibrate", "refit", "growth", "validate", "study", "plot", "demo"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* s :
       {"check-config", "simulate", "calibrate", "refit", "growth", "validate", "study", "plot", "demo"}) {
    auto r = run_stockline(std::string(s) + " --help");
    EXPECT_EQ(r.code, 0) << s << ": " << r.output;
  }
}

TEST(Cli, UnknownSubcommandIsUsageError) {
  auto r = run_stockline("frobnicate");
  EXPECT_EQ(r.code, 2) << r.output;
}

TEST(Cli, CheckConfigBadFilesExitTwoWithFileAndKey) {
  const fs::path d = fs::temp_directory_path() / ("stockline_cli_" + std::to_string(::getpid()));
  fs::create_directories(d);
  struct Case {
    const char* name;
    const char* text;
    const char* expect;
  };
  const Case cases[] = {
      {"missing_kind.toml", "[x]\na = 1\n", "key 'kind'"},
      {"bad_kind.toml", "kind = \"nonsense\"\n", "key 'kind'"},
      {"syntax.toml", "kind = \n", "invalid TOML"},
      {"empty.toml", "", "empty"},
  };
  for (const auto& c : cases) {
    const fs::path f = d / c.name;
    std::ofstream(f) << c.text;
    auto r = run_stockline("check-config " + f.string());
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(f.string()), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("terminate"), std::string::npos) << r.output;
  }
  auto r = run_stockline("check-config " + (d / "nope.toml").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("no such file"), std::string::npos);
  fs::remove_all(d);
}

TEST(Cli, EveryShippedConfigIsValid) {
  const fs::path root = fs::path(STOCKLINE_SOURCE_DIR) / "configs";
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.path().extension() != ".toml") continue;
    ++n;
    // The demo's growth config takes its bulk density from the DEM run the demo (and the README's chain)
    // gives it as trajectory.dem_file; any charging result stands in for it here.
    const std::string dem =
        e.path() == root / "demo" / "growth.toml"
            ? " --set trajectory.dem_file=" +
                  (fs::path(STOCKLINE_SOURCE_DIR) / "tests/golden/data/charging-periodic.h5").string()
            : "";
    auto r = run_stockline("check-config --quiet " + e.path().string() + dem + " > /dev/null");
    EXPECT_EQ(r.code, 0) << e.path() << ":\n" << r.output;
  }
  RecordProperty("configs_checked", n);
}

// `study accuracy` on the growth model (milliseconds per run): the table comes out with the coarse setting's
// error above zero, a resumed study reuses its kept runs, and a kept run made from another config text is
// run again instead of being mixed into the new study.
TEST(Cli, AccuracyStudyResumesOnlyRunsOfTheSameSetup) {
  const fs::path d = fs::temp_directory_path() / ("stockline_study_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  {
    // The shipped scaled-furnace case, with its law file named by absolute path so the copy can live here.
    const fs::path growth = fs::path(STOCKLINE_SOURCE_DIR) / "configs/growth";
    std::stringstream text;
    text << std::ifstream(growth / "wu2024-scaled-furnace.toml").rdbuf();
    std::string t = text.str();
    const std::string rel = "\"../published/wu2024.toml\"";
    const auto at = t.find(rel);
    ASSERT_NE(at, std::string::npos);
    std::ofstream(d / "base.toml") << t.substr(0, at) << '"' << (growth / "../published/wu2024.toml").string()
                                   << '"' << t.substr(at + rel.size());
  }
  std::ofstream(d / "study.toml") << R"(kind = "accuracy-study"
name = "tiny"
base_config = "base.toml"
command = "growth"
metric = "stock-lines"
seed_key = ""
seeds = [0]
[[settings]]
knob = "reference"
label = "1000 nodes"
set = ["stock_line.nodes=1000"]
reference = true
[[settings]]
knob = "nodes"
label = "40"
set = ["stock_line.nodes=40"]
)";
  const std::string cmd =
      "study accuracy " + (d / "study.toml").string() + " --out " + (d / "tiny.h5").string();
  auto first = run_stockline(cmd);
  ASSERT_EQ(first.code, 0) << first.output;
  EXPECT_TRUE(fs::exists(d / "tiny.h5"));
  EXPECT_NE(first.output.find("40"), std::string::npos) << first.output;
  // The coarse row's error (column 5 of its table line) is above zero: 40 nodes misplace volume.
  {
    std::istringstream in(first.output);
    std::string line;
    double err = -1.0;
    while (std::getline(in, line))
      if (line.rfind("nodes", 0) == 0) {
        std::istringstream f(line);
        std::string knob, value;
        double wall = 0, speedup = 0;
        f >> knob >> value >> wall >> speedup >> err;
      }
    EXPECT_GT(err, 0.0) << first.output;
  }
  const fs::path kept = d / "tiny.h5.runs" / "setting1_40_seed0.json";
  ASSERT_TRUE(fs::exists(kept));
  const auto stamp = fs::last_write_time(kept);
  auto again = run_stockline(cmd);
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_EQ(again.output.find("running it again"), std::string::npos) << again.output;
  EXPECT_EQ(fs::last_write_time(kept), stamp);
  std::ofstream(d / "base.toml", std::ios::app) << "\n# edited\n";
  auto edited = run_stockline(cmd);
  ASSERT_EQ(edited.code, 0) << edited.output;
  EXPECT_NE(edited.output.find("running it again"), std::string::npos) << edited.output;
  fs::remove_all(d);
}
