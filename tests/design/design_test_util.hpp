#pragma once
// Shared fixtures of the design tests: the growth sections (the scaled furnace of the growth tests'
// fixture), a known program's growth result as the target, and a design config text around it.

#include <filesystem>
#include <string>

#include "../growth/test_helpers.hpp"
#include "stockline/core/config.hpp"
#include "stockline/core/store.hpp"
#include "stockline/design/config.hpp"
#include "stockline/growth/growth_config.hpp"
#include "stockline/growth/results_io.hpp"

namespace design_test {

namespace fs = std::filesystem;

inline fs::path temp_dir(const std::string& tag) { return growth_test::temp_dir("design_" + tag); }
using growth_test::write_file;

// The growth sections of configs/design/*.toml (the seed's scaled furnace, 250 nodes, tight mass balance).
inline std::string sections(int nodes = 250) {
  return growth_test::scaled_furnace_sections() + R"([angles]
law_file = ")" +
         STOCKLINE_SOURCE_DIR + R"(/configs/published/wu2024.toml"
coefficients = "surfaces"
length_scale = 15.0
[stock_line]
nodes = )" +
         std::to_string(nodes) + R"(
[solver]
volume_tolerance = 1e-6
)";
}

// A growth config of the given [[charging.rings]] text with the design sections.
inline std::string growth_config(const std::string& rings) {
  return "kind = \"growth\"\nname = \"known\"\nmodels = [\"self-adaption\"]\n" + sections() +
         "\n[charging]\n" + rings;
}

// The known four-ring program of configs/design/known-4-rings.toml.
inline std::string known_rings() {
  return "[[charging.rings]]\nchute_angle_deg = 37.0\ncircles = 3\nmass_per_circle_kg = 0.25\n"
         "[[charging.rings]]\nchute_angle_deg = 33.0\ncircles = 3\nmass_per_circle_kg = 0.25\n"
         "[[charging.rings]]\nchute_angle_deg = 29.0\ncircles = 2\nmass_per_circle_kg = 0.25\n"
         "[[charging.rings]]\nchute_angle_deg = 25.0\ncircles = 2\nmass_per_circle_kg = 0.25\n";
}

// Run the growth model in-process and write a `growth` file (the target source).
inline void write_growth_file(const fs::path& file, const std::string& rings) {
  stockline::core::Config c = stockline::core::Config::parse(growth_config(rings), "known.toml");
  stockline::core::Section root = c.root();
  root.choice("kind", {"growth"}, "kind");
  stockline::growth::GrowthConfig gc = stockline::growth::parse_growth_config(root);
  const auto res = stockline::growth::run_growth(gc.setup);
  stockline::core::H5Writer w(file);
  w.provenance({"test", "known.toml", growth_config(rings), 0});
  stockline::growth::write_growth(w, gc, res);
  w.commit();
}

// A design config around a target file; `program` and `extra` replace the defaults.
inline std::string design_config(const fs::path& target, const std::string& program = "",
                                 const std::string& extra = "", const std::string& target_extra = "") {
  return "kind = \"design\"\nname = \"test\"\nseed = 1\n" + sections() +
         "\n[target]\nsource = \"growth\"\nfile = \"" + target.string() + "\"\n" + target_extra +
         "\n[program]\n" +
         (program.empty()
              ? "rings = 4\nchute_angle_deg = [20.0, 38.0]\ncircles = [1, 4]\nmass_per_circle_kg = 0.25\n"
              : program) +
         extra;
}

inline stockline::design::DesignConfig parse(const std::string& text,
                                             const std::string& name = "design.toml") {
  stockline::core::Config c = stockline::core::Config::parse(text, name);
  stockline::core::Section root = c.root();
  root.choice("kind", {"design"}, "kind");
  return stockline::design::parse_design_config(root);
}

}  // namespace design_test
