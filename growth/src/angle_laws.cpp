#include "stockline/growth/angle_laws.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stockline::growth {

const std::vector<std::string>& surface_term_names() {
  static const std::vector<std::string> names = {"1",          "phi0",          "phi0^2", "theta_ch",
                                                 "theta_ch^2", "phi0*theta_ch", "depth",  "depth^2"};
  return names;
}

std::string term_name(SurfaceTerm t) { return surface_term_names()[static_cast<std::size_t>(t)]; }

double term_value(SurfaceTerm t, const CaseParameters& p) {
  switch (t) {
    case SurfaceTerm::kOne:
      return 1.0;
    case SurfaceTerm::kPhi0:
      return p.phi0_deg;
    case SurfaceTerm::kPhi0Sq:
      return p.phi0_deg * p.phi0_deg;
    case SurfaceTerm::kTheta:
      return p.theta_ch_deg;
    case SurfaceTerm::kThetaSq:
      return p.theta_ch_deg * p.theta_ch_deg;
    case SurfaceTerm::kPhi0Theta:
      return p.phi0_deg * p.theta_ch_deg;
    case SurfaceTerm::kDepth:
      return p.stock_line_depth_m;
    case SurfaceTerm::kDepthSq:
      return p.stock_line_depth_m * p.stock_line_depth_m;
  }
  return 0.0;
}

double CoefficientSurface::evaluate(const CaseParameters& p) const {
  double s = 0.0;
  for (std::size_t i = 0; i < terms.size(); ++i) s += coefficients[i] * term_value(terms[i], p);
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

CoefficientSurface parse_surface(core::Section& s) {
  CoefficientSurface out;
  const std::vector<std::string> terms = s.strings_or("terms", {},
                                                      "terms of the surface (\"1\", \"phi0\", \"phi0^2\", "
                                                      "\"theta_ch\", \"theta_ch^2\", \"phi0*theta_ch\", "
                                                      "\"depth\", \"depth^2\")");
  if (terms.empty())
    s.fail("terms", "missing or empty list of terms; expected e.g. [\"phi0^2\", \"phi0\", \"1\"]");
  const auto& names = surface_term_names();
  for (std::size_t i = 0; i < terms.size(); ++i) {
    auto it = std::find(names.begin(), names.end(), terms[i]);
    if (it == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + ("\"" + n + "\"");
      s.fail("terms", "unknown term \"" + terms[i] + "\"; known terms: " + known);
    }
    const auto t = static_cast<SurfaceTerm>(it - names.begin());
    if (std::find(out.terms.begin(), out.terms.end(), t) != out.terms.end())
      s.fail("terms", "term \"" + terms[i] + "\" appears twice");
    out.terms.push_back(t);
  }
  out.coefficients = s.numbers("coefficients", core::Range::any(), terms.size(), terms.size(),
                               "coefficient of each term, same order and length as `terms`");
  if (s.has("r2"))
    out.r2 =
        s.number("r2", core::Range::closed(-1e9, 1.0), "coefficient of determination of the surface fit");
  s.finish();
  return out;
}

}  // namespace

AngleLawFile parse_angle_law(core::Section& root) {
  AngleLawFile f;
  f.source = root.string_or("source", "", "where the coefficients come from (free text)");
  f.length_scale = root.number_or("length_scale", 1.0, core::Range::positive(),
                                  "h_law = length_scale * h_model (15 for the paper's 1/15 furnace)");
  if (root.has("angle_ceiling_deg"))
    f.angle_ceiling_deg = root.number("angle_ceiling_deg", core::Range::open_closed(0.0, 90.0),
                                      "no predicted repose angle above this [deg]");

  auto cases = root.tables("cases", 0, "per-case coefficients of Eq. 9 (Table 9 layout)");
  for (auto& c : cases) {
    AngleLawCase k;
    k.name = c.string("name", "case name, e.g. NA-1");
    if (f.find_case(k.name)) c.fail("name", "case \"" + k.name + "\" appears twice");
    k.phi0_deg = c.number("phi0_deg", core::Range{0.0, 90.0, true, true}, "natural repose angle [deg]");
    k.theta_ch_deg = c.number("theta_ch_deg", core::Range{0.0, 90.0, false, true},
                              "chute inclination from the vertical [deg]");
    if (c.has("stock_line_depth_m"))
      k.stock_line_depth_m =
          c.number("stock_line_depth_m", core::Range::positive(), "stock-line depth D_st [m]");
    k.laws.inner.a = c.number("a_in", core::Range::any(), "quadratic coefficient of the inner law [deg/m^2]");
    k.laws.inner.b = c.number("b_in", core::Range::any(), "linear coefficient of the inner law [deg/m]");
    k.laws.outer.a =
        c.number("a_out", core::Range::any(), "quadratic coefficient of the outer law [deg/m^2]");
    k.laws.outer.b = c.number("b_out", core::Range::any(), "linear coefficient of the outer law [deg/m]");
    if (c.has("r2_in")) k.r2_in = c.number("r2_in", core::Range::closed(-1e9, 1.0), "R^2 of the inner fit");
    if (c.has("r2_out"))
      k.r2_out = c.number("r2_out", core::Range::closed(-1e9, 1.0), "R^2 of the outer fit");
    c.finish();
    f.cases.push_back(std::move(k));
  }

  if (root.has("surfaces")) {
    core::Section s = root.table("surfaces", "coefficient surfaces of Eq. 10-13");
    CoefficientSurfaces cs;
    core::Section a_in = s.table("a_in", "surface of a_in (Eq. 10)");
    cs.a_in = parse_surface(a_in);
    core::Section b_in = s.table("b_in", "surface of b_in (Eq. 11)");
    cs.b_in = parse_surface(b_in);
    core::Section a_out = s.table("a_out", "surface of a_out (Eq. 12)");
    cs.a_out = parse_surface(a_out);
    core::Section b_out = s.table("b_out", "surface of b_out (Eq. 13)");
    cs.b_out = parse_surface(b_out);
    s.finish();
    f.surfaces = std::move(cs);
  } else {
    root.table_or_empty("surfaces", "coefficient surfaces of Eq. 10-13");
  }
  if (f.cases.empty() && !f.surfaces)
    root.fail("",
              "an angle-law file needs per-case coefficients [[cases]] or coefficient surfaces [surfaces], "
              "found neither");
  root.finish();
  return f;
}

AngleLawFile read_angle_law_file(const std::filesystem::path& file) {
  core::Config cfg = core::Config::load_file(file);
  core::Section root = cfg.root();
  root.choice("kind", {"angle-law"}, "what this file describes");
  return parse_angle_law(root);
}

}  // namespace stockline::growth
