// stockline calibrate CONFIG: fit DEM contact parameters (default: the coke-coke rolling viscous damping
// ratio eta_r) so that the repose test reproduces a measured angle of repose, with NLopt. Resumable: a
// killed run restarted with the same command answers finished evaluations from its history file.
#include "common.hpp"

#if STOCKLINE_HAVE_CALIBRATE
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "stockline/calibrate/config.hpp"
#include "stockline/calibrate/driver.hpp"
#include "stockline/core/progress.hpp"
#endif

namespace stockline::app {

#if STOCKLINE_HAVE_CALIBRATE
namespace {
std::string default_history(const std::string& config) {
  return std::filesystem::path(config).stem().string() + "-calibration.h5";
}
}  // namespace
#endif

void register_calibrate(CLI::App& app) {
  struct Opts {
    std::string file;
    bool force = false;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand(
      "calibrate",
      "Calibrate DEM contact parameters (default: the coke-coke rolling damping eta_r) against a measured "
      "angle of "
      "repose with NLopt: sensitivity scan, optimisation with common random numbers, re-check with fresh "
      "seeds. "
      "Rerunning the same command resumes an interrupted calibration from its history file.");
  sub->add_option("config", o->file, "calibration config (kind = \"calibration\")")->required();
  sub->add_flag("--force", o->force, "optimise even when the scan finds the parameter not identifiable");
  add_common(
      sub, o->common,
      "History file (HDF5, kind calibration; default: <config name>-calibration.h5); resumed if it exists");
#if STOCKLINE_HAVE_CALIBRATE
  sub->callback([o] {
    run(guarded([&]() -> int {
      apply_runtime(o->common);
      core::Config cfg = load_config(o->file, o->common);
      core::Section root = cfg.root();
      root.choice("kind", {"calibration"}, "what this config describes");
      calibrate::CalibrationProblem p = calibrate::parse_calibration(root);
      p.settings.threads = o->common.threads;
      p.settings.force = o->force;
      const std::string out = o->common.out.empty() ? default_history(o->file) : o->common.out;
      calibrate::Driver driver(*p.objective, p.settings, out,
                               provenance(cfg, p.settings.seeds.empty() ? 0 : p.settings.seeds.front()));
      driver.validate();  // every refusal happens here, before any simulation
      const auto& specs = p.objective->parameters();
      calibrate::Hooks hooks;
      const bool talk = core::Progress::enabled();
      hooks.log = [talk](const std::string& m) {
        if (talk) std::cerr << m << "\n";
      };
      hooks.on_evaluation = [&, talk](const calibrate::Evaluation& e, bool replayed, int index) {
        if (!talk) return;
        std::ostringstream l;
        l << "[" << index << "] " << e.phase;
        for (std::size_t k = 0; k < specs.size(); ++k) {
          bool show = false;
          for (const auto& f : p.settings.free) show = show || f.index == k;
          if (show || e.phase == calibrate::kPhaseCandidates)
            l << " " << specs[k].name << "=" << std::setprecision(5) << e.values[k];
        }
        if (e.ok())
          l << "  angle " << std::fixed << std::setprecision(2) << e.mean_deg() << " +- " << e.stderr_deg()
            << " deg";
        else
          l << "  FAILED (" << (e.messages.empty() ? "" : e.messages.front()) << ")";
        l << (replayed ? "  [from history]"
                       : "  (" + std::to_string(static_cast<int>(std::lround(e.wall_s))) + " s)");
        std::cerr << l.str() << "\n";
      };
      const calibrate::Summary s = driver.run(hooks);
      if (o->common.json) {
        auto j = calibrate::to_json(s, *p.objective, p.settings);
        j["history"] = out;
        emit_json(o->common, j);
      } else {
        std::cout << calibrate::to_text(s, *p.objective, p.settings) << "history: " << out << "\n";
      }
      if (s.status == "not_identifiable" || s.status == "out_of_reach") {
        std::cerr << "calibration stopped: " << s.message << "\n";
        return static_cast<int>(core::ExitCode::kBadInput);
      }
      if (s.status == "failed") return static_cast<int>(core::ExitCode::kPhysicsFailed);
      return 0;
    }));
  });
#else
  sub->callback(
      [] { run(guarded([]() -> int { not_built("stockline calibrate", "calibrate/, issue 5"); })); });
#endif
}

}  // namespace stockline::app
