// The calibration config as a whole: the objective named by `objective`, then the driver settings.
#include <cmath>
#include <filesystem>
#include <sstream>

#include "stockline/calibrate/analytic_objective.hpp"
#include "stockline/calibrate/config.hpp"
#include "stockline/core/store.hpp"
#if STOCKLINE_CALIBRATE_WITH_DEM
#include "stockline/calibrate/repose_objective.hpp"
#endif

namespace stockline::calibrate {

bool has_repose_objective() { return STOCKLINE_CALIBRATE_WITH_DEM != 0; }

CalibrationProblem parse_calibration(core::Section& root) {
  CalibrationProblem p;
  const std::string kind =
      root.choice_or("objective", "repose", {"repose", "analytic"},
                     "what is calibrated: the DEM repose test, or the analytic stand-in");
  constexpr const char* kWhat =
      "parameters to calibrate, by the objective's key path or alias (default: the objective's first)";
  std::vector<std::string> wanted;
  if (kind == "analytic") {
    auto t = root.table("analytic", "the analytic objective (objective = \"analytic\")");
    p.objective = std::make_unique<AnalyticObjective>(AnalyticObjective::parse(t));
    wanted = root.strings_or("calibrate", {p.objective->parameters().front().name}, kWhat);
  } else {
#if STOCKLINE_CALIBRATE_WITH_DEM
    wanted = root.strings_or("calibrate", {"eta_r"}, kWhat);
    auto t = root.table("scene", "the repose-test scene, as in configs/scenes/ (objective = \"repose\")");
    p.objective = std::make_unique<ReposeObjective>(ReposeObjective::parse(t, wanted));
#else
    root.fail("objective",
              "objective \"repose\" runs the DEM repose test, and the DEM module is not part of this "
              "build (configure with -DSTOCKLINE_WITH_DEM=ON), or use objective = \"analytic\"");
#endif
  }
  p.settings = parse_settings(root, *p.objective, wanted);
  root.finish();
  return p;
}

Phi0Calibration parse_phi0_calibration(core::Section& root) {
  Phi0Calibration c;
  const std::filesystem::path base = std::filesystem::path(root.source_name()).parent_path();
  auto resolve = [&](const std::string& p) {
    const std::filesystem::path f(p);
    return (f.is_absolute() ? f : base / f).lexically_normal().string();
  };
  c.calibration = resolve(root.string("calibration", "base calibration config (kind = \"calibration\")"));
  c.levels_deg = root.numbers("levels_deg", core::Range{0.0, 90.0, true, true}, 1, 64,
                              "phi0 levels to calibrate (deg): each is a calibration's target angle");
  for (std::size_t k = 1; k < c.levels_deg.size(); ++k)
    if (!(c.levels_deg[k] > c.levels_deg[k - 1])) root.fail("levels_deg", "must be strictly increasing");
  c.runs_dir =
      resolve(root.string_or("runs", "phi0-runs", "folder for each level's history and contact file"));
  c.table = resolve(root.string_or("table", "phi0-table.toml", "the phi0 table written"));
  root.finish();
  core::Config b = [&] {
    try {
      return core::Config::load_file(c.calibration);
    } catch (const core::InputError& e) {
      root.fail("calibration", e.what());
    }
  }();
  core::Section br = b.root();
  br.choice("kind", {"calibration"}, "what this config describes");
  const CalibrationProblem p = parse_calibration(br);
  for (const auto& sp : p.objective->parameters()) {
    if (sp.name == "material.particle_particle.rolling_friction") c.nominal_mu_r = sp.nominal;
    if (sp.name == "material.particle_particle.rolling_damping") c.nominal_eta_r = sp.nominal;
  }
#if STOCKLINE_CALIBRATE_WITH_DEM
  if (const auto* r = dynamic_cast<const ReposeObjective*>(p.objective.get())) {
    std::ostringstream h;
    h << r->scene().pour << " pour of " << r->scene().mass_kg << " kg onto a "
      << r->scene().base_diameter_m * 1e3 << " mm disk";
    c.heap = h.str();
  }
#endif
  return c;
}

core::ContactFile contact_file_of(const Summary& s, const Objective& objective, const Settings& settings,
                                  const History& history) {
  core::ContactFile f;
  const auto& specs = objective.parameters();
  f.material = objective.name();
  f.status = s.status;
  f.target_angle_deg = settings.target_deg;
  f.angle_deg = s.rechecked ? s.recheck_mean_deg : s.best_mean_deg;
  f.angle_stderr_deg = s.rechecked ? s.recheck_stderr_deg : s.best_stderr_deg;
  f.evaluations = static_cast<int>(history.evaluations().size());
  for (const auto& e : history.evaluations()) {
    f.replicate_runs += static_cast<int>(e.seeds.size());
    if (std::isfinite(e.cpu_s)) f.cpu_s += e.cpu_s;
  }
  f.stockline_version = core::version();
  f.git_revision = core::git_revision();
  f.created_utc = core::utc_now_iso8601();
  for (std::size_t i = 0; i < settings.free.size() && i < s.value.size(); ++i) {
    const auto& sp = specs[settings.free[i].index];
    f.parameters.push_back({sp.name, sp.alias, s.value[i], s.uncertainty[i], sp.unit});
  }
#if STOCKLINE_CALIBRATE_WITH_DEM
  if (const auto* r = dynamic_cast<const ReposeObjective*>(&objective)) {
    const auto& sc = r->scene();
    const auto& m = sc.material;
    f.material = m.name;
    auto& d = f.fidelity;
    for (double x : m.radii_m) d.radii_mm.push_back(x * 1e3 / m.radius_scale);
    for (double w : m.mass_fractions) d.mass_percent.push_back(100.0 * w);
    d.radius_scale = m.radius_scale;
    d.dt_fraction = sc.run.dt_fraction;
    d.dt_s = sc.run.dt_s;
    d.base_diameter_mm = sc.base_diameter_m * 1e3;
    d.mass_kg = sc.mass_kg;
    std::ostringstream h;
    h << sc.pour << " pour of " << sc.mass_kg << " kg onto a " << sc.base_diameter_m * 1e3 << " mm disk";
    d.heap = h.str();
  }
#endif
  return f;
}

}  // namespace stockline::calibrate
