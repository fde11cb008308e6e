#pragma once
// The `kind = "growth"` config: furnace, material, chute, trajectory edges, angle laws, stock-line grid,
// solver and the charging program (docs/growth-model.md lists every key; `stockline check-config` prints
// them resolved with their meaning and defaults).
#include <filesystem>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"
#include "stockline/growth/angle_laws.hpp"
#include "stockline/growth/growth_model.hpp"

namespace stockline::growth {

struct GrowthConfig {
  std::string name;
  GrowthSetup setup;  // DEM-derived parts filled by load_dem_inputs()
  AngleLawFile law;
  std::string law_origin;          // the law file path, or "<inline [angles.law]>"
  std::string coefficients;        // "surfaces", "case" or "match"
  std::filesystem::path dem_file;  // empty when no DEM input is used
  // Further DEM runs of the same case whose radial mass fractions are averaged with dem_file's, circle by
  // circle, before the edges and centroid are taken (edges = dem); empty: dem_file's alone.
  std::vector<std::filesystem::path> dem_edge_files;
  // How the runs are combined: the edges of the mean mass fraction (false), or the mean of each run's edges.
  bool dem_edge_mean_of_edges = false;
  bool initial_from_dem = false;
  double dem_threshold = 0.03;
  core::LandingMethod dem_edges = core::LandingMethod::kWalk;
  bool density_from_dem = false;  // material.bulk_density_from_dem: filled by load_dem_inputs()
  bool program_from_dem = false;  // [charging] from_dem: program filled by load_dem_inputs()
  std::string case_name;          // coefficients = "case"
};

// The angle laws for a ring at this chute angle, by cfg.coefficients (InputError when "match" finds no case).
InOutLaws laws_for(const GrowthConfig& cfg, double chute_angle_deg);

// Parse (and thereby validate) a growth config from its root section; relative file paths are resolved
// against the directory of the config file (root.source_name()). The law file is read strictly here; the
// DEM file is only checked for existence.
GrowthConfig parse_growth_config(core::Section& root);

// The sections a growth config shares with configs built on it (a design config): furnace, material, chute,
// trajectory, stock_line, angles and solver, read from `root` into cfg.setup and cfg's law fields. Leaves the
// program, the models, `name` and root.finish() to the caller; returns the [angles] section so that errors
// found later (the laws of a ring) can be located there.
core::Section parse_growth_setup(core::Section& root, GrowthConfig& cfg);

// Read what the config takes from the DEM `charging` file (landing radii per circle, initial stock line, and
// with charging.from_dem the program: one circle per DEM circle at its /circles/NNN/chute_angle (a multi-ring
// program; else the file's theta_ch_deg), consecutive circles at one angle forming a ring with its own angle
// laws, mass = mass_charged x 360 / sector_deg).
void load_dem_inputs(GrowthConfig& cfg);

// The config a `growth` result was made with: its recorded config_text with the recorded `--set` overrides
// applied again (and then `extra_sets`), relative paths resolved against the recorded config_source; parsed,
// with its DEM inputs loaded. InputError naming the result file when it records no config.
GrowthConfig growth_config_of_result(const std::filesystem::path& growth_file,
                                     const std::vector<std::string>& extra_sets = {});

// Same, from a config file (with overrides) instead of a result.
GrowthConfig growth_config_from_file(const std::filesystem::path& config_file,
                                     const std::vector<std::string>& sets = {});

}  // namespace stockline::growth
