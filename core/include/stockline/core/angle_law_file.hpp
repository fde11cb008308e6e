#pragma once
// The angle-law file (`kind = "angle-law"`, docs/angle-law-format.md): its one reader, its one writer and the
// one grammar of the terms of its coefficient surfaces. fit/ writes these files (refit), growth/ evaluates
// them; both go through this header.
//
//   phi(h) = a h^2 + b h           (Eq. 9 of Wu et al. 2024, per case and flank; phi in deg, h in m)
//   a, b   = sum_k c_k * term_k    (Eq. 10-13, the coefficient surfaces)
//
// Term grammar:
//   term     := "1" | factor ( "*" factor )*
//   factor   := variable ( "^" integer )?          integer 1..4
//   variable := "phi0"      natural angle of repose, deg
//             | "theta_ch"  chute inclination from the vertical, deg
//             | "depth"     stock-line depth D_st, m
// A parsed term is spelt canonically (variables in the order phi0, theta_ch, depth; "theta_ch*phi0" becomes
// "phi0*theta_ch") and must be one of angle_law_terms(); a file must spell every term canonically.
//
// Ranges of a case row: phi0_deg in (0, 90) (a repose angle of 0 or 90 deg is no heap) and theta_ch_deg in
// [0, 90): 0 is a vertical chute; at 90 deg from the vertical the chute is horizontal and throws nothing down
// (the exit speed of the chute model has no gravity term left), so no law can belong to it.
#include <array>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"

namespace stockline::core {

// Accepted values of a case's phi0_deg and theta_ch_deg (see above).
Range phi0_range_deg();
Range theta_ch_range_deg();

// The parameters of one charging case that the surfaces depend on.
struct LawCaseParams {
  double phi0_deg = 0.0;                                      // natural angle of repose, deg
  double theta_ch_deg = 0.0;                                  // chute inclination from the vertical, deg
  double depth_m = std::numeric_limits<double>::quiet_NaN();  // stock-line depth, m (NaN: not given)
};

class LawTerm {
 public:
  // Parse; std::invalid_argument with a message naming what is wrong (unknown variable, bad power, ...).
  static LawTerm parse(const std::string& text);
  // The product of the variables' powers, multiplied left to right from 1 in the order phi0, theta_ch, depth.
  double eval(const LawCaseParams& c) const;
  const std::string& text() const { return text_; }
  bool uses_depth() const { return powers_[2] > 0; }
  // Exponents of (phi0, theta_ch, depth); two terms with equal powers are the same term.
  const std::array<int, 3>& powers() const { return powers_; }
  // Names of the variables it uses.
  std::vector<std::string> variables() const;
  bool operator==(const LawTerm& o) const { return powers_ == o.powers_; }

 private:
  std::string text_;
  std::array<int, 3> powers_{0, 0, 0};
};

// The terms a file may use: 1, phi0, phi0^2, theta_ch, theta_ch^2, phi0*theta_ch, depth, depth^2.
const std::vector<std::string>& angle_law_terms();
// The variable names of the grammar, in the order of LawTerm::powers().
const std::array<const char*, 3>& term_variables();
// Parse a list; std::invalid_argument on a bad term, on two spellings of the same term or on an empty list.
std::vector<LawTerm> parse_terms(const std::vector<std::string>& texts);
std::vector<std::string> term_texts(const std::vector<LawTerm>& terms);

// The four surfaces, in this order everywhere: a_in, b_in, a_out, b_out.
inline constexpr std::array<const char*, 4> kSurfaceNames = {"a_in", "b_in", "a_out", "b_out"};

// One [[cases]] row (Table 9 layout). NaN marks an optional value that is not given.
struct AngleLawCase {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::string name;
  double phi0_deg = kNaN, theta_ch_deg = kNaN, stock_line_depth_m = kNaN;  // depth NaN: not given
  double a_in = kNaN, b_in = kNaN, a_out = kNaN, b_out = kNaN;             // Eq. 9, deg/m^2 and deg/m
  double r2_in = kNaN, r2_out = kNaN;                                      // NaN: not given
  std::string comment;  // written as comment lines above the case (e.g. standard errors)
};

// One [surfaces.NAME] table.
struct AngleLawSurface {
  std::vector<std::string> terms;  // canonical spellings (the grammar above)
  std::vector<double> coefficients;
  double r2 = std::numeric_limits<double>::quiet_NaN();  // NaN: not given
  std::string comment;
};

// A whole file.
struct AngleLawFile {
  std::string source;                                                   // free text
  double length_scale = 1.0;                                            // h_law = length_scale * h_model
  double angle_ceiling_deg = std::numeric_limits<double>::quiet_NaN();  // NaN: none
  std::vector<AngleLawCase> cases;
  std::map<std::string, AngleLawSurface> surfaces;  // keys from kSurfaceNames; all four or none
  std::string header_comment;                       // comment lines at the top of the file
};

// Read everything after `kind` from the root table (the caller may have read `kind`); reads every key and
// calls finish() on every table. ConfigError with file:line:col and the key path on a bad value, an unknown
// key, a bad term or a missing surface. At least one of [[cases]] and [surfaces] is required.
AngleLawFile parse_angle_law_file(Section& root);
// Load a file, check kind == "angle-law", read it.
AngleLawFile load_angle_law_file(const std::filesystem::path& file);
// TOML text of `law`; parse_angle_law_file reads it back unchanged (numbers in the shortest form that
// round-trips).
std::string angle_law_toml(const AngleLawFile& law);

}  // namespace stockline::core
