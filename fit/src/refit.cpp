#include "stockline/fit/refit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"
#include "stockline/fit/stats.hpp"

namespace stockline::fit {

using core::InputError;

std::array<std::vector<Term>, 4> RefitOptions::default_surface_terms() {
  std::array<std::vector<Term>, 4> t;
  for (std::size_t s = 0; s < 4; ++s) t[s] = parse_terms(default_terms(kSurfaceNames[s]));
  return t;
}

double resolve_length_scale(const std::vector<CaseData>& cases, double cli_value) {
  double ls = std::numeric_limits<double>::quiet_NaN();
  const CaseData* from = nullptr;
  for (const auto& c : cases) {
    if (std::isnan(c.length_scale)) continue;
    if (!from) {
      ls = c.length_scale;
      from = &c;
    } else if (std::fabs(c.length_scale - ls) > 1e-12 * ls) {
      throw InputError(c.source + ": length_scale " + std::to_string(c.length_scale) + " differs from " +
                       std::to_string(ls) + " in " + from->source + "; one angle law needs one length scale");
    }
  }
  if (!std::isnan(cli_value)) {
    if (from && std::fabs(cli_value - ls) > 1e-12 * ls)
      throw InputError("--length-scale " + std::to_string(cli_value) + " differs from the length_scale " +
                       std::to_string(ls) + " of " + from->source);
    return cli_value;
  }
  return from ? ls : 1.0;
}

RefitResult refit(std::vector<CaseData> cases, const RefitOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (cases.empty()) throw InputError("no cases to fit");
  RefitResult r;
  r.options = options;
  r.cases = std::move(cases);
  r.length_scale = resolve_length_scale(r.cases, options.length_scale);
  for (const auto& c : r.cases) {
    CaseFit cf;
    for (int f = 0; f < 2; ++f) cf.flank[f] = fit_flank(c, static_cast<Flank>(f), options.loss);
    r.fits.push_back(std::move(cf));
  }
  bool do_surfaces = options.surfaces != "off";
  if (options.surfaces == "auto") {
    std::size_t most = 0;
    for (const auto& t : options.terms) most = std::max(most, t.size());
    if (r.cases.size() <= most) {
      do_surfaces = false;
      r.surfaces_note = "coefficient surfaces skipped: " + std::to_string(r.cases.size()) +
                        " case(s), and a surface with " + std::to_string(most) + " terms needs at least " +
                        std::to_string(most + 1) + " (--surfaces on makes this an error)";
    }
  }
  if (do_surfaces) {
    for (std::size_t s = 0; s < 4; ++s) {
      const int f = s < 2 ? kInner : kOuter;
      const bool is_a = (s % 2) == 0;
      std::vector<double> v;
      for (const auto& cf : r.fits) v.push_back(is_a ? cf.flank[f].a : cf.flank[f].b);
      r.surfaces[s] = fit_surface(kSurfaceNames[s], options.terms[s], r.cases, v);
    }
    r.have_surfaces = true;
    for (int f = 0; f < 2; ++f) {
      const SurfaceFit& sa = r.surfaces[static_cast<std::size_t>(2 * f)];
      const SurfaceFit& sb = r.surfaces[static_cast<std::size_t>(2 * f + 1)];
      std::vector<double> y, yhat, w;
      for (const auto& c : r.cases) {
        const double a = eval_surface(sa.terms, sa.coefficients, c.params);
        const double b = eval_surface(sb.terms, sb.coefficients, c.params);
        std::vector<double> res;
        for (const auto& p : c.flank[f]) {
          const double pred = a * p.h_m * p.h_m + b * p.h_m;
          res.push_back(p.phi_deg - pred);
          y.push_back(p.phi_deg);
          yhat.push_back(pred);
          w.push_back(p.weight);
        }
        r.two_stage_residuals[static_cast<std::size_t>(f)].push_back(std::move(res));
      }
      double ss = 0.0;
      for (std::size_t i = 0; i < y.size(); ++i) ss += (y[i] - yhat[i]) * (y[i] - yhat[i]);
      r.two_stage_rms[static_cast<std::size_t>(f)] = std::sqrt(ss / static_cast<double>(y.size()));
      r.two_stage_r2[static_cast<std::size_t>(f)] = r_squared(y, yhat, w);
    }
    if (options.joint) {
      for (int f = 0; f < 2; ++f)
        r.joint[static_cast<std::size_t>(f)] =
            fit_joint(static_cast<Flank>(f), options.terms[static_cast<std::size_t>(2 * f)],
                      options.terms[static_cast<std::size_t>(2 * f + 1)], r.cases, options.loss);
      r.have_joint = true;
    }
  }
  if (options.write_surfaces == "joint" && !r.have_joint)
    throw InputError(
        "--write-surfaces joint needs the joint fit (it is switched off or there are no surfaces)");
  r.fit_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

namespace {
std::string f(double v, int prec = 3, int width = 0) {
  std::string s = std::isnan(v) ? std::string("-") : core::format_fixed(v, prec);
  if (s.size() < static_cast<std::size_t>(width))
    s.insert(0, static_cast<std::size_t>(width) - s.size(), ' ');
  return s;
}
std::string g(double v, int prec = 4) { return core::format_g(v, prec); }
std::string pad(const std::string& s, std::size_t w) {
  return s.size() >= w ? s : s + std::string(w - s.size(), ' ');
}
std::string lpad(const std::string& s, std::size_t w) {
  return s.size() >= w ? s : std::string(w - s.size(), ' ') + s;
}
std::string pm(double v, double se) { return f(v, 3) + " (" + f(se, 3) + ")"; }
std::string surface_formula(const std::vector<Term>& terms, const Eigen::VectorXd& c) {
  std::string s;
  for (std::size_t k = 0; k < terms.size(); ++k) {
    const double v = c(static_cast<Eigen::Index>(k));
    s += (k == 0 ? (v < 0 ? "-" : "") : (v < 0 ? " - " : " + ")) + g(std::fabs(v), 5);
    if (terms[k].text() != "1") s += " " + terms[k].text();
  }
  return s;
}
}  // namespace

std::string format_report(const RefitResult& r) {
  std::ostringstream os;
  os << "Per-case fits of Eq. 9, phi = a h^2 + b h (phi in deg, h in m at length scale " << g(r.length_scale)
     << "); a (se), b (se); R^2 = 1 - SS_res/SS_tot about the mean";
  if (r.options.loss.name != "none")
    os << "; " << r.options.loss.name << " loss, scale " << g(r.options.loss.scale) << " deg";
  os << "\n\n";
  std::size_t w = 8;
  for (const auto& c : r.cases) w = std::max(w, c.name.size() + 2);
  os << pad("Case No.", w) << lpad("n", 4) << lpad("a_in (se)", 22) << lpad("b_in (se)", 22) << lpad("R2", 8)
     << lpad("a_out (se)", 22) << lpad("b_out (se)", 22) << lpad("R2", 8) << "\n";
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const auto& in = r.fits[i].flank[kInner];
    const auto& out = r.fits[i].flank[kOuter];
    os << pad(r.cases[i].name, w) << lpad(std::to_string(in.n), 4) << lpad(pm(in.a, in.se_a), 22)
       << lpad(pm(in.b, in.se_b), 22) << lpad(f(in.r2, 3), 8) << lpad(pm(out.a, out.se_a), 22)
       << lpad(pm(out.b, out.se_b), 22) << lpad(f(out.r2, 3), 8) << "\n";
  }
  if (!r.have_surfaces) {
    if (!r.surfaces_note.empty()) os << "\n" << r.surfaces_note << "\n";
    return os.str();
  }
  const double lv = r.options.level;
  os << "\nCoefficient surfaces (Eq. 10-13 form), fitted to the per-case coefficients of " << r.cases.size()
     << " cases (two-stage, unweighted):\n";
  for (const auto& s : r.surfaces) {
    os << "\n  " << s.name << " = " << surface_formula(s.terms, s.coefficients) << "   (R^2 = " << f(s.r2, 3)
       << ", condition number of the scaled design " << g(s.condition, 3) << ")\n";
    const double tf = t_factor(lv, static_cast<double>(r.cases.size() - s.terms.size()));
    os << "    " << pad("term", 16) << lpad("coefficient", 14) << lpad("se", 12)
       << lpad(g(100 * lv, 3) + "% CI", 30) << "\n";
    for (std::size_t k = 0; k < s.terms.size(); ++k) {
      const auto ki = static_cast<Eigen::Index>(k);
      const double c = s.coefficients(ki), e = s.stderr_(ki);
      os << "    " << pad(s.terms[k].text(), 16) << lpad(g(c, 6), 14) << lpad(g(e, 3), 12)
         << lpad(std::string("[").append(g(c - tf * e, 5)).append(", ").append(g(c + tf * e, 5)).append("]"),
                 30)
         << "\n";
    }
  }
  if (!r.have_joint) return os.str();
  os << "\nJoint fit: all points of a flank at once, the surfaces substituted into Eq. 9; compared with the "
        "two-stage surfaces above\n";
  for (int fl = 0; fl < 2; ++fl) {
    const auto& j = r.joint[static_cast<std::size_t>(fl)];
    const auto& sa = r.surfaces[static_cast<std::size_t>(2 * fl)];
    const auto& sb = r.surfaces[static_cast<std::size_t>(2 * fl + 1)];
    os << "\n  " << kFlankNames[fl] << " flank, " << j.n << " points: joint R^2 = " << f(j.r2, 4)
       << ", rms = " << f(j.rms, 3)
       << " deg; two-stage R^2 = " << f(r.two_stage_r2[static_cast<std::size_t>(fl)], 4)
       << ", rms = " << f(r.two_stage_rms[static_cast<std::size_t>(fl)], 3) << " deg\n";
    os << "    " << pad("coefficient", 22) << lpad("joint (se)", 26) << lpad("two-stage (se)", 26)
       << lpad("diff/se_joint", 15) << "\n";
    auto rows = [&](const SurfaceFit& s, const Eigen::VectorXd& jc, const Eigen::VectorXd& jse) {
      for (std::size_t k = 0; k < s.terms.size(); ++k) {
        const auto ki = static_cast<Eigen::Index>(k);
        os << "    " << pad(s.name + ": " + s.terms[k].text(), 22)
           << lpad(g(jc(ki), 6) + " (" + g(jse(ki), 3) + ")", 26)
           << lpad(g(s.coefficients(ki), 6) + " (" + g(s.stderr_(ki), 3) + ")", 26)
           << lpad(f((s.coefficients(ki) - jc(ki)) / jse(ki), 2), 15) << "\n";
      }
    };
    rows(sa, j.coef_a, j.se_a);
    rows(sb, j.coef_b, j.se_b);
  }
  return os.str();
}

AngleLaw to_angle_law(const RefitResult& r, const std::string& source) {
  AngleLaw law;
  law.source = source;
  law.length_scale = r.length_scale;
  std::ostringstream hc;
  hc << "Written by stockline refit: Eq. 9 (phi = a h^2 + b h) per case and flank, surfaces in the form of\n"
     << "Eq. 10-13 (Wu et al., Processes 2024). h in m at length_scale; phi in deg.\n"
     << "R^2 = 1 - SS_res/SS_tot about the mean (docs/fit.md). Standard errors are in the comments.\n"
     << "Surfaces written: " << (r.have_surfaces ? r.options.write_surfaces : std::string("none")) << ".";
  law.header_comment = hc.str();
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const auto& c = r.cases[i];
    const auto& in = r.fits[i].flank[kInner];
    const auto& out = r.fits[i].flank[kOuter];
    LawCase lc;
    lc.name = c.name;
    lc.phi0_deg = c.params.phi0_deg;
    lc.theta_ch_deg = c.params.theta_ch_deg;
    lc.stock_line_depth_m = c.params.depth_m;
    lc.a_in = in.a;
    lc.b_in = in.b;
    lc.a_out = out.a;
    lc.b_out = out.b;
    lc.r2_in = in.r2;
    lc.r2_out = out.r2;
    std::ostringstream cm;
    cm << c.name << " from " << c.where << ": n_in = " << in.n << ", n_out = " << out.n
       << "; standard errors: a_in " << g(in.se_a) << ", b_in " << g(in.se_b) << ", a_out " << g(out.se_a)
       << ", b_out " << g(out.se_b);
    lc.comment = cm.str();
    law.cases.push_back(std::move(lc));
  }
  if (r.have_surfaces) {
    const bool joint = r.options.write_surfaces == "joint";
    for (std::size_t s = 0; s < 4; ++s) {
      const auto& sf = r.surfaces[s];
      LawSurface ls;
      ls.terms = term_texts(sf.terms);
      Eigen::VectorXd coef = sf.coefficients, se = sf.stderr_;
      if (joint) {
        const auto& j = r.joint[s / 2];
        coef = (s % 2 == 0) ? j.coef_a : j.coef_b;
        se = (s % 2 == 0) ? j.se_a : j.se_b;
        ls.r2 = j.r2;
      } else {
        ls.r2 = sf.r2;
      }
      ls.coefficients.assign(coef.data(), coef.data() + coef.size());
      std::string cm = std::string(joint ? "joint fit over all points (r2 is of the angles of this flank)"
                                         : "two-stage fit over " + std::to_string(r.cases.size()) +
                                               " cases (r2 is of the per-case coefficients)") +
                       "; standard errors:";
      for (Eigen::Index k = 0; k < se.size(); ++k) cm.append(" ").append(g(se(k)));
      ls.comment = cm;
      law.surfaces[kSurfaceNames[s]] = std::move(ls);
    }
  }
  return law;
}

