#include "stockline/core/angle_law_file.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "stockline/core/format.hpp"

namespace stockline::core {

Range phi0_range_deg() { return {0.0, 90.0, true, true}; }
Range theta_ch_range_deg() { return {0.0, 90.0, false, true}; }

// ---- the term grammar ----

const std::array<const char*, 3>& term_variables() {
  static const std::array<const char*, 3> v = {"phi0", "theta_ch", "depth"};
  return v;
}

const std::vector<std::string>& angle_law_terms() {
  static const std::vector<std::string> t = {"1",          "phi0",          "phi0^2", "theta_ch",
                                             "theta_ch^2", "phi0*theta_ch", "depth",  "depth^2"};
  return t;
}

namespace {
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}
}  // namespace

LawTerm LawTerm::parse(const std::string& text_in) {
  LawTerm t;
  t.text_ = trim(text_in);
  const std::string grammar =
      " (a term is \"1\" or a product of phi0, theta_ch, depth with optional integer powers, e.g. "
      "\"phi0^2\", \"phi0*theta_ch\", \"depth\")";
  if (t.text_.empty()) throw std::invalid_argument("empty term" + grammar);
  if (t.text_ == "1") return t;
  std::size_t pos = 0;
  while (pos <= t.text_.size()) {
    const auto star = t.text_.find('*', pos);
    const std::string factor =
        trim(t.text_.substr(pos, star == std::string::npos ? std::string::npos : star - pos));
    std::string var = factor;
    int power = 1;
    if (const auto caret = factor.find('^'); caret != std::string::npos) {
      var = trim(factor.substr(0, caret));
      const std::string p = trim(factor.substr(caret + 1));
      if (p.size() != 1 || p[0] < '1' || p[0] > '4')
        throw std::invalid_argument("term '" + t.text_ + "': power '" + p + "' must be an integer 1..4" +
                                    grammar);
      power = p[0] - '0';
    }
    std::size_t k = 0;
    while (k < 3 && var != term_variables()[k]) ++k;
    if (k == 3)
      throw std::invalid_argument("term '" + t.text_ + "': unknown variable '" + var + "'" + grammar);
    t.powers_[k] += power;
    if (star == std::string::npos) break;
    pos = star + 1;
  }
  // Canonical spelling: variables in the order phi0, theta_ch, depth, powers as ^n.
  std::string canon;
  for (std::size_t k = 0; k < 3; ++k) {
    if (t.powers_[k] == 0) continue;
    if (!canon.empty()) canon += "*";
    canon += term_variables()[k];
    if (t.powers_[k] > 1) canon.append("^").append(std::to_string(t.powers_[k]));
  }
  const auto& allowed = angle_law_terms();
  if (std::find(allowed.begin(), allowed.end(), canon) == allowed.end()) {
    std::string list;
    for (const auto& a : allowed) list.append(list.empty() ? "" : ", ").append(a);
    throw std::invalid_argument("term '" + t.text_ + "' (" + canon +
                                ") is not one of the terms of the angle-law format (" + list + ")");
  }
  t.text_ = canon;
  return t;
}

double LawTerm::eval(const LawCaseParams& c) const {
  const double x[3] = {c.phi0_deg, c.theta_ch_deg, c.depth_m};
  double v = 1.0;
  for (std::size_t k = 0; k < 3; ++k)
    for (int i = 0; i < powers_[k]; ++i) v *= x[k];
  return v;
}

std::vector<std::string> LawTerm::variables() const {
  std::vector<std::string> out;
  for (std::size_t k = 0; k < 3; ++k)
    if (powers_[k] > 0) out.emplace_back(term_variables()[k]);
  return out;
}

std::vector<LawTerm> parse_terms(const std::vector<std::string>& texts) {
  std::vector<LawTerm> out;
  for (const auto& s : texts) {
    LawTerm t = LawTerm::parse(s);
    for (const auto& o : out)
      if (o == t)
        throw std::invalid_argument("terms '" + o.text() + "' and '" + t.text() + "' are the same term");
    out.push_back(std::move(t));
  }
  if (out.empty()) throw std::invalid_argument("a surface needs at least one term");
  return out;
}

std::vector<std::string> term_texts(const std::vector<LawTerm>& terms) {
  std::vector<std::string> out;
  for (const auto& t : terms) out.push_back(t.text());
  return out;
}

// ---- the reader ----

