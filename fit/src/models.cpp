#include "stockline/fit/models.hpp"

#include <cmath>
#include <set>
#include <sstream>

#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"

namespace stockline::fit {

using core::InputError;

namespace {
std::string fmtg(double v, int prec = 6) { return core::format_g(v, prec); }
std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}
}  // namespace

std::string explain_unidentifiable(const std::string& what, const std::vector<std::string>& names,
                                   const Identifiability& id) {
  std::ostringstream os;
  os << what << " is not identifiable: its design matrix (" << id.rows << " rows x " << id.cols
     << " columns) has rank " << id.rank << " < " << id.cols;
  if (std::isfinite(id.condition)) os << " (condition number " << fmtg(id.condition, 3) << ")";
  for (const auto& nd : id.null_directions) {
    std::vector<std::string> cols;
    for (auto j : nd.columns) cols.push_back(names.at(j));
    if (cols.size() == 1)
      os << "; column " << cols[0] << " is zero on every row";
    else
      os << "; the columns " << join(cols)
         << " cannot be separated (a combination of them is the same on every row)";
  }
  return os.str();
}

FlankFit fit_flank(const CaseData& c, Flank f, const LossSpec& loss) {
  const auto& pts = c.flank[f];
  const std::string what = "case " + c.name + " (" + c.where + "), " + kFlankNames[f] + " flank";
  const auto n = static_cast<Eigen::Index>(pts.size());
  if (n < 3)
    throw InputError(
        what + ": " + std::to_string(n) +
        " point(s); Eq. 9 has 2 parameters (a, b), so at least 3 points are needed (one more than "
        "parameters, for R^2 and the standard errors)");
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd y(n), w(n);
  bool weighted = false;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& p = pts[static_cast<std::size_t>(i)];
    X(i, 0) = p.h_m * p.h_m;
    X(i, 1) = p.h_m;
    y(i) = p.phi_deg;
    w(i) = p.weight;
    weighted |= p.weight != 1.0;
  }
  const Identifiability id = check_design(X);
  if (!id.ok()) {
    std::set<double> hs;
    for (const auto& p : pts)
      if (p.h_m > 0.0) hs.insert(p.h_m);
    throw InputError(what + ": a and b cannot be separated: the heights take " + std::to_string(hs.size()) +
                     " distinct non-zero value(s); Eq. 9 needs at least 2");
  }
  const LsqResult r = solve_linear(X, y, weighted ? w : Eigen::VectorXd(), loss);
  FlankFit out;
  out.a = r.params(0);
  out.b = r.params(1);
  out.se_a = r.stderr_(0);
  out.se_b = r.stderr_(1);
  out.cov_ab = r.covariance(0, 1);
  out.r2 = r.r2;
  out.n = static_cast<int>(n);
  out.dof = r.dof;
  out.converged = r.converged;
  out.fitted.assign(r.fitted.data(), r.fitted.data() + n);
  out.residuals.assign(r.residuals.data(), r.residuals.data() + n);
  out.rms = std::sqrt(r.residuals.squaredNorm() / static_cast<double>(n));
  return out;
}

double eval_surface(const std::vector<Term>& terms, const Eigen::VectorXd& coef, const CaseParams& c) {
  double v = 0.0;
  for (std::size_t k = 0; k < terms.size(); ++k) v += coef(static_cast<Eigen::Index>(k)) * terms[k].eval(c);
  return v;
}

namespace {
// Depth terms need the depth of every case.
void check_depth(const std::string& what, const std::vector<Term>& terms,
                 const std::vector<CaseData>& cases) {
  for (const auto& t : terms) {
    if (!t.uses_depth()) continue;
    for (const auto& c : cases)
      if (std::isnan(c.params.depth_m))
        throw InputError(what + ": term '" + t.text() + "' needs the stock-line depth, but case " + c.name +
                         " (" + c.where +
                         ") has none (CSV column depth_m, HDF5 attribute stock_line_depth_m)");
  }
}

// Which of the variables used by the involved terms are constant over the cases (the usual reason).
std::string constant_variables(const std::vector<Term>& terms, const Identifiability& id,
                               const std::vector<CaseData>& cases, std::size_t offset = 0) {
  std::set<int> vars;
  for (const auto& nd : id.null_directions)
    for (auto j : nd.columns) {
      if (j < offset || j - offset >= terms.size()) continue;
      for (int k = 0; k < 3; ++k)
        if (terms[j - offset].powers()[static_cast<std::size_t>(k)] > 0) vars.insert(k);
    }
  std::string out;
  for (int k : vars) {
    std::set<double> vals;
    for (const auto& c : cases)
      vals.insert(Term::parse(term_variables()[static_cast<std::size_t>(k)]).eval(c.params));
    if (vals.size() == 1)
      out += std::string("; ") + term_variables()[static_cast<std::size_t>(k)] + " = " + fmtg(*vals.begin()) +
             " in every case";
    else if (vals.size() <= 2)
      out += std::string("; ") + term_variables()[static_cast<std::size_t>(k)] + " takes only " +
             std::to_string(vals.size()) + " values";
  }
  return out;
}
}  // namespace