namespace {
std::string idx(std::size_t i) {
  char b[32];
  std::snprintf(b, sizeof b, "%03zu", i + 1);
  return b;
}
}  // namespace

void write_report(const std::filesystem::path& file, const RefitResult& r, const core::Provenance& prov,
                  const std::string& coeff_file) {
  core::H5Writer w(file);
  w.provenance(prov);
  w.attr("/", "kind", std::string("refit"));
  w.attr("/", "length_scale", r.length_scale);
  w.attr("/", "n_cases", static_cast<std::int64_t>(r.cases.size()));
  w.attr("/", "loss", r.options.loss.name);
  w.attr("/", "loss_scale_deg", r.options.loss.scale);
  w.attr("/", "confidence_level", r.options.level);
  w.attr("/", "coefficients_file", coeff_file);
  w.attr("/", "written_surfaces", r.have_surfaces ? r.options.write_surfaces : std::string("none"));
  std::vector<std::string> names;
  std::vector<double> params;
  for (const auto& c : r.cases) {
    names.push_back(c.name);
    params.insert(params.end(), {c.params.phi0_deg, c.params.theta_ch_deg, c.params.depth_m});
  }
  w.write_strings("/case_names", names, "case names, in the order of /cases/NNN");
  w.write("/case_params", params, "deg, deg, m",
          "per case: phi0_deg, theta_ch_deg, stock_line_depth_m (NaN: not given)", {r.cases.size(), 3});
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const auto& c = r.cases[i];
    const std::string g0 = "/cases/" + idx(i);
    w.attr(g0, "name", c.name);
    w.attr(g0, "source", c.where);
    w.attr(g0, "phi0_deg", c.params.phi0_deg);
    w.attr(g0, "theta_ch_deg", c.params.theta_ch_deg);
    w.attr(g0, "stock_line_depth_m", c.params.depth_m);
    for (int fl = 0; fl < 2; ++fl) {
      const std::string gp = g0 + "/" + kFlankNames[fl];
      const auto& pts = c.flank[fl];
      const auto& ff = r.fits[i].flank[fl];
      std::vector<double> h, phi, wt;
      for (const auto& p : pts) {
        h.push_back(p.h_m);
        phi.push_back(p.phi_deg);
        wt.push_back(p.weight);
      }
      w.write(gp + "/h", h, "m", "packing height at the law's length scale");
      w.write(gp + "/phi", phi, "deg", "measured repose angle of the flank");
      w.write(gp + "/weight", wt, "1", "relative weight of the point");
      w.write(gp + "/fitted", ff.fitted, "deg", "per-case Eq. 9 fit at the point");
      w.write(gp + "/residual", ff.residuals, "deg", "phi - per-case fit");
      if (r.have_surfaces)
        w.write(gp + "/residual_two_stage", r.two_stage_residuals[static_cast<std::size_t>(fl)][i], "deg",
                "phi - Eq. 9 with a, b from the two-stage surfaces");
      if (r.have_joint)
        w.write(gp + "/residual_joint", r.joint[static_cast<std::size_t>(fl)].residuals[i], "deg",
                "phi - Eq. 9 with a, b from the joint fit");
      w.write_scalar(gp + "/a", ff.a, "deg/m^2", "quadratic coefficient of Eq. 9");
      w.write_scalar(gp + "/b", ff.b, "deg/m", "linear coefficient of Eq. 9");
      w.write_scalar(gp + "/se_a", ff.se_a, "deg/m^2", "standard error of a");
      w.write_scalar(gp + "/se_b", ff.se_b, "deg/m", "standard error of b");
      w.write_scalar(gp + "/cov_ab", ff.cov_ab, "deg^2/m^3", "covariance of a and b");
      w.write_scalar(gp + "/r2", ff.r2, "1", "R^2 about the mean");
      w.write_scalar(gp + "/rms", ff.rms, "deg", "root-mean-square residual");
    }
  }
  auto write_vec = [&](const std::string& p, const Eigen::VectorXd& v, const char* units, const char* d) {
    w.write(p, std::span<const double>(v.data(), static_cast<std::size_t>(v.size())), units, d);
  };
  auto write_mat = [&](const std::string& p, const Eigen::MatrixXd& m, const char* units, const char* d) {
    std::vector<double> v;
    for (Eigen::Index a = 0; a < m.rows(); ++a)
      for (Eigen::Index b = 0; b < m.cols(); ++b) v.push_back(m(a, b));
    w.write(p, v, units, d, {static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols())});
  };
  if (r.have_surfaces) {
    for (std::size_t s = 0; s < 4; ++s) {
      const auto& sf = r.surfaces[s];
      const std::string gp = "/surfaces/" + sf.name;
      const char* u = (s % 2 == 0) ? "deg/m^2 per unit of the term" : "deg/m per unit of the term";
      w.write_strings(gp + "/terms", term_texts(sf.terms), "terms of the surface (docs/angle-law-format.md)");
      write_vec(gp + "/coefficients", sf.coefficients, u, "coefficient per term (two-stage)");
      write_vec(gp + "/stderr", sf.stderr_, u, "standard error per coefficient");
      write_mat(gp + "/covariance", sf.covariance, "products of the coefficient units",
                "covariance of the coefficients");
      w.write(gp + "/values", sf.values, (s % 2 == 0) ? "deg/m^2" : "deg/m",
              "per-case coefficient (the data)");
      w.write(gp + "/fitted", sf.fitted, (s % 2 == 0) ? "deg/m^2" : "deg/m", "surface value per case");
      w.write_scalar(gp + "/r2", sf.r2, "1", "R^2 about the mean over the cases");
      w.write_scalar(gp + "/condition", sf.condition, "1", "condition number of the column-scaled design");
    }
  }
  if (r.have_joint) {
    for (int fl = 0; fl < 2; ++fl) {
      const auto& j = r.joint[static_cast<std::size_t>(fl)];
      const std::string gp = std::string("/joint/") + kFlankNames[fl];
      w.write_strings(gp + "/terms_a", term_texts(j.terms_a), "terms of the a surface");
      w.write_strings(gp + "/terms_b", term_texts(j.terms_b), "terms of the b surface");
      write_vec(gp + "/coef_a", j.coef_a, "deg/m^2 per unit of the term", "joint a-surface coefficients");
      write_vec(gp + "/coef_b", j.coef_b, "deg/m per unit of the term", "joint b-surface coefficients");
      write_vec(gp + "/se_a", j.se_a, "deg/m^2 per unit of the term", "standard errors");
      write_vec(gp + "/se_b", j.se_b, "deg/m per unit of the term", "standard errors");
      write_mat(gp + "/covariance", j.covariance, "products of the coefficient units",
                "covariance of (coef_a, coef_b)");
      w.write_scalar(gp + "/r2", j.r2, "1", "R^2 of the angles about the mean");
      w.write_scalar(gp + "/rms", j.rms, "deg", "root-mean-square residual");
      w.write_scalar(gp + "/rms_two_stage", r.two_stage_rms[static_cast<std::size_t>(fl)], "deg",
                     "rms residual of the two-stage surfaces on the same points");
      w.write_scalar(gp + "/r2_two_stage", r.two_stage_r2[static_cast<std::size_t>(fl)], "1",
                     "R^2 of the two-stage surfaces on the same points");
    }
  }
  w.commit();
}

