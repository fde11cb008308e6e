// The README's main job end to end: `stockline demo` on the embedded config (about 90 s on 2 cores). It
// catches a chain that breaks between steps (a session once shipped a demo whose refit refused the first
// circle's NaN outer angle). Label physics: not in the asan-unit preset.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "run_cli.hpp"

namespace fs = std::filesystem;

TEST(Demo, RunsEndToEndAndTheModelBeatsTheBaselines) {
  const fs::path d = fs::temp_directory_path() / ("stockline_demo_" + std::to_string(::getpid()));
  fs::remove_all(d);
  const auto r = run_stockline("demo -q --out " + d.string());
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
  // Validation: mean Er of the self-adaption model below both baselines' (measured: 168 % vs 360 % and 518
  // %).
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
  fs::remove_all(d);
}
