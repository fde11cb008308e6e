// The `stockline._core` extension (pybind11): the growth model, the volume-ratio error and the angle-law
// fits on numpy arrays, with the library's own errors as Python exceptions (the CLI's messages). The
// Python package `stockline` (python/stockline/__init__.py) wraps it; docs/python.md.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/store.hpp"
#include "stockline/fit/inputs.hpp"
#include "stockline/fit/models.hpp"
#include "stockline/fit/refit.hpp"
#include "stockline/growth/growth_config.hpp"
#include "stockline/growth/results_io.hpp"
#include "stockline/growth/validation.hpp"
#include "stockline/growth/volume_error.hpp"

namespace py = pybind11;
using namespace stockline;

namespace {

py::array_t<double> arr(const std::vector<double>& v) { return py::array_t<double>(v.size(), v.data()); }

std::vector<double> vec(const py::array_t<double, py::array::c_style | py::array::forcecast>& a,
                        const char* what) {
  if (a.ndim() != 1) throw core::InputError(std::string(what) + ": expected a 1-D array");
  return {a.data(), a.data() + a.size()};
}

// One model's per-circle results as arrays (units in the names).
py::dict model_dict(const growth::ModelRun& run) {
  py::dict d;
  std::vector<double> phi_in, phi_out, h, h_law, vol, set_vol, rise, lr[3], lz[3], mass, chute, vc;
  py::list lines;
  for (const auto& c : run.circles) {
    phi_in.push_back(c.phi_in_deg), phi_out.push_back(c.phi_out_deg);
    h.push_back(c.packing_height), h_law.push_back(c.packing_height_law);
    vol.push_back(c.volume), set_vol.push_back(c.set_volume), rise.push_back(c.rise);
    mass.push_back(c.mass_kg), chute.push_back(c.chute_angle_deg), vc.push_back(c.exit_speed);
    for (int k = 0; k < 3; ++k) lr[k].push_back(c.landing[k].r), lz[k].push_back(c.landing[k].z);
    py::dict l;
    l["r_m"] = arr(c.line.r);
    l["z_m"] = arr(c.line.z);
    lines.append(l);
  }
  d["phi_in_deg"] = arr(phi_in);
  d["phi_out_deg"] = arr(phi_out);
  d["packing_height_m"] = arr(h);
  d["packing_height_law_m"] = arr(h_law);
  d["volume_m3"] = arr(vol);
  d["set_volume_m3"] = arr(set_vol);
  d["rise_m"] = arr(rise);
  d["mass_kg"] = arr(mass);
  d["chute_angle_deg"] = arr(chute);
  d["exit_speed_m_per_s"] = arr(vc);
  const char* names[3] = {"lower", "centroid", "upper"};
  for (int k = 0; k < 3; ++k) {
    d[py::str(std::string("landing_r_") + names[k] + "_m")] = arr(lr[k]);
    d[py::str(std::string("landing_z_") + names[k] + "_m")] = arr(lz[k]);
  }
  d["stock_lines"] = lines;
  return d;
}

// Growth from TOML text (source: the name relative paths in it are resolved against).
py::dict run_growth(const std::string& text, const std::string& source, const std::vector<std::string>& sets,
                    const std::string& out, const std::string& command) {
  core::Config cfg = core::Config::parse(text, source);
  for (const auto& s : sets) cfg.set(s);
  core::Section root = cfg.root();
  root.choice("kind", {"growth"}, "what this config describes");
  growth::GrowthConfig gc = growth::parse_growth_config(root);
  growth::load_dem_inputs(gc);
  const auto t0 = std::chrono::steady_clock::now();
  growth::GrowthResult res;
  {
    py::gil_scoped_release nogil;
    res = growth::run_growth(gc.setup);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!out.empty()) {
    core::H5Writer w(out);
    w.provenance({command, cfg.source_name(), cfg.provenance_text(), 0});
    growth::write_growth(w, gc, res);
    w.write_scalar("/wall_time", wall, "s", "wall time of the model runs");
    w.commit();
  }
  py::dict d, models;
  d["name"] = gc.name;
  d["law_source"] = gc.law_origin;
  d["coefficients"] = gc.coefficients;
  py::dict init;
  init["r_m"] = arr(res.initial.r);
  init["z_m"] = arr(res.initial.z);
  d["initial"] = init;
  py::list order;
  for (const auto& run : res.runs) {
    models[py::str(run.model)] = model_dict(run);
    order.append(run.model);
  }
  d["models"] = models;
  d["models_run"] = order;
  d["wall_time_s"] = wall;
  return d;
}

py::dict ratio_dict(const growth::VolumeRatio& v) {
  py::dict d;
  d["er"] = v.er;
  d["enclosed_volume_m3"] = v.enclosed_volume;
  d["nodes_m"] = arr(v.nodes);
  d["z_dem_m"] = arr(v.y_dem);
  d["z_model_m"] = arr(v.y_model);
  return d;
}

py::dict validate_files(const std::string& model_file, const std::string& dem_file, std::size_t nodes) {
  growth::ValidationInputs in;
  in.free_run = growth::read_growth_models(model_file, &in.order);
  in.reference_runs = {growth::read_charging_lines(dem_file)};
  in.nodes = nodes;
  const growth::Validation v = growth::validate(in);
  py::dict d, per;
  for (const auto& name : v.models) {
    const auto& c = v.per_model.at(name).free_run;
    py::dict m;
    m["er"] = arr(c.er(v.charged_volume));
    m["er_cumulative"] = arr(c.er(v.cumulative_volume));
    m["enclosed_volume_m3"] = arr(c.enclosed);
    per[py::str(name)] = m;
  }
  py::dict dn;
  dn["er"] = arr(v.do_nothing.er(v.charged_volume));
  dn["er_cumulative"] = arr(v.do_nothing.er(v.cumulative_volume));
  d["models"] = per;
  d["do_nothing"] = dn;
  d["model_order"] = v.models;
  d["circles"] = v.circles;
  d["charged_volume_m3"] = arr(v.charged_volume);
  d["cumulative_volume_m3"] = arr(v.cumulative_volume);
  d["volume_source"] = v.volume_source;
  d["warnings"] = v.warnings;
  return d;
}

py::dict flank_dict(const fit::FlankFit& f) {
  py::dict d;
  d["a"] = f.a, d["b"] = f.b, d["se_a"] = f.se_a, d["se_b"] = f.se_b, d["cov_ab"] = f.cov_ab;
  d["r2"] = f.r2, d["rms_deg"] = f.rms, d["n"] = f.n, d["dof"] = f.dof, d["converged"] = f.converged;
  d["fitted_deg"] = arr(f.fitted);
  d["residuals_deg"] = arr(f.residuals);
  return d;
}

fit::CaseData case_of(const py::dict& c, std::size_t index) {
  fit::CaseData cd;
  cd.name = c.contains("name") ? py::str(c["name"]).cast<std::string>() : "case " + std::to_string(index + 1);
  cd.where = "cases[" + std::to_string(index) + "] (" + cd.name + ")";
  cd.source = "<python>";
  auto num = [&](const char* k, double fallback) {
    return c.contains(k) ? py::float_(c[k]).cast<double>() : fallback;
  };
  cd.params.phi0_deg = num("phi0_deg", 0.0);
  cd.params.theta_ch_deg = num("theta_ch_deg", 0.0);
  cd.params.depth_m = num("stock_line_depth_m", std::numeric_limits<double>::quiet_NaN());
  const char* keys[2][2] = {{"h_in_m", "phi_in_deg"}, {"h_out_m", "phi_out_deg"}};
  for (int f = 0; f < 2; ++f) {
    if (!c.contains(keys[f][0]) || !c.contains(keys[f][1]))
      throw core::InputError(cd.where + ": needs " + keys[f][0] + " and " + keys[f][1] + " (arrays)");
    const auto h = vec(py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(c[keys[f][0]]),
                       keys[f][0]);
    const auto p = vec(py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(c[keys[f][1]]),
                       keys[f][1]);
    if (h.size() != p.size())
      throw core::InputError(cd.where + ": " + keys[f][0] + " and " + keys[f][1] + " differ in length (" +
                             std::to_string(h.size()) + " and " + std::to_string(p.size()) + ")");
    for (std::size_t k = 0; k < h.size(); ++k)
      cd.flank[f].push_back({h[k], p[k], 1.0, cd.where + "[" + std::to_string(k) + "]"});
  }
  return cd;
}

py::dict refit_dict(const fit::RefitResult& r) {
  py::dict d;
  py::list cases;
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    py::dict c;
    c["name"] = r.cases[i].name;
    c["inner"] = flank_dict(r.fits[i].flank[fit::kInner]);
    c["outer"] = flank_dict(r.fits[i].flank[fit::kOuter]);
    cases.append(c);
  }
  d["cases"] = cases;
  d["length_scale"] = r.length_scale;
  d["surfaces_note"] = r.surfaces_note;
  if (r.have_surfaces) {
    py::dict s;
    for (const auto& sf : r.surfaces) {
      py::dict x;
      std::vector<std::string> terms;
      for (const auto& t : sf.terms) terms.push_back(t.text());
      x["terms"] = terms;
      x["coefficients"] =
          arr(std::vector<double>(sf.coefficients.data(), sf.coefficients.data() + sf.coefficients.size()));
      x["stderr"] = arr(std::vector<double>(sf.stderr_.data(), sf.stderr_.data() + sf.stderr_.size()));
      x["r2"] = sf.r2;
      x["values"] = arr(sf.values);
      x["fitted"] = arr(sf.fitted);
      s[py::str(sf.name)] = x;
    }
    d["surfaces"] = s;
  }
  return d;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "stockline's C++ core (growth model, volume-ratio error, angle-law fits); use the `stockline` package";
  // ConfigError and NotBuilt derive from InputError and arrive as it, with their full messages.
  py::register_exception<core::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<core::PhysicsFailure>(m, "PhysicsFailure", PyExc_RuntimeError);
  m.attr("__version__") = core::version();
  m.attr("git_revision") = core::git_revision();

