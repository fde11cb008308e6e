#pragma once
// Shared fixtures of the growth tests (and of the design tests, tests/design/design_test_util.hpp): a
// temporary folder and config/law texts.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "stockline/core/config.hpp"

namespace growth_test {

inline std::filesystem::path temp_dir(const std::string& tag) {
  const auto d =
      std::filesystem::temp_directory_path() / ("stockline_growth_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

inline void write_file(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

// The [furnace], [material], [chute] and [trajectory] sections of a growth config for the seed's scaled
// furnace (Wu et al. 2024, Table 1 at 1/15 scale), shared by the growth and the design test configs.
inline std::string scaled_furnace_sections() {
  return R"(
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
)";
}

// The published laws of Wu et al. 2024 as an inline [angles.law] table (Eq. 10-13 and case NA-3).
inline std::string published_inline_law() {
  return R"(
[angles.law]
length_scale = 15.0
[[angles.law.cases]]
name = "NA-3"
phi0_deg = 34.5
theta_ch_deg = 35.0
a_in = -53.514
b_in = 85.694
a_out = -21.035
b_out = 46.447
[angles.law.surfaces.a_in]
terms = ["phi0^2", "phi0", "theta_ch", "1"]
coefficients = [0.27, -18.13, -1.61, 310.36]
[angles.law.surfaces.b_in]
terms = ["phi0^2", "phi0", "theta_ch", "1"]
coefficients = [-0.26, 19.45, 1.23, -323.76]
[angles.law.surfaces.a_out]
terms = ["phi0^2", "phi0", "1"]
coefficients = [0.15, -11.63, 203.28]
[angles.law.surfaces.b_out]
terms = ["phi0^2", "phi0", "1"]
coefficients = [-0.12, 9.4, -143.47]
)";
}

// A complete growth config for the seed's scaled furnace; `extra_angles` goes into [angles], `rings` replaces
// the charging program, `tail` is appended (other tables).
inline std::string growth_config(const std::string& rings =
                                     "[[charging.rings]]\nchute_angle_deg = 35.0\ncircles = 15\n"
                                     "mass_per_circle_kg = 0.25\n",
                                 const std::string& extra_angles = "coefficients = \"surfaces\"\n",
                                 const std::string& tail = "") {
  return "kind = \"growth\"\nname = \"test\"\n" + scaled_furnace_sections() + "[angles]\n" + extra_angles +
         published_inline_law() + tail + "\n[charging]\n" + rings;
}

}  // namespace growth_test