SurfaceFit fit_surface(const std::string& name, const std::vector<Term>& terms,
                       const std::vector<CaseData>& cases, const std::vector<double>& values) {
  const std::string what = "surface " + name + " = " + join(term_texts(terms));
  const auto n = static_cast<Eigen::Index>(cases.size());
  const auto p = static_cast<Eigen::Index>(terms.size());
  check_depth(what, terms, cases);
  if (n <= p)
    throw InputError(what + ": " + std::to_string(p) + " terms but only " + std::to_string(n) +
                     " case(s); at least " + std::to_string(p + 1) +
                     " cases are needed (one more than terms, for R^2 and the standard errors). Add cases or "
                     "drop terms (--terms " +
                     name + "=...)");
  Eigen::MatrixXd X(n, p);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index k = 0; k < p; ++k)
      X(i, k) = terms[static_cast<std::size_t>(k)].eval(cases[static_cast<std::size_t>(i)].params);
    y(i) = values[static_cast<std::size_t>(i)];
  }
  const Identifiability id = check_design(X);
  if (!id.ok())
    throw InputError(
        explain_unidentifiable(what + " over " + std::to_string(n) + " cases", term_texts(terms), id) +
        constant_variables(terms, id, cases) +
        ". Add cases that vary these terms independently or drop one of them (--terms " + name + "=...)");
  const LsqResult r = solve_linear(X, y);
  SurfaceFit s;
  s.name = name;
  s.terms = terms;
  s.coefficients = r.params;
  s.stderr_ = r.stderr_;
  s.covariance = r.covariance;
  s.r2 = r.r2;
  s.condition = id.condition;
  s.values = values;
  s.fitted.assign(r.fitted.data(), r.fitted.data() + n);
  return s;
}

JointFit fit_joint(Flank f, const std::vector<Term>& terms_a, const std::vector<Term>& terms_b,
                   const std::vector<CaseData>& cases, const LossSpec& loss) {
  const std::string fl = kFlankNames[f];
  const std::string what = "joint fit of the " + fl + " flank";
  check_depth(what, terms_a, cases);
  check_depth(what, terms_b, cases);
  const auto pa = static_cast<Eigen::Index>(terms_a.size()), pb = static_cast<Eigen::Index>(terms_b.size());
  Eigen::Index n = 0;
  for (const auto& c : cases) n += static_cast<Eigen::Index>(c.flank[f].size());
  if (n <= pa + pb)
    throw InputError(what + ": " + std::to_string(pa + pb) + " parameters but only " + std::to_string(n) +
                     " points");
  Eigen::MatrixXd X(n, pa + pb);
  Eigen::VectorXd y(n), w(n);
  bool weighted = false;
  Eigen::Index i = 0;
  for (const auto& c : cases)
    for (const auto& p : c.flank[f]) {
      for (Eigen::Index k = 0; k < pa; ++k)
        X(i, k) = terms_a[static_cast<std::size_t>(k)].eval(c.params) * p.h_m * p.h_m;
      for (Eigen::Index k = 0; k < pb; ++k)
        X(i, pa + k) = terms_b[static_cast<std::size_t>(k)].eval(c.params) * p.h_m;
      y(i) = p.phi_deg;
      w(i) = p.weight;
      weighted |= p.weight != 1.0;
      ++i;
    }
  const Identifiability id = check_design(X);
  if (!id.ok()) {
    std::vector<std::string> names;
    for (const auto& t : terms_a) names.push_back("a:" + t.text());
    for (const auto& t : terms_b) names.push_back("b:" + t.text());
    throw InputError(explain_unidentifiable(what, names, id) + constant_variables(terms_a, id, cases) +
                     constant_variables(terms_b, id, cases, static_cast<std::size_t>(pa)));
  }
  const LsqResult r = solve_linear(X, y, weighted ? w : Eigen::VectorXd(), loss);
  JointFit j;
  j.flank = f;
  j.terms_a = terms_a;
  j.terms_b = terms_b;
  j.coef_a = r.params.head(pa);
  j.coef_b = r.params.tail(pb);
  j.se_a = r.stderr_.head(pa);
  j.se_b = r.stderr_.tail(pb);
  j.covariance = r.covariance;
  j.r2 = r.r2;
  j.rms = std::sqrt(r.residuals.squaredNorm() / static_cast<double>(n));
  j.n = static_cast<int>(n);
  j.dof = r.dof;
  j.condition = id.condition;
  j.converged = r.converged;
  i = 0;
  for (const auto& c : cases) {
    std::vector<double> res;
    for (std::size_t k = 0; k < c.flank[f].size(); ++k) res.push_back(r.residuals(i++));
    j.residuals.push_back(std::move(res));
  }
  return j;
}

}  // namespace stockline::fit
