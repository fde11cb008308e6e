// stockline simulate CONFIG: run a DEM scene (repose test, trajectory test, charging) into an HDF5 result
// (docs/scenes.md, docs/hdf5-layout.md), with particle snapshots for ParaView (XDMF + HDF5) when the
// config asks for them (run.snapshots, run.snapshot_every_steps, run.snapshot_every_s).
#include <filesystem>
#include <iostream>
#include <optional>

#include "common.hpp"

#if STOCKLINE_HAVE_DEM
#include "stockline/dem/scenes/charging.hpp"
#include "stockline/dem/scenes/repose.hpp"
#include "stockline/dem/scenes/trajectory.hpp"
#endif

namespace stockline::app {

#if STOCKLINE_HAVE_DEM
namespace {
nlohmann::json nan_safe(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

// Run one scene config (already loaded, overrides applied) into `out`. Returns the JSON summary; throws
// core::PhysicsFailure (after writing the file) when the run failed physically. Used by `study sweep` too.
nlohmann::json simulate_config(core::Config& cfg, const std::filesystem::path& out,
                               std::optional<std::uint64_t> seed_opt) {
  namespace sc = dem::scenes;
  core::Section root = cfg.root();
  const std::string kind = root.choice("kind", {"repose", "trajectory", "charging"}, "scene kind");
  std::filesystem::path snap_base;
  nlohmann::json j;
  j["kind"] = kind;
  j["out"] = out.string();
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  sc::set_progress_label(out.stem().string());
  auto snaps_for = [&](const sc::RunControl& run, std::uint64_t seed) {
    snap_base = run.wants_snapshots() ? out.parent_path() / (out.stem().string() + "_particles")
                                      : std::filesystem::path();
    sc::set_snapshot_base(snap_base);
    sc::set_snapshot_provenance(provenance(cfg, seed));
  };
  std::string status, message;
  if (kind == "repose") {
    const sc::ReposeConfig c = sc::parse_repose_config(root);
    const std::uint64_t seed = seed_opt.value_or(c.seed);
    snaps_for(c.run, seed);
    const sc::ReposeResult r = sc::run_repose_test(c, seed, {});
    core::H5Writer w(out);
    w.provenance(provenance(cfg, seed));
    sc::write_repose_result(w, c, r);
    w.commit();
    status = sc::to_string(r.status), message = r.status_message;
    j["seed"] = seed;
    j["angle_deg"] = nan_safe(r.angle_deg);
    j["spread_deg"] = nan_safe(r.spread_deg);
    j["residual_m"] = nan_safe(r.residual_m);
    j["cone_angle_deg"] = nan_safe(r.cone_angle_deg);
    j["heap_radius_m"] = r.heap_radius_m;
    j["heap_height_m"] = r.heap_height_m;
    j["mass_on_base_kg"] = r.mass_on_base_kg;
    j["sector_angles_deg"] = nlohmann::json::array();
    for (double a : r.sector_angles_deg) j["sector_angles_deg"].push_back(nan_safe(a));
    j["particles_on_base"] = r.particles_on_base;
    j["wall_time_s"] = r.wall_time_s;
    j["simulated_time_s"] = r.simulated_time_s;
  } else if (kind == "trajectory") {
    const sc::TrajectoryConfig c = sc::parse_trajectory_config(root);
    const std::uint64_t seed = seed_opt.value_or(c.seed);
    snaps_for(c.run, seed);
    const sc::TrajectoryResult r = sc::run_trajectory_test(c, seed);
    core::H5Writer w(out);
    w.provenance(provenance(cfg, seed));
    sc::write_trajectory_result(w, c, r);
    w.commit();
    status = sc::to_string(r.status), message = r.status_message;
    j["seed"] = seed;
    j["landing_r_lower_m"] = nan_safe(r.landing.r_lower);
    j["landing_r_centroid_m"] = nan_safe(r.landing.r_centroid);
    j["landing_r_upper_m"] = nan_safe(r.landing.r_upper);
    j["model_centroid_m"] = r.model_centroid_m;
    j["captured"] = r.landing.count;
    j["wall_time_s"] = r.wall_time_s;
  } else {
    const sc::ChargingConfig c = sc::parse_charging_config(root);
    const std::uint64_t seed = seed_opt.value_or(c.seed);
    snaps_for(c.run, seed);
    const sc::ChargingResult r = sc::run_charging(c, seed);
    core::H5Writer w(out);
    w.provenance(provenance(cfg, seed));
    sc::write_charging_result(w, c, r);
    w.commit();
    status = sc::to_string(r.status), message = r.status_message;
    j["seed"] = seed;
    j["case_name"] = c.case_name;
    j["circles_done"] = r.circles.size();
    j["circles"] = nlohmann::json::array();
    for (const auto& ci : r.circles)
      j["circles"].push_back({{"phi_in_deg", nan_safe(ci.flanks.phi_in_deg)},
                              {"phi_out_deg", nan_safe(ci.flanks.phi_out_deg)},
                              {"packing_height_m", ci.flanks.packing_height_m},
                              {"wall_time_s", ci.wall_time_s}});
    j["bulk_density_kg_per_m3"] = r.bulk_density_kg_per_m3;
    j["wall_time_s"] = r.wall_time_s;
  }
  sc::set_snapshot_base({});
  sc::set_snapshot_provenance({});
  sc::set_progress_label({});
  j["status"] = status;
  if (!message.empty()) j["message"] = message;
  if (!snap_base.empty()) j["snapshots"] = snap_base.string() + ".xdmf";
  if (status != "ok")
    throw core::PhysicsFailure(out.string() + ": run ended with status " + status + ": " + message);
  return j;
}
#endif

void register_simulate(CLI::App& app) {
  struct Opts {
    std::string file;
    std::optional<std::uint64_t> seed;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub =
      app.add_subcommand("simulate",
                         "Run a DEM scene (kind = repose | trajectory | charging) from a TOML config into an "
                         "HDF5 result (docs/scenes.md).");
  sub->add_option("config", o->file, "scene config (TOML)")->required();
  sub->add_option("--seed", o->seed, "random seed (default: the config's `seed`)");
  add_common(sub, o->common, "HDF5 result file (default: <config name>.h5 in the current folder)");
  sub->callback([o] {
    run(guarded([&]() -> int {
#if STOCKLINE_HAVE_DEM
      apply_runtime(o->common);
      core::Config cfg = load_config(o->file, o->common);
      const std::filesystem::path out =
          o->common.out.empty()
              ? std::filesystem::path(std::filesystem::path(o->file).stem().string() + ".h5")
              : std::filesystem::path(o->common.out);
      nlohmann::json j;
      try {
        j = simulate_config(cfg, out, o->seed);
      } catch (const core::PhysicsFailure&) {
        throw;
      }
      emit_json(o->common, j);
      if (!o->common.quiet) std::cerr << "wrote " << out.string() << "\n";
      return 0;
#else
      not_built("stockline simulate", "dem/ scenes, issue 4");
#endif
    }));
  });
}

}  // namespace stockline::app
