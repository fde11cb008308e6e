#include "stockline/growth/angle_laws.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stockline::growth {

double CoefficientSurface::evaluate(const CaseParameters& p) const {
  const core::LawCaseParams v{p.phi0_deg, p.theta_ch_deg, p.stock_line_depth_m};
  double s = 0.0;
  for (std::size_t i = 0; i < terms.size(); ++i) s += coefficients[i] * terms[i].eval(v);
  return s;
}

double QuadraticLaw::vertex_height() const {
  if (a < 0.0 && b > 0.0) return -b / (2.0 * a);
  return std::numeric_limits<double>::infinity();
}

double QuadraticLaw::angle_deg(double h_law, double ceiling_deg) const {
  const double h = std::min(std::max(h_law, 0.0), vertex_height());
  return std::min(raw_deg(h), ceiling_deg);
}

InOutLaws CoefficientSurfaces::evaluate(const CaseParameters& p) const {
  return {{a_in.evaluate(p), b_in.evaluate(p)}, {a_out.evaluate(p), b_out.evaluate(p)}};
}

const AngleLawCase* AngleLawFile::find_case(const std::string& name) const {
  for (const auto& c : cases)
    if (c.name == name) return &c;
  return nullptr;
}

const AngleLawCase* AngleLawFile::match_case(const CaseParameters& p) const {
  for (const auto& c : cases) {
    if (std::abs(c.phi0_deg - p.phi0_deg) > 1e-9 || std::abs(c.theta_ch_deg - p.theta_ch_deg) > 1e-9)
      continue;
    if (c.stock_line_depth_m && std::abs(*c.stock_line_depth_m - p.stock_line_depth_m) > 1e-9) continue;
    return &c;
  }
  return nullptr;
}

namespace {
std::optional<double> given(double v) { return std::isnan(v) ? std::nullopt : std::optional<double>(v); }

CoefficientSurface surface_of(const core::AngleLawSurface& s) {
  return {core::parse_terms(s.terms), s.coefficients, given(s.r2)};
}
}  // namespace

AngleLawFile angle_laws_of(const core::AngleLawFile& file) {
  AngleLawFile f;
  f.source = file.source;
  f.length_scale = file.length_scale;
  f.angle_ceiling_deg = given(file.angle_ceiling_deg);
  for (const auto& c : file.cases) {
    AngleLawCase k;
    k.name = c.name;
    k.phi0_deg = c.phi0_deg;
    k.theta_ch_deg = c.theta_ch_deg;
    k.stock_line_depth_m = given(c.stock_line_depth_m);
    k.laws = {{c.a_in, c.b_in}, {c.a_out, c.b_out}};
    k.r2_in = given(c.r2_in);
    k.r2_out = given(c.r2_out);
    f.cases.push_back(std::move(k));
  }
  if (!file.surfaces.empty()) {
    CoefficientSurfaces cs;
    cs.a_in = surface_of(file.surfaces.at("a_in"));
    cs.b_in = surface_of(file.surfaces.at("b_in"));
    cs.a_out = surface_of(file.surfaces.at("a_out"));
    cs.b_out = surface_of(file.surfaces.at("b_out"));
    f.surfaces = std::move(cs);
  }
  return f;
}

AngleLawFile parse_angle_law(core::Section& root) { return angle_laws_of(core::parse_angle_law_file(root)); }

AngleLawFile read_angle_law_file(const std::filesystem::path& file) {
  return angle_laws_of(core::load_angle_law_file(file));
}

}  // namespace stockline::growth