  m.def("run_growth", &run_growth, py::arg("text"), py::arg("source"), py::arg("sets"), py::arg("out"),
        py::arg("command"), "Growth model from TOML text (see stockline.run_growth).");
  m.def(
      "volume_error",
      [](py::array_t<double, py::array::c_style | py::array::forcecast> r_dem,
         py::array_t<double, py::array::c_style | py::array::forcecast> z_dem,
         py::array_t<double, py::array::c_style | py::array::forcecast> r_model,
         py::array_t<double, py::array::c_style | py::array::forcecast> z_model, double charged_volume_m3,
         std::size_t nodes) {
        if (!(charged_volume_m3 > 0))
          throw core::InputError("charged_volume_m3 must be > 0 (the volume charged in the circle, m^3)");
        const auto a = vec(r_dem, "r_dem"), b = vec(z_dem, "z_dem"), c = vec(r_model, "r_model"),
                   d = vec(z_model, "z_model");
        if (a.size() != b.size() || c.size() != d.size())
          throw core::InputError("r and z of a line must have the same length");
        return ratio_dict(growth::volume_ratio_error(a, b, c, d, charged_volume_m3, nodes));
      },
      py::arg("r_dem"), py::arg("z_dem"), py::arg("r_model"), py::arg("z_model"),
      py::arg("charged_volume_m3"), py::arg("nodes") = 0, "Er on arrays (see stockline.volume_error).");
  m.def("validate_files", &validate_files, py::arg("model_file"), py::arg("dem_file"), py::arg("nodes") = 0,
        "Er per circle and model from result files (see stockline.validate).");
  m.def(
      "fit_flank",
      [](py::array_t<double, py::array::c_style | py::array::forcecast> h,
         py::array_t<double, py::array::c_style | py::array::forcecast> phi, const std::string& loss,
         double loss_scale, const std::string& name) {
        fit::CaseData c;
        c.name = name;
        c.where = name;
        const auto hv = vec(h, "h_m"), pv = vec(phi, "phi_deg");
        if (hv.size() != pv.size())
          throw core::InputError(name + ": h_m and phi_deg differ in length (" + std::to_string(hv.size()) +
                                 " and " + std::to_string(pv.size()) + ")");
        for (std::size_t k = 0; k < hv.size(); ++k)
          c.flank[fit::kInner].push_back({hv[k], pv[k], 1.0, name + "[" + std::to_string(k) + "]"});
        return flank_dict(fit::fit_flank(c, fit::kInner, fit::LossSpec{loss, loss_scale}));
      },
      py::arg("h_m"), py::arg("phi_deg"), py::arg("loss") = "none", py::arg("loss_scale") = 1.0,
      py::arg("name") = "points", "Eq. 9 on one flank's points (see stockline.fit_flank).");
  m.def(
      "refit",
      [](const py::list& cases, const std::vector<std::string>& files, const std::string& surfaces,
         bool joint, double level, bool skip_nonfinite) {
        std::vector<fit::CaseData> cd;
        if (!files.empty()) cd = fit::read_inputs(files, skip_nonfinite);
        for (std::size_t i = 0; i < cases.size(); ++i) cd.push_back(case_of(cases[i].cast<py::dict>(), i));
        fit::RefitOptions o;
        o.surfaces = surfaces;
        o.joint = joint;
        o.level = level;
        o.length_scale = fit::resolve_length_scale(cd, std::numeric_limits<double>::quiet_NaN());
        return refit_dict(fit::refit(std::move(cd), o));
      },
      py::arg("cases"), py::arg("files"), py::arg("surfaces") = "auto", py::arg("joint") = true,
      py::arg("level") = 0.95, py::arg("skip_nonfinite") = false, "The refit (see stockline.refit).");
}
