#pragma once
// `stockline refit`: per-case fits (Eq. 9), coefficient surfaces (Eq. 10-13), the joint fit, and their
// outputs: a Table-9-shaped text table, the angle-law file, the HDF5 report (kind "refit") and a JSON
// summary.
#include <array>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stockline/core/store.hpp"
#include "stockline/fit/angle_law.hpp"
#include "stockline/fit/inputs.hpp"
#include "stockline/fit/models.hpp"

namespace stockline::fit {

struct RefitOptions {
  // Terms per surface (kSurfaceNames order); default: the paper's (terms.hpp default_terms).
  std::array<std::vector<Term>, 4> terms = default_surface_terms();
  LossSpec loss;        // robust loss of the per-case and joint fits (the surfaces are plain LSQ)
  double level = 0.95;  // confidence level of the printed intervals
  // Surfaces: "auto" (default) fits them when there are more cases than terms in every surface and
  // otherwise skips them with a note (e.g. a single charging file); "on" makes too few cases an error;
  // "off": per-case fits only. Collinear cases are an error in "auto" and "on".
  std::string surfaces = "auto";
  bool joint = true;                         // false: skip the joint fit
  std::string write_surfaces = "two-stage";  // which surfaces go into the angle-law file: two-stage | joint
  // Length scale written to the angle-law file; NaN: from the HDF5 inputs, else 1 (resolve_length_scale).
  double length_scale = std::numeric_limits<double>::quiet_NaN();
  static std::array<std::vector<Term>, 4> default_surface_terms();
};

struct CaseFit {
  FlankFit flank[2];
};

struct RefitResult {
  std::vector<CaseData> cases;
  std::vector<CaseFit> fits;
  bool have_surfaces = false, have_joint = false;
  std::string surfaces_note;           // why the surfaces were skipped ("auto"), empty otherwise
  std::array<SurfaceFit, 4> surfaces;  // kSurfaceNames order
  std::array<JointFit, 2> joint;       // kInner, kOuter
  // Per flank: residuals of every point against the two-stage surfaces (deg), [case][point], and RMS.
  std::array<std::vector<std::vector<double>>, 2> two_stage_residuals;
  std::array<double, 2> two_stage_rms{0.0, 0.0}, two_stage_r2{0.0, 0.0};
  double length_scale = 1.0;
  RefitOptions options;
  double fit_seconds = 0.0;
};

// Fit everything. InputError on unidentifiable fits (see models.hpp).
RefitResult refit(std::vector<CaseData> cases, const RefitOptions& options);

// The length scale to write: from the HDF5 inputs (they must agree), else `cli_value` (NaN: 1.0).
// InputError if the inputs disagree with each other or with a given cli_value.
double resolve_length_scale(const std::vector<CaseData>& cases, double cli_value);

// Text: per-case table shaped like the paper's Table 9 (with standard errors), the surfaces, the joint fit
// and the two-stage vs joint comparison.
std::string format_report(const RefitResult& r);

// The angle-law file contents: per-case coefficients, and the surfaces chosen by options.write_surfaces.
AngleLaw to_angle_law(const RefitResult& r, const std::string& source);

// HDF5 report (kind "refit", docs/hdf5-layout.md).
void write_report(const std::filesystem::path& file, const RefitResult& r, const core::Provenance& prov,
                  const std::string& coeff_file);

nlohmann::json summary_json(const RefitResult& r);

}  // namespace stockline::fit
