#pragma once
// Angle-height laws of the repose angles (Wu et al., Processes 2024, Eq. 9-13) in the form the growth model
// evaluates them. The file (`kind = "angle-law"`, docs/angle-law-format.md), its reader and the term grammar
// are core's (stockline/core/angle_law_file.hpp); this header converts what that reader returns.
//
//   phi(h) = a h^2 + b h          (Eq. 9; phi in degrees, h = packing height in metres *at the law's scale*)
//   a, b   = sum_k c_k * term_k   (Eq. 10-13; terms of phi0 [deg], theta_ch [deg], stock-line depth [m])
//
// The published quadratics have a < 0 < b, so they rise to a vertex at h* = -b / (2a) and fall beyond it;
// QuadraticLaw::angle_deg clamps at the vertex (phi(h) = phi(h*) for h > h*) and at an optional ceiling.
// Heights given to the laws are at the law's length scale: h_law = length_scale * h_model (the paper's laws
// are in full-scale metres for a 1/15 model, so length_scale = 15 there).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "stockline/core/angle_law_file.hpp"
#include "stockline/core/config.hpp"

namespace stockline::growth {

// The case parameters the coefficient surfaces depend on.
struct CaseParameters {
  double phi0_deg = 0.0;            // natural repose angle of the material [deg]
  double theta_ch_deg = 0.0;        // chute inclination from the vertical [deg]
  double stock_line_depth_m = 0.0;  // stock-line depth D_st at the law's scale [m]
};

// a or b as a linear combination of terms (Eq. 10-13; the terms of core's grammar).
struct CoefficientSurface {
  std::vector<core::LawTerm> terms;
  std::vector<double> coefficients;  // same length as terms
  std::optional<double> r2;          // goodness of fit as published/fitted (informational)
  double evaluate(const CaseParameters& p) const;
};

// phi = a h^2 + b h (Eq. 9), in degrees, h in metres at the law's scale.
struct QuadraticLaw {
  double a = 0.0;  // deg / m^2
  double b = 0.0;  // deg / m
  // Height of the vertex h* = -b / (2a) when the law has a maximum at positive h (a < 0 < b); +inf otherwise.
  double vertex_height() const;
  // The raw quadratic a h^2 + b h (no clamping).
  double raw_deg(double h_law) const { return (a * h_law + b) * h_law; }
  // phi(min(h, h*)), then min(., ceiling_deg). h_law < 0 is treated as 0.
  double angle_deg(double h_law, double ceiling_deg) const;
};

// The inner and outer laws of one case.
struct InOutLaws {
  QuadraticLaw inner;
  QuadraticLaw outer;
};

// One row of the per-case table (Table 9 layout).
struct AngleLawCase {
  std::string name;
  double phi0_deg = 0.0;
  double theta_ch_deg = 0.0;
  std::optional<double> stock_line_depth_m;
  InOutLaws laws;
  std::optional<double> r2_in, r2_out;
};

// The four coefficient surfaces a_in, b_in, a_out, b_out (all four present together).
struct CoefficientSurfaces {
  CoefficientSurface a_in, b_in, a_out, b_out;
  InOutLaws evaluate(const CaseParameters& p) const;
};

// A whole angle-law file.
struct AngleLawFile {
  std::string source;                       // free text (where the numbers come from)
  double length_scale = 1.0;                // h_law = length_scale * h_model; default 1
  std::optional<double> angle_ceiling_deg;  // no predicted angle above this (optional)
  std::vector<AngleLawCase> cases;          // may be empty when surfaces are given
  std::optional<CoefficientSurfaces> surfaces;

  // The case named `name`; nullptr if absent.
  const AngleLawCase* find_case(const std::string& name) const;
  // The laws of the case with these parameters (phi0 and theta_ch within 1e-9 deg, and depth when both
  // give one); nullptr if none matches.
  const AngleLawCase* match_case(const CaseParameters& p) const;
};

// The laws of a file as core's reader returns it.
AngleLawFile angle_laws_of(const core::AngleLawFile& file);

// core::parse_angle_law_file (strict: ConfigError with file:line:col), converted.
AngleLawFile parse_angle_law(core::Section& root);

// core::load_angle_law_file (checks `kind = "angle-law"`), converted.
AngleLawFile read_angle_law_file(const std::filesystem::path& file);

}  // namespace stockline::growth
