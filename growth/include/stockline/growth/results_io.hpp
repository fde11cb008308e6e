#pragma once
// HDF5 files of the growth module: `growth` (model stock lines per circle, written by `stockline growth`)
// and `validation` (volume-ratio errors against a DEM `charging` file, written by `stockline validate`).
// Layouts in docs/hdf5-layout.md; the validation itself is in validation.hpp.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "stockline/core/store.hpp"
#include "stockline/growth/growth_config.hpp"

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
  // Charging files that hold fewer circles than their run asked for (e.g. the heap reached the chute tip):
  // core::ChargingResultFile::short_of_request(); empty otherwise.
  std::string short_of_request;
};

// The model stock lines of every model in a `growth` file, by model name.
std::map<std::string, StockLineSet> read_growth_models(const std::filesystem::path& file,
                                                       std::vector<std::string>* order = nullptr);
// The DEM stock lines of a `charging` file (layout contract in docs/hdf5-layout.md).
StockLineSet read_charging_lines(const std::filesystem::path& file);

}  // namespace stockline::growth
