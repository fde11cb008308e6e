// stockline simulate CONFIG: run a DEM scene (repose test, trajectory test, charging) into an HDF5 result
// (docs/scenes.md, docs/hdf5-layout.md), with particle snapshots for ParaView (XDMF + HDF5) when the
// config asks for them (run.snapshots, run.snapshot_every_steps, run.snapshot_every_s).
#include <filesystem>
#include <iostream>
#include <optional>

#include "common.hpp"

#if STOCKLINE_HAVE_DEM
#include "stockline/dem/scenes/registry.hpp"
#endif

namespace stockline::app {

#if STOCKLINE_HAVE_DEM
// Run one scene config (already loaded, overrides applied) into `out`. Returns the JSON summary; throws
// core::PhysicsFailure (after writing the file) when the run failed physically. Used by `study sweep` too.
nlohmann::json simulate_config(core::Config& cfg, const std::filesystem::path& out,
                               std::optional<std::uint64_t> seed_opt) {
  namespace sc = dem::scenes;
  core::Section root = cfg.root();
  const std::string kind = root.choice("kind", sc::scene_names(), "scene kind");
  nlohmann::json j;
  j["kind"] = kind;
  j["out"] = out.string();
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  sc::set_progress_label(out.stem().string());
  const sc::SceneOutcome r = sc::find_scene(kind)->run(
      root, {out, seed_opt, [&](std::uint64_t seed) { return provenance(cfg, seed); }});
  j.update(r.summary);
  j["seed"] = r.seed;
  const std::string& status = r.status;
  const std::string& message = r.message;
  std::filesystem::path snap_base;
  if (r.snapshots) snap_base = out.parent_path() / (out.stem().string() + "_particles");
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
