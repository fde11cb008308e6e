// The stockline binary: subcommands, exit codes, and check-config on bad files and on every shipped config.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "run_cli.hpp"

namespace fs = std::filesystem;

TEST(Cli, HelpListsSubcommands) {
  auto r = run_stockline("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* s : {"check-config", "simulate", "calibrate", "refit", "growth", "validate", "study", "plot",
                        "demo"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* s : {"check-config", "simulate", "calibrate", "refit", "growth", "validate", "study", "plot",
                        "demo"}) {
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
    auto r = run_stockline("check-config --quiet " + e.path().string() + " > /dev/null");
    EXPECT_EQ(r.code, 0) << e.path() << ":\n" << r.output;
  }
  RecordProperty("configs_checked", n);
}
