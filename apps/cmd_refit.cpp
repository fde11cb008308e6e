// stockline refit INPUTS... --out coeffs.toml: fit the quadratic angle-height law (Eq. 9) per case and flank,
// the coefficient surfaces (Eq. 10-13) and the joint fit with Ceres; write the angle-law file and an HDF5
// report (kind "refit"). docs/fit.md.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>

#include "common.hpp"
#include "stockline/core/charging_result.hpp"
#include "stockline/fit/inputs.hpp"
#include "stockline/fit/refit.hpp"

namespace stockline::app {

namespace {

struct RefitOpts {
  std::vector<std::string> inputs;
  std::string report;
  std::vector<std::string> terms;
  std::string loss = "none";
  double loss_scale_deg = 1.0;
  double level = 0.95;
  double length_scale = std::numeric_limits<double>::quiet_NaN();
  std::string surfaces = "auto";
  bool no_joint = false, skip_nonfinite = false;
  std::string write_surfaces = "two-stage";
  CommonOptions common;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

// --terms a_in=phi0^2,phi0,theta_ch,1
void apply_terms(fit::RefitOptions& ro, const std::vector<std::string>& specs) {
  for (const auto& spec : specs) {
    const auto eq = spec.find('=');
    const std::string name = trim(spec.substr(0, eq));
    std::size_t s = 0;
    while (s < 4 && name != fit::kSurfaceNames[s]) ++s;
    if (eq == std::string::npos || s == 4)
      throw core::InputError("--terms '" + spec +
                             "': expected SURFACE=TERM,TERM,... with SURFACE one of a_in, b_in, "
                             "a_out, b_out (e.g. --terms b_out=phi0^2,phi0,depth,1)");
    std::vector<std::string> list;
    std::string rest = spec.substr(eq + 1), item;
    std::size_t pos = 0;
    while (pos <= rest.size()) {
      const auto c = rest.find(',', pos);
      list.push_back(trim(rest.substr(pos, c == std::string::npos ? std::string::npos : c - pos)));
      if (c == std::string::npos) break;
      pos = c + 1;
    }
    try {
      ro.terms[s] = fit::parse_terms(list);
    } catch (const std::invalid_argument& e) {
      throw core::InputError("--terms " + name + ": " + e.what());
    }
  }
}

// Values a fit cannot mean: angles outside [0, 90] deg, heights outside [0, 1000] m, a non-positive or
// non-finite length scale.
void check_case_values(const std::vector<fit::CaseData>& cases) {
  auto angle = [](const std::string& where, const char* what, double v, bool allow_zero) {
    if (!std::isfinite(v) || v > 90.0 || v < 0.0 || (!allow_zero && v == 0.0))
      throw core::InputError(where + ": " + what + " = " + std::to_string(v) + " deg, expected an angle in " +
                             (allow_zero ? "[0, 90]" : "(0, 90]") + " deg");
  };
  for (const auto& c : cases) {
    angle(c.where, "phi0", c.params.phi0_deg, false);
    angle(c.where, "theta_ch", c.params.theta_ch_deg, true);
    if (!std::isnan(c.length_scale) && !(std::isfinite(c.length_scale) && c.length_scale > 0.0))
      throw core::InputError(c.where + ": length_scale = " + std::to_string(c.length_scale) +
                             ", expected a finite number > 0");
    for (const auto& fl : c.flank)
      for (const auto& pt : fl) {
        if (std::isfinite(pt.phi_deg)) angle(pt.where, "repose angle", pt.phi_deg, true);
        if (std::isfinite(pt.h_m) && !(pt.h_m >= 0.0 && pt.h_m <= 1000.0))
          throw core::InputError(pt.where + ": packing height " + std::to_string(pt.h_m) +
                                 " m, expected a height in [0, 1000] m at the law's scale");
      }
  }
}

int run_refit(const RefitOpts& o) {
  apply_runtime(o.common);
  if (!o.common.sets.empty())
    throw core::InputError(
        "refit takes no config file, so --set has nothing to override; use --terms, --loss, ...");
  const auto t0 = std::chrono::steady_clock::now();
  fit::RefitOptions ro;
  apply_terms(ro, o.terms);
  ro.loss = {o.loss, o.loss_scale_deg};
  ro.level = o.level;
  ro.surfaces = o.surfaces;
  ro.joint = !o.no_joint;
  ro.write_surfaces = o.write_surfaces;
  ro.length_scale = o.length_scale;

  note_inputs(o.inputs);
  std::vector<fit::CaseData> cases = fit::read_inputs(o.inputs, o.skip_nonfinite);
  check_case_values(cases);
  // A charging run that stopped short (charge.when_full): its points end at a lower packing height than the
  // run asked for would have reached, so the law above it is extrapolated from this case.
  for (const auto& in : o.inputs) {
    const std::filesystem::path p(in);
    if (p.extension() != ".h5" && p.extension() != ".hdf5") continue;
    const core::ChargingResultFile f = core::read_charging(p);
    const std::string s = f.short_of_request();
    if (s.empty()) continue;
    double h_max = 0.0;
    for (const auto& c : f.circles)
      if (c.packing_height_m && std::isfinite(*c.packing_height_m))
        h_max = std::max(h_max, *c.packing_height_m);
    char h[96];
    std::snprintf(h, sizeof h, "%.1f mm (%.3g m at the law's scale)", 1e3 * h_max,
                  h_max * f.length_scale.value_or(1.0));
    std::cerr << "warning: " << in << ": " << s << "; its points reach a packing height of " << h
              << ": the law above that is extrapolated for this case\n";
  }
  for (const auto& c : cases)
    if (c.skipped > 0 && !o.common.quiet)
      std::cerr << "note: " << c.where << ": " << c.skipped
                << " non-finite flank value(s) left out (--skip-nonfinite)\n";
  const auto t_read = std::chrono::steady_clock::now();
  fit::RefitResult r = fit::refit(std::move(cases), ro);
  const auto t_fit = std::chrono::steady_clock::now();

  const std::filesystem::path out =
      o.common.out.empty() ? std::filesystem::path("coeffs.toml") : std::filesystem::path(o.common.out);
  std::filesystem::path report = o.report.empty() ? std::filesystem::path(out).replace_extension(".h5")
                                                  : std::filesystem::path(o.report);
  if (report == out) throw core::InputError("--report " + report.string() + " is the same file as --out");
  // Never overwrite an input: `refit case.h5 --out case.toml` would otherwise put its report on case.h5.
  for (const auto& in : o.inputs) {
    std::error_code ec;
    for (const auto& p : {out, report})
      if (std::filesystem::exists(p, ec) && std::filesystem::equivalent(in, p, ec))
        throw core::InputError(p.string() +
                               " is also an input; choose another --out / --report (the report "
                               "defaults to --out with extension .h5)");
  }
  std::string source = "stockline refit of " + std::to_string(r.cases.size()) + " cases from";
  for (const auto& f : o.inputs) source += " " + std::filesystem::path(f).filename().string();
  const fit::AngleLaw law = fit::to_angle_law(r, source);
  // The angle-law file is written to a temporary first and committed only after the report: a failure
  // of either leaves neither half-written, and older files stay intact.
  core::require_output_path(out);
  core::require_output_path(report);
  core::TextFileWriter law_file(out);
  law_file.write(fit::angle_law_toml(law));
  core::Provenance prov{command_line(), "<command line>",
                        "refit takes no config; the command line is: " + command_line(), 0};
  fit::write_report(report, r, prov, out.string());
  law_file.commit();
  const auto t_write = std::chrono::steady_clock::now();
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const std::string text = fit::format_report(r);
  if (o.common.json) {
    if (!o.common.quiet) std::cerr << text;
    nlohmann::json j = fit::summary_json(r);
    j["coefficients_file"] = out.string();
    j["report_file"] = report.string();
    j["total_seconds"] = total_s;
    j["read_seconds"] = std::chrono::duration<double>(t_read - t0).count();
    j["fit_and_table_seconds"] = std::chrono::duration<double>(t_fit - t_read).count();
    j["write_seconds"] = std::chrono::duration<double>(t_write - t_fit).count();
    emit_json(o.common, j);
  } else {
    std::cout << text;
  }
  if (!o.common.quiet)
    std::cerr << "wrote " << out.string() << " (angle-law, " << r.cases.size() << " cases"
              << (r.have_surfaces ? ", " + r.options.write_surfaces + " surfaces" : std::string()) << ") and "
              << report.string() << " (refit report) in " << total_s << " s\n";
  return 0;
}

}  // namespace

void register_refit(CLI::App& app) {
  auto o = std::make_shared<RefitOpts>();
  auto* sub = app.add_subcommand(
      "refit",
      "Fit the quadratic angle-height law phi = a h^2 + b h (Eq. 9) per case and flank, the coefficient "
      "surfaces "
      "(Eq. 10-13) and a joint fit with Ceres; write an angle-law file (read by `stockline growth`) and an "
      "HDF5 "
      "report with residuals. Inputs: charging HDF5 files and/or CSV tables (docs/fit.md).");
  sub->add_option("inputs", o->inputs, "charging HDF5 files (.h5) and/or CSV tables (.csv)")->required();
  add_common(sub, o->common, "Angle-law file to write (default coeffs.toml)");
  sub->add_option("--report", o->report,
                  "HDF5 report (kind refit) to write (default: --out with extension .h5)");
  sub->add_option(
         "--terms", o->terms,
         "Terms of a surface: SURFACE=T1,T2,... (SURFACE: a_in, b_in, a_out, b_out; terms: 1, phi0, phi0^2, "
         "theta_ch, theta_ch^2, phi0*theta_ch, depth, depth^2). Repeatable. Default: Eq. 10-13")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_option("--loss", o->loss, "Robust loss of the per-case and joint fits")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  sub->add_option("--loss-scale-deg", o->loss_scale_deg,
                  "Residual (deg) where the robust loss leaves the quadratic")
      ->check(CLI::PositiveNumber);
  sub->add_option("--level", o->level, "Confidence level of the printed intervals")
      ->check(CLI::Range(0.5, 0.9999));
  sub->add_option("--length-scale", o->length_scale,
                  "length_scale to write (h_law = length_scale * h_model). Default: the HDF5 inputs' "
                  "attribute, else 1. "
                  "CSV heights are taken as law-scale heights")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            try {
              const double x = std::stod(v);
              if (std::isfinite(x) && x > 0.0) return {};
            } catch (const std::exception&) {
            }
            return "expected a finite number > 0, found " + v;
          },
          "POSITIVE"));
  sub->add_option(
         "--surfaces", o->surfaces,
         "auto: fit the surfaces when every surface has more cases than terms, else skip them with a note; "
         "on: too few cases is an error; off: per-case fits only (no surfaces, no joint fit)")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  sub->add_flag("--no-joint", o->no_joint, "Skip the joint fit");
  sub->add_flag(
      "--skip-nonfinite", o->skip_nonfinite,
      "Charging HDF5 inputs: leave out circles whose phi_in/phi_out/packing_height is NaN or inf (a failed "
      "DEM flank fit) instead of stopping; CSV inputs stay strict (leave such cells empty)");
  sub->add_option("--write-surfaces", o->write_surfaces, "Which surfaces go into the angle-law file")
      ->check(CLI::IsMember({"two-stage", "joint"}));
  sub->callback([o] { run(guarded([&] { return run_refit(*o); })); });
}

}  // namespace stockline::app
