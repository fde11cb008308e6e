#pragma once
// Angle-law files (`kind = "angle-law"`, docs/angle-law-format.md): the coefficients of Eq. 9 per case and
// the coefficient surfaces of Eq. 10-13. fit/ writes them (write_angle_law) and has a minimal strict reader
// (read_angle_law) used by its tests and, until growth/ provides its own reader, by `check-config`.
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"

namespace stockline::fit {

struct LawCase {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::string name;
  double phi0_deg = kNaN, theta_ch_deg = kNaN, stock_line_depth_m = kNaN;  // depth NaN: not given
  double a_in = kNaN, b_in = kNaN, a_out = kNaN, b_out = kNaN;             // Eq. 9, deg/m^2 and deg/m
  double r2_in = kNaN, r2_out = kNaN;                                      // NaN: not given
  std::string comment;  // written as a comment line above the case (e.g. standard errors)
};

struct LawSurface {
  std::vector<std::string> terms;  // terms.hpp grammar
  std::vector<double> coefficients;
  double r2 = std::numeric_limits<double>::quiet_NaN();
  std::string comment;
};

struct AngleLaw {
  std::string source;
  double length_scale = 1.0;                                            // h_law = length_scale * h_model
  double angle_ceiling_deg = std::numeric_limits<double>::quiet_NaN();  // NaN: none
  std::vector<LawCase> cases;
  std::map<std::string, LawSurface> surfaces;  // keys from kSurfaceNames; all four or none
  std::string header_comment;                  // comment lines at the top of the file
};

// Read everything after `kind` from the root table (the parser registered for "angle-law"); calls finish()
// on every table. ConfigError with file:line:col on a bad value, an unknown key or a bad term.
AngleLaw read_angle_law(core::Section& root);
// Load a file, check kind == "angle-law", read it.
AngleLaw load_angle_law(const std::filesystem::path& file);

// TOML text of `law` (round-trips through read_angle_law; numbers with 17 significant digits at most).
std::string angle_law_toml(const AngleLaw& law);

}  // namespace stockline::fit
