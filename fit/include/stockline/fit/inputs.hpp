#pragma once
// Inputs of `stockline refit`: measured (h, phi) points per case and flank, with the case parameters.
//  - `charging` HDF5 files (docs/hdf5-layout.md), one case per file: /circles/NNN/{packing_height, phi_in,
//    phi_out}; root attributes phi0_deg, theta_ch_deg, stock_line_depth_m, length_scale, case_name.
//    Heights are converted to the law's scale: h = length_scale * packing_height.
//  - CSV tables, any number of cases per file (docs/fit.md, "CSV input"): heights already at the law's
//    scale, in metres.
// Every bad value is an InputError naming the file, the line (CSV) or dataset (HDF5) and the column.
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "stockline/fit/terms.hpp"

namespace stockline::fit {

enum Flank : int { kInner = 0, kOuter = 1 };
inline constexpr const char* kFlankNames[2] = {"inner", "outer"};

struct Point {
  double h_m = 0.0;      // packing height at the law's scale, m
  double phi_deg = 0.0;  // repose angle of the flank, deg
  double weight = 1.0;   // relative weight (> 0)
  std::string where;     // "file.csv:12" or "file.h5:/circles/003"
};

struct CaseData {
  std::string name;
  std::string source;  // file the case came from
  std::string where;   // where the case starts (file:line) for messages
  CaseParams params;
  // Length factor model -> law of the data (HDF5: the file's attribute; CSV: NaN, heights are law-scale).
  double length_scale = std::numeric_limits<double>::quiet_NaN();
  std::vector<Point> flank[2];  // kInner, kOuter
  int skipped = 0;              // HDF5 circle values skipped as non-finite (skip_nonfinite only)
};

// CSV: header line with column names, one point per line, '#' starts a comment line, empty lines skipped.
std::vector<CaseData> read_csv(const std::filesystem::path& file);
// One `charging` HDF5 file = one case. A non-finite phi_in / phi_out / packing_height of a circle is an
// error, or with skip_nonfinite that flank's point of that circle (both flanks for a bad height) is left out
// and counted in CaseData::skipped (a DEM flank fit that failed in an early circle).
CaseData read_charging_h5(const std::filesystem::path& file, bool skip_nonfinite = false);
// By extension: .csv -> read_csv, .h5/.hdf5 -> read_charging_h5; cases from all files, in order. Case
// names must be unique over all inputs.
std::vector<CaseData> read_inputs(const std::vector<std::string>& files, bool skip_nonfinite = false);

// The CSV column names (for docs and messages).
const std::vector<std::string>& csv_columns();

}  // namespace stockline::fit
