#pragma once
// HDF5 files of the growth module: `growth` (model stock lines per circle, written by `stockline growth`)
// and `validation` (volume-ratio errors against a DEM `charging` file, written by `stockline validate`).
// Layouts in docs/hdf5-layout.md.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "stockline/core/store.hpp"
#include "stockline/growth/growth_config.hpp"
#include "stockline/growth/volume_error.hpp"

namespace stockline::growth {

// Write a growth result (everything but provenance and commit).
void write_growth(core::H5Writer& w, const GrowthConfig& cfg, const GrowthResult& r);

// Stock lines by circle, as read back from a `growth` or a `charging` file.
struct CircleLine {
  std::vector<double> r, z;
  double mass_kg = 0.0;  // mass charged in this circle (0 when the file has none)
  int flags = 0;         // growth files: 1 negative rise, 2 reaches the wall (see CircleResult)
};
struct StockLineSet {
  std::string kind;  // "growth" or "charging"
  std::filesystem::path file;
  std::vector<double> initial_r, initial_z;
  std::vector<CircleLine> circles;
  double bulk_density = 0.0;   // kg/m^3 (0 when absent)
  double sector_factor = 1.0;  // charging files of a sector: 360 / sector_deg, applied to mass_kg (full ring)
};

// The model stock lines of every model in a `growth` file, by model name.
std::map<std::string, StockLineSet> read_growth_models(const std::filesystem::path& file,
                                                       std::vector<std::string>* order = nullptr);
// The DEM stock lines of a `charging` file (layout contract in docs/hdf5-layout.md).
StockLineSet read_charging_lines(const std::filesystem::path& file);

struct ValidationResult {
  std::vector<std::string> models;
  std::size_t circles = 0;
  std::vector<double> charged_volume;  // V per circle [m^3]
  std::string volume_source;           // "dem" or "model"
  std::map<std::string, std::vector<VolumeRatio>> per_model;
  std::vector<std::string> warnings;
};

// Er per circle (Eq. 14-18) for every model. Circles are matched by number; V per circle is the DEM's mass
// charged / bulk density when the DEM file has both, else the model's set volume. nodes = 0: the finer grid.
ValidationResult validate_models(const std::map<std::string, StockLineSet>& models,
                                 const std::vector<std::string>& order, const StockLineSet& dem,
                                 std::size_t nodes = 0);

void write_validation(core::H5Writer& w, const ValidationResult& v, const std::filesystem::path& model_file,
                      const std::filesystem::path& dem_file, const StockLineSet& dem);

}  // namespace stockline::growth