namespace {

AngleLawSurface parse_surface(Section& s) {
  AngleLawSurface ls;
  std::string known;
  for (const auto& n : angle_law_terms()) known += (known.empty() ? "\"" : ", \"") + n + "\"";
  ls.terms = s.strings_or("terms", {}, "terms of the surface: " + known);
  if (ls.terms.empty())
    s.fail("terms", "missing or empty list of terms; expected e.g. [\"phi0^2\", \"phi0\", \"1\"]");
  try {
    const auto parsed = parse_terms(ls.terms);
    for (std::size_t k = 0; k < parsed.size(); ++k)
      if (parsed[k].text() != ls.terms[k])
        s.fail("terms", "term \"" + ls.terms[k] + "\" must be spelt \"" + parsed[k].text() + "\"");
  } catch (const std::invalid_argument& e) {
    s.fail("terms", e.what());
  }
  ls.coefficients = s.numbers("coefficients", Range::any(), ls.terms.size(), ls.terms.size(),
                              "coefficient of each term, same order and length as `terms`");
  if (s.has("r2")) ls.r2 = s.number("r2", Range::closed(-1e9, 1.0), "R^2 of the surface fit");
  s.finish();
  return ls;
}

}  // namespace

AngleLawFile parse_angle_law_file(Section& root) {
  AngleLawFile law;
  law.source = root.string_or("source", "", "where the coefficients come from (free text)");
  law.length_scale = root.number_or("length_scale", 1.0, Range::positive(),
                                    "h_law = length_scale * h_model (15 for the paper's 1/15 furnace)");
  if (root.has("angle_ceiling_deg"))
    law.angle_ceiling_deg = root.number("angle_ceiling_deg", Range::open_closed(0.0, 90.0),
                                        "no predicted repose angle above this, deg");
  for (auto& s : root.tables("cases", 0, "per-case coefficients of Eq. 9 (Table 9 layout)")) {
    AngleLawCase c;
    c.name = s.string("name", "case name, e.g. NA-1");
    for (const auto& o : law.cases)
      if (o.name == c.name) s.fail("name", "case name \"" + c.name + "\" appears twice");
    c.phi0_deg = s.number("phi0_deg", phi0_range_deg(), "natural angle of repose, deg");
    c.theta_ch_deg =
        s.number("theta_ch_deg", theta_ch_range_deg(), "chute inclination from the vertical, deg");
    if (s.has("stock_line_depth_m"))
      c.stock_line_depth_m = s.number("stock_line_depth_m", Range::positive(), "stock-line depth D_st, m");
    c.a_in = s.number("a_in", Range::any(), "inner flank, quadratic coefficient of Eq. 9, deg/m^2");
    c.b_in = s.number("b_in", Range::any(), "inner flank, linear coefficient of Eq. 9, deg/m");
    c.a_out = s.number("a_out", Range::any(), "outer flank, quadratic coefficient of Eq. 9, deg/m^2");
    c.b_out = s.number("b_out", Range::any(), "outer flank, linear coefficient of Eq. 9, deg/m");
    if (s.has("r2_in")) c.r2_in = s.number("r2_in", Range::closed(-1e9, 1.0), "R^2 of the inner fit");
    if (s.has("r2_out")) c.r2_out = s.number("r2_out", Range::closed(-1e9, 1.0), "R^2 of the outer fit");
    s.finish();
    law.cases.push_back(std::move(c));
  }
  Section surf = root.table_or_empty("surfaces", "coefficient surfaces (Eq. 10-13)");
  int given = 0;
  const char* missing = nullptr;
  for (const char* name : kSurfaceNames) {
    if (!surf.has(name)) {
      if (!missing) missing = name;
      continue;
    }
    ++given;
    Section s = surf.table(name, "one coefficient surface (Eq. 10-13): sum_k coefficients[k] * terms[k]");
    law.surfaces[name] = parse_surface(s);
  }
  if (given != 0 && given != 4)
    surf.fail(missing, "missing: give all four surfaces (a_in, b_in, a_out, b_out) or none; found " +
                           std::to_string(given));
  surf.finish();
  if (law.cases.empty() && law.surfaces.empty())
    root.fail(
        "",
        "an angle-law file needs [[cases]] or [surfaces] (or both) with the coefficients of Eq. 9, found "
        "neither");
  root.finish();
  return law;
}

AngleLawFile load_angle_law_file(const std::filesystem::path& file) {
  Config cfg = Config::load_file(file);
  Section root = cfg.root();
  root.choice("kind", {"angle-law"}, "what this file describes");
  return parse_angle_law_file(root);
}

// ---- the writer ----

namespace {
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
std::string num(double v) { return format_toml_float(v); }
}  // namespace

std::string angle_law_toml(const AngleLawFile& law) {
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

}  // namespace stockline::core
