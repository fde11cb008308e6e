#include "stockline/fit/terms.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace stockline::fit {

const std::array<const char*, 3>& term_variables() {
  static const std::array<const char*, 3> v = {"phi0", "theta_ch", "depth"};
  return v;
}

namespace {
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}
}  // namespace

Term Term::parse(const std::string& text_in) {
  Term t;
  t.text_ = trim(text_in);
  const std::string grammar =
      " (a term is \"1\" or a product of phi0, theta_ch, depth with optional integer powers, e.g. "
      "\"phi0^2\", "
      "\"phi0*theta_ch\", \"depth\")";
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
  for (int k = 0; k < 3; ++k) {
    if (t.powers_[static_cast<std::size_t>(k)] == 0) continue;
    if (!canon.empty()) canon += "*";
    canon += term_variables()[static_cast<std::size_t>(k)];
    if (t.powers_[static_cast<std::size_t>(k)] > 1)
      canon.append("^").append(std::to_string(t.powers_[static_cast<std::size_t>(k)]));
  }
  const auto& allowed = angle_law_terms();
  if (std::find(allowed.begin(), allowed.end(), canon) == allowed.end()) {
    std::string list;
    for (const auto& a : allowed) list.append(list.empty() ? "" : ", ").append(a);
    throw std::invalid_argument("term '" + t.text_ + "' (" + canon +
                                ") is not one of the terms of the angle-law format (" + list +
                                "), so `stockline growth` could not read it");
  }
  t.text_ = canon;
  return t;
}

const std::vector<std::string>& angle_law_terms() {
  static const std::vector<std::string> t = {"1",          "phi0",          "phi0^2", "theta_ch",
                                             "theta_ch^2", "phi0*theta_ch", "depth",  "depth^2"};
  return t;
}

double Term::eval(const CaseParams& c) const {
  const double x[3] = {c.phi0_deg, c.theta_ch_deg, c.depth_m};
  double v = 1.0;
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < powers_[k]; ++i) v *= x[k];
  return v;
}

std::vector<std::string> Term::variables() const {
  std::vector<std::string> out;
  for (int k = 0; k < 3; ++k)
    if (powers_[k] > 0) out.emplace_back(term_variables()[k]);
  return out;
}

std::vector<Term> parse_terms(const std::vector<std::string>& texts) {
  std::vector<Term> out;
  for (const auto& s : texts) {
    Term t = Term::parse(s);
    for (const auto& o : out)
      if (o.powers() == t.powers())
        throw std::invalid_argument("terms '" + o.text() + "' and '" + t.text() + "' are the same term");
    out.push_back(std::move(t));
  }
  if (out.empty()) throw std::invalid_argument("a surface needs at least one term");
  return out;
}

std::vector<std::string> term_texts(const std::vector<Term>& terms) {
  std::vector<std::string> out;
  for (const auto& t : terms) out.push_back(t.text());
  return out;
}

std::vector<std::string> default_terms(const std::string& surface) {
  if (surface == "a_in" || surface == "b_in") return {"phi0^2", "phi0", "theta_ch", "1"};
  if (surface == "a_out" || surface == "b_out") return {"phi0^2", "phi0", "1"};
  throw std::invalid_argument("unknown surface '" + surface + "' (a_in, b_in, a_out, b_out)");
}

}  // namespace stockline::fit
