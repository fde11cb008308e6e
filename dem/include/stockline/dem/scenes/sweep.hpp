#pragma once
// A sweep: a list of scene configs (usually the charging cases of the seed's Tables 7-8) run one by one
// by `stockline study sweep`, one HDF5 result per case. Config: `kind = "sweep"`, docs/scenes.md.
#include <filesystem>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"

namespace stockline::dem::scenes {

struct SweepConfig {
  std::string name = "sweep";
  std::vector<std::filesystem::path> cases;  // case config files, resolved against the sweep file's folder
  std::vector<std::string> sets;             // `--set` overrides applied to every case (key.path=value)
};

// Reads `name`, `cases` (non-empty list of paths; each must exist, none may be the sweep itself) and `set`
// (optional list of overrides); then reads every case with the overrides (validate_sweep_case).
SweepConfig parse_sweep_config(core::Section& root);

// Load a case config, apply `sets` and parse it as a scene (repose, trajectory, charging): InputError
// naming the case on any problem (a misspelt key of a `set`, a bad value).
void validate_sweep_case(const std::filesystem::path& file, const std::vector<std::string>& sets);

// Output file of case i: <out_dir>/<stem of the case file>.h5
std::filesystem::path sweep_output(const SweepConfig& s, std::size_t i, const std::filesystem::path& out_dir);

}  // namespace stockline::dem::scenes
