#pragma once
// Terms of the coefficient surfaces (Eq. 10-13 of Wu et al. 2024): each surface is sum_k c_k * term_k(case),
// where a term is a monomial in the case parameters, written as in docs/angle-law-format.md:
//
//   term     := "1" | factor ( "*" factor )*
//   factor   := variable ( "^" integer )?          integer 1..4
//   variable := "phi0"      natural angle of repose, deg
//             | "theta_ch"  chute inclination from the vertical, deg
//             | "depth"     stock-line depth D_st, m
//
// e.g. "phi0^2", "phi0*theta_ch", "depth". A parsed term is spelt canonically (variables in the order phi0,
// theta_ch, depth; "theta_ch*phi0" becomes "phi0*theta_ch") and must be one of the terms the angle-law
// format lists (angle_law_terms(): 1, phi0, phi0^2, theta_ch, theta_ch^2, phi0*theta_ch, depth, depth^2), so
// that every file refit writes can be read by `stockline growth`. The set of terms of a surface is data (a
// CLI option or the angle-law file), so a stock-line-depth term needs no code change.
#include <array>
#include <limits>
#include <string>
#include <vector>

namespace stockline::fit {

// The parameters of one charging case that the surfaces depend on.
struct CaseParams {
  double phi0_deg = 0.0;                                      // natural angle of repose, deg
  double theta_ch_deg = 0.0;                                  // chute inclination from the vertical, deg
  double depth_m = std::numeric_limits<double>::quiet_NaN();  // stock-line depth, m (NaN: not given)
};

class Term {
 public:
  // Parse; std::invalid_argument with a message naming what is wrong (unknown variable, bad power, ...).
  static Term parse(const std::string& text);
  double eval(const CaseParams& c) const;
  const std::string& text() const { return text_; }
  bool uses_depth() const { return powers_[2] > 0; }
  // Exponents of (phi0, theta_ch, depth); two terms with equal powers are the same term.
  const std::array<int, 3>& powers() const { return powers_; }
  // Names of the variables it uses.
  std::vector<std::string> variables() const;

 private:
  std::string text_;
  std::array<int, 3> powers_{0, 0, 0};
};

// The terms of docs/angle-law-format.md (the spelling growth/'s reader accepts).
const std::vector<std::string>& angle_law_terms();

// The variable names of the grammar, in the order of Term::powers().
const std::array<const char*, 3>& term_variables();

// Parse a list; std::invalid_argument on a bad term or on two spellings of the same term.
std::vector<Term> parse_terms(const std::vector<std::string>& texts);
std::vector<std::string> term_texts(const std::vector<Term>& terms);

// The four surfaces, in this order everywhere: a_in, b_in, a_out, b_out.
inline constexpr std::array<const char*, 4> kSurfaceNames = {"a_in", "b_in", "a_out", "b_out"};
// The paper's term sets: Eq. 10-11 (inner: phi0^2, phi0, theta_ch, 1) and Eq. 12-13 (outer: phi0^2, phi0, 1).
std::vector<std::string> default_terms(const std::string& surface);

}  // namespace stockline::fit
