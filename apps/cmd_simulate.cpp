// stockline simulate CONFIG: run a DEM scene (repose test, trajectory test, charging) into an HDF5 result
// (docs/scenes.md, docs/hdf5-layout.md), with particle snapshots for ParaView (XDMF + HDF5) when the
// config asks for them (run.snapshots, run.snapshot_every_steps, run.snapshot_every_s).
#include <omp.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <iostream>
#include <optional>

#include "common.hpp"
#include "kinds.hpp"
#include "stockline/dem/scenes/registry.hpp"
#include "stockline/dem/scenes/scene_common.hpp"
#include "stockline/dem/scenes/sweep.hpp"

namespace stockline::app {

namespace {
namespace fs = std::filesystem;

// Particle snapshots are written into a hidden staging folder beside the result and moved into place only
// once the result is committed: a killed or failed run never leaves its snapshots mixed with an older
// run's under the final names. Staging folders of runs that were killed are removed by the next run.
class SnapshotStaging {
 public:
  explicit SnapshotStaging(const fs::path& out)
      : folder_(out.parent_path()), stem_(out.stem().string() + "_particles") {
    const std::string prefix = "." + stem_ + ".tmp-";
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder_.empty() ? fs::path(".") : folder_, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind(prefix, 0) != 0) continue;
      const std::string pid = name.substr(prefix.size());
      if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
      if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) fs::remove_all(e.path(), ec);
    }
    staging_ = folder_ / (prefix + std::to_string(::getpid()));
  }
  ~SnapshotStaging() {
    std::error_code ec;
    if (created_) fs::remove_all(staging_, ec);
  }
  SnapshotStaging(const SnapshotStaging&) = delete;
  SnapshotStaging& operator=(const SnapshotStaging&) = delete;
  // The base name the scene writes under (<staging>/<stem>_particles).
  fs::path base() {
    if (!created_) {
      fs::create_directories(staging_);
      created_ = true;
    }
    return staging_ / stem_;
  }
  // The final .xdmf path.
  fs::path final_xdmf() const { return folder_ / (stem_ + ".xdmf"); }
  // Move the staged snapshots into place: the .h5 files first (each rename atomic), then the .xdmf, then
  // the older run's files beyond the new series are removed.
  void publish() {
    if (!created_) return;
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(staging_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    const std::string xdmf = stem_ + ".xdmf";
    for (const auto& n : names)
      if (n != xdmf) fs::rename(staging_ / n, folder_ / n);
    if (std::find(names.begin(), names.end(), xdmf) != names.end())
      fs::rename(staging_ / xdmf, folder_ / xdmf);
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder_.empty() ? fs::path(".") : folder_, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind(stem_ + "_", 0) == 0 && e.path().extension() == ".h5" &&
          std::find(names.begin(), names.end(), n) == names.end() && n.size() == stem_.size() + 7)
        fs::remove(e.path(), ec);
    }
  }

 private:
  fs::path folder_, staging_;
  std::string stem_;
  bool created_ = false;
};
}  // namespace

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
  // Every output is checked before anything runs: a run of hours must not end in an unwritable path.
  core::make_parent_folders(out);
  for (const char* ext : {".h5", ".xdmf"})
    core::require_output_path(out.parent_path() / (out.stem().string() + "_particles" + ext));
  SnapshotStaging staging(out);
  // Checkpoints of a resumable run (charging: after every circle) go to <out>.resume; they are reused
  // only by a run of the same config text, seed, program and thread count.
  const fs::path resume = out.string() + ".resume";
  {
    std::error_code ec;
    if (fs::exists(resume, ec) && !fs::is_directory(resume, ec))
      throw core::InputError(resume.string() +
                             ": exists and is not a folder (the run keeps its checkpoints there)");
  }
  auto resume_key = [&](std::uint64_t seed) {
    return cfg.provenance_text() + "\n# seed " + std::to_string(seed) + "\n# version " + core::version() +
           " " + core::git_revision() + "\n# threads " + std::to_string(omp_get_max_threads());
  };
  sc::set_progress_label(out.stem().string());
  const sc::SceneOutcome r = sc::find_scene(kind)->run(
      root, {out, seed_opt, [&](std::uint64_t seed) { return provenance(cfg, seed); },
             [&] { return staging.base(); }, resume, resume_key});
  j.update(r.summary);
  j["seed"] = r.seed;
  const std::string& status = r.status;
  const std::string& message = r.message;
  std::filesystem::path snap_base;
  if (r.snapshots) snap_base = out.parent_path() / (out.stem().string() + "_particles");
  sc::set_progress_label({});
  staging.publish();
  {
    // The result is complete: the checkpoints are no longer needed.
    std::error_code ec;
    fs::remove_all(resume, ec);
  }
  j["status"] = status;
  if (!message.empty()) j["message"] = message;
  if (!snap_base.empty()) j["snapshots"] = snap_base.string() + ".xdmf";
  if (status != "ok")
    throw core::PhysicsFailure(out.string() + ": run ended with status " + status + ": " + message);
  return j;
}

void register_simulate(CLI::App& app) {
  struct Opts {
    std::string file;
    std::string seed;
    bool force = false;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub =
      app.add_subcommand("simulate",
                         "Run a DEM scene (kind = repose | trajectory | charging) from a TOML config into an "
                         "HDF5 result (docs/scenes.md).");
  sub->add_option("config", o->file, "scene config (TOML)")->required();
  sub->add_option("--seed", o->seed,
                  "random seed, an integer in [0, 2^63 - 1] (default: the config's `seed`)");
  sub->add_flag("--force", o->force,
                "run even when the estimated particle or step count is above run.max_particles / "
                "run.max_steps");
  add_common(sub, o->common, "HDF5 result file (default: <config name>.h5 in the current folder)");
  sub->callback([o] {
    run(guarded([&]() -> int {
      apply_runtime(o->common);
      dem::scenes::set_force_limits(o->force);
      core::Config cfg = load_config(o->file, o->common);
      const std::filesystem::path out =
          o->common.out.empty()
              ? std::filesystem::path(std::filesystem::path(o->file).stem().string() + ".h5")
              : std::filesystem::path(o->common.out);
      std::optional<std::uint64_t> seed;
      if (!o->seed.empty()) seed = parse_seed(o->seed);
      const nlohmann::json j = simulate_config(cfg, out, seed);
      emit_json(o->common, j);
      if (!o->common.quiet) std::cerr << "wrote " << out.string() << "\n";
      return 0;
    }));
  });
}

namespace {
// The config kinds of the DEM module: every scene of the scene registry, and the case sweep.
[[maybe_unused]] const bool kKinds = [] {
  std::vector<std::pair<std::string, KindParser>> kinds;
  for (const auto& scene : dem::scenes::scene_registry()) kinds.emplace_back(scene.name, scene.validate);
  kinds.emplace_back("sweep", [](core::Section& r) { dem::scenes::parse_sweep_config(r); });
  return register_kinds(std::move(kinds));
}();
}  // namespace

}  // namespace stockline::app
