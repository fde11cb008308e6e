#include "stockline/fit/angle_law.hpp"

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "stockline/fit/terms.hpp"

namespace stockline::fit {

AngleLaw read_angle_law(core::Section& root) {
  AngleLaw law;
  law.source = root.string_or("source", "", "where the coefficients come from (free text)");
  law.length_scale = root.number_or("length_scale", 1.0, core::Range::positive(),
                                    "h_law = length_scale * h_model (15 for the paper's 1/15 furnace)");
  if (root.has("angle_ceiling_deg"))
    law.angle_ceiling_deg = root.number("angle_ceiling_deg", core::Range::open_closed(0.0, 90.0),
                                        "no predicted repose angle above this, deg");
  if (root.has("cases")) {
    for (auto& s : root.tables("cases", 1, "per-case coefficients of Eq. 9")) {
      LawCase c;
      c.name = s.string("name", "case name");
      c.phi0_deg = s.number("phi0_deg", core::Range::open_closed(0.0, 90.0), "natural angle of repose, deg");
      c.theta_ch_deg = s.number("theta_ch_deg", core::Range::closed(0.0, 90.0), "chute inclination, deg");
      if (s.has("stock_line_depth_m"))
        c.stock_line_depth_m = s.number("stock_line_depth_m", core::Range::positive(), "stock-line depth, m");
      c.a_in = s.number("a_in", core::Range::any(), "inner flank, quadratic coefficient of Eq. 9, deg/m^2");
      c.b_in = s.number("b_in", core::Range::any(), "inner flank, linear coefficient of Eq. 9, deg/m");
      c.a_out = s.number("a_out", core::Range::any(), "outer flank, quadratic coefficient of Eq. 9, deg/m^2");
      c.b_out = s.number("b_out", core::Range::any(), "outer flank, linear coefficient of Eq. 9, deg/m");
      if (s.has("r2_in")) c.r2_in = s.number("r2_in", core::Range::closed(-1e9, 1.0), "R^2 of the inner fit");
      if (s.has("r2_out"))
        c.r2_out = s.number("r2_out", core::Range::closed(-1e9, 1.0), "R^2 of the outer fit");
      s.finish();
      for (const auto& o : law.cases)
        if (o.name == c.name) s.fail("name", "case name '" + c.name + "' appears twice");
      law.cases.push_back(std::move(c));
    }
  }
  core::Section surf = root.table_or_empty("surfaces", "coefficient surfaces (Eq. 10-13)");
  int given = 0;
  for (const char* name : kSurfaceNames) {
    if (!surf.has(name)) continue;
    ++given;
    core::Section s = surf.table(name, "one coefficient surface: sum_k coefficients[k] * terms[k]");
    LawSurface ls;
    ls.terms =
        s.strings_or("terms", {}, "terms: \"1\", \"phi0\", \"phi0^2\", \"theta_ch\", \"depth\", products");
    if (ls.terms.empty()) s.fail("terms", "required: a non-empty list of terms");
    try {
      const auto parsed = parse_terms(ls.terms);
      for (std::size_t k = 0; k < parsed.size(); ++k)
        if (parsed[k].text() != ls.terms[k])
          s.fail("terms", "term \"" + ls.terms[k] + "\" must be spelt \"" + parsed[k].text() + "\"");
    } catch (const std::invalid_argument& e) {
      s.fail("terms", e.what());
    }
    ls.coefficients = s.numbers("coefficients", core::Range::any(), 1, 64, "one coefficient per term");
    if (ls.coefficients.size() != ls.terms.size())
      s.fail("coefficients", std::to_string(ls.coefficients.size()) + " coefficients for " +
                                 std::to_string(ls.terms.size()) + " terms");
    if (s.has("r2")) ls.r2 = s.number("r2", core::Range::closed(-1e9, 1.0), "R^2 of the surface fit");
    s.finish();
    law.surfaces[name] = std::move(ls);
  }
  if (given != 0 && given != 4)
    surf.fail("",
              "give all four surfaces (a_in, b_in, a_out, b_out) or none; found " + std::to_string(given));
  surf.finish();
  if (law.cases.empty() && law.surfaces.empty())
    root.fail("", "an angle law needs [[cases]] or [surfaces] (or both)");
  root.finish();
  return law;
}

AngleLaw load_angle_law(const std::filesystem::path& file) {
  core::Config cfg = core::Config::load_file(file);
  core::Section root = cfg.root();
  root.choice("kind", {"angle-law"}, "what this file describes");
  return read_angle_law(root);
}

namespace {
std::string num(double v) {
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip representation
  std::string s(buf, p);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}
void comment_lines(std::ostringstream& os, const std::string& text) {
  if (text.empty()) return;
  std::istringstream is(text);
  std::string line;
  while (std::getline(is, line)) os << "# " << line << "\n";
}
}  // namespace

std::string angle_law_toml(const AngleLaw& law) {
  std::ostringstream os;
  comment_lines(os, law.header_comment);
  os << "kind = \"angle-law\"\n";
  os << "source = " << quoted(law.source) << "\n";
  os << "length_scale = " << num(law.length_scale) << "\n";
  if (!std::isnan(law.angle_ceiling_deg)) os << "angle_ceiling_deg = " << num(law.angle_ceiling_deg) << "\n";
  for (const auto& c : law.cases) {
    os << "\n";
    comment_lines(os, c.comment);
    os << "[[cases]]\nname = " << quoted(c.name) << "\nphi0_deg = " << num(c.phi0_deg)
       << "\ntheta_ch_deg = " << num(c.theta_ch_deg) << "\n";
    if (!std::isnan(c.stock_line_depth_m)) os << "stock_line_depth_m = " << num(c.stock_line_depth_m) << "\n";
    os << "a_in = " << num(c.a_in) << "\nb_in = " << num(c.b_in) << "\na_out = " << num(c.a_out)
       << "\nb_out = " << num(c.b_out) << "\n";
    if (!std::isnan(c.r2_in)) os << "r2_in = " << num(c.r2_in) << "\n";
    if (!std::isnan(c.r2_out)) os << "r2_out = " << num(c.r2_out) << "\n";
  }
  for (const char* name : kSurfaceNames) {
    auto it = law.surfaces.find(name);
    if (it == law.surfaces.end()) continue;
    const auto& s = it->second;
    os << "\n";
    comment_lines(os, s.comment);
    os << "[surfaces." << name << "]\nterms = [";
    for (std::size_t k = 0; k < s.terms.size(); ++k) os << (k ? ", " : "") << quoted(s.terms[k]);
    os << "]\ncoefficients = [";
    for (std::size_t k = 0; k < s.coefficients.size(); ++k) os << (k ? ", " : "") << num(s.coefficients[k]);
    os << "]\n";
    if (!std::isnan(s.r2)) os << "r2 = " << num(s.r2) << "\n";
  }
  return os.str();
}

}  // namespace stockline::fit
