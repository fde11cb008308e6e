#pragma once
// The `kind = "growth"` config: furnace, material, chute, trajectory edges, angle laws, stock-line grid,
// solver and the charging program (docs/growth-model.md lists every key; `stockline check-config` prints
// them resolved with their meaning and defaults).
#include <filesystem>
#include <string>

#include "stockline/core/config.hpp"
#include "stockline/growth/angle_laws.hpp"
#include "stockline/growth/growth_model.hpp"

namespace stockline::growth {

struct GrowthConfig {
  std::string name;
  GrowthSetup setup;               // DEM-derived parts filled by load_dem_inputs()
  AngleLawFile law;
  std::string law_origin;          // the law file path, or "<inline [angles.law]>"
  std::string coefficients;        // "surfaces", "case" or "match"
  std::filesystem::path dem_file;  // empty when no DEM input is used
  bool initial_from_dem = false;
  double dem_threshold = 0.03;
};

// Parse (and thereby validate) a growth config from its root section; relative file paths are resolved
// against the directory of the config file (root.source_name()). The law file is read strictly here; the
// DEM file is only checked for existence.
GrowthConfig parse_growth_config(core::Section& root);

// Read what the config takes from the DEM `charging` file (landing radii per circle, initial stock line).
void load_dem_inputs(GrowthConfig& cfg);

}  // namespace stockline::growth