nlohmann::json summary_json(const RefitResult& r) {
  using nlohmann::json;
  auto num = [](double v) -> json { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j;
  j["length_scale"] = r.length_scale;
  j["loss"] = {{"name", r.options.loss.name}, {"scale_deg", r.options.loss.scale}};
  j["fit_seconds"] = r.fit_seconds;
  if (!r.surfaces_note.empty()) j["surfaces_skipped"] = r.surfaces_note;
  j["cases"] = json::array();
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    json c;
    c["name"] = r.cases[i].name;
    c["phi0_deg"] = r.cases[i].params.phi0_deg;
    c["theta_ch_deg"] = r.cases[i].params.theta_ch_deg;
    c["stock_line_depth_m"] = num(r.cases[i].params.depth_m);
    for (int fl = 0; fl < 2; ++fl) {
      const auto& ff = r.fits[i].flank[fl];
      const std::string s = fl == kInner ? "_in" : "_out";
      c["a" + s] = ff.a;
      c["b" + s] = ff.b;
      c["se_a" + s] = num(ff.se_a);
      c["se_b" + s] = num(ff.se_b);
      c["r2" + s] = num(ff.r2);
      c["n" + s] = ff.n;
    }
    j["cases"].push_back(c);
  }
  auto vec = [&](const Eigen::VectorXd& v) {
    json a = json::array();
    for (Eigen::Index k = 0; k < v.size(); ++k) a.push_back(num(v(k)));
    return a;
  };
  if (r.have_surfaces)
    for (const auto& s : r.surfaces)
      j["surfaces"][s.name] = {{"terms", term_texts(s.terms)},
                               {"coefficients", vec(s.coefficients)},
                               {"stderr", vec(s.stderr_)},
                               {"r2", num(s.r2)},
                               {"condition", num(s.condition)}};
  if (r.have_joint)
    for (int fl = 0; fl < 2; ++fl) {
      const auto& jf = r.joint[static_cast<std::size_t>(fl)];
      j["joint"][kFlankNames[fl]] = {
          {"terms_a", term_texts(jf.terms_a)},
          {"coef_a", vec(jf.coef_a)},
          {"se_a", vec(jf.se_a)},
          {"terms_b", term_texts(jf.terms_b)},
          {"coef_b", vec(jf.coef_b)},
          {"se_b", vec(jf.se_b)},
          {"r2", num(jf.r2)},
          {"rms_deg", num(jf.rms)},
          {"n", jf.n},
          {"two_stage_r2", num(r.two_stage_r2[static_cast<std::size_t>(fl)])},
          {"two_stage_rms_deg", num(r.two_stage_rms[static_cast<std::size_t>(fl)])}};
    }
  return j;
}

}  // namespace stockline::fit
