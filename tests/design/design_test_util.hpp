#pragma once
// Shared fixtures of the design tests: the scaled-furnace sections, a known program's growth result as the
// target, and a design config text around it.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "stockline/core/config.hpp"
#include "stockline/core/store.hpp"
#include "stockline/design/config.hpp"
#include "stockline/growth/growth_config.hpp"
#include "stockline/growth/results_io.hpp"

namespace design_test {

namespace fs = std::filesystem;

inline fs::path temp_dir(const std::string& tag) {
  const auto d = fs::temp_directory_path() / ("stockline_design_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

inline void write_file(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

// The growth sections of configs/design/*.toml (the seed's scaled furnace, 250 nodes, tight mass balance).
inline std::string sections(int nodes = 250) {
  return std::string(R"(
[furnace]
throat_radius_mm = 276.5
pivot_height_mm = 259.3
stock_line_depth_mm = 120.0
[material]
bulk_density_kg_per_m3 = 600.0
phi0_deg = 34.5
[chute]
length_mm = 259.3
speed_rpm = 8.0
friction = 0.5
[trajectory]
speed_spread = 0.15
[angles]
law_file = ")") +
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
