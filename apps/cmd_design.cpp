// stockline design CONFIG: find the charging program (ring chute angles, circles, masses) whose stock line,
// predicted by the growth model, matches a target profile (docs/design.md). Writes the design HDF5 file
// (history, result, candidates, identifiability, predicted lines), the program as [[charging.rings]] and a
// growth config that charges it.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "common.hpp"
#include "kinds.hpp"
#include "stockline/core/progress.hpp"
#include "stockline/design/config.hpp"
#include "stockline/design/designer.hpp"
#include "stockline/design/results_io.hpp"

namespace stockline::app {

namespace {

namespace fs = std::filesystem;

// FNV-1a over the bits of the target, so that a history of another target is not resumed.
std::string digest(const std::vector<double>& a, const std::vector<double>& b) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const auto* v : {&a, &b})
    for (double x : *v) {
      unsigned char bytes[sizeof(double)];
      std::memcpy(bytes, &x, sizeof x);
      for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ULL;
    }
  char out[24];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

void write_text(const fs::path& f, const std::string& text) {
  const fs::path tmp = f.string() + ".tmp";
  {
    std::ofstream o(tmp);
    if (!o) throw core::InputError(f.string() + ": cannot be written");
    o << text;
    if (!o) throw core::InputError(f.string() + ": write failed");
  }
  fs::rename(tmp, f);
}

}  // namespace

void register_design(CLI::App& app) {
  struct Opts {
    std::string file;
    std::string program;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand(
      "design",
      "Design a charging program (config kind \"design\"): NLopt over the growth model finds the ring chute "
      "angles, circles and masses whose predicted stock line matches a target profile (a CSV file, a growth "
      "result or a DEM charging result); reports whether other programs give the same profile. Writes the "
      "design history (resumable: rerun the same command), the program as [[charging.rings]] and a growth "
      "config. Exit 2 for an unreachable target or bounds that exclude every feasible program.");
  sub->add_option("config", o->file, "design config (TOML, kind = \"design\")")->required();
  sub->add_option(
      "--program", o->program,
      "the program as [[charging.rings]] (default: <out stem>-program.toml beside --out); a growth "
      "config that charges it goes beside it as <stem>-growth.toml");
  add_common(sub, o->common,
             "HDF5 design file: history and result (default: <config name>.h5); an existing one of the same "
             "set-up is resumed");
  sub->callback([o] {
    run(guarded([&] {
      apply_runtime(o->common);
      core::Config cfg = load_config(o->file, o->common);
      core::Section root = cfg.root();
      root.choice("kind", {"design"}, "what this config describes");
      design::DesignConfig dc = design::parse_design_config(root);
      growth::load_dem_inputs(dc.growth);
      const fs::path out = o->common.out.empty() ? fs::path(fs::path(o->file).stem().string() + ".h5")
                                                 : fs::path(o->common.out);
      fs::path prog_file = o->program.empty() ? out.parent_path() / (out.stem().string() + "-program.toml")
                                              : fs::path(o->program);
      const fs::path growth_file = out.parent_path() / (out.stem().string() + "-growth.toml");
      design::DesignOptions opt;
      opt.history_file = out;
      opt.provenance = provenance(cfg, dc.optimizer.seed);
      for (const auto& e : cfg.resolved())
        if (e.path != "optimizer.max_time_s") opt.signature.emplace_back(e.path, e.value);
      opt.signature.emplace_back("target.content", digest(dc.target.r, dc.target.value));
      std::unique_ptr<core::Progress> prog;
      std::string current;
      opt.progress = [&](const std::string& stage, std::size_t n, double best) {
        if (stage != current) {
          if (prog) prog->finish();
          prog = std::make_unique<core::Progress>("design " + stage, 0.0, "evaluations", 2.0);
          current = stage;
        }
        std::ostringstream d;
        d << "best " << best;
        prog->update(static_cast<double>(n), d.str());
      };
      design::DesignResult res = design::run_design(dc, opt);
      if (prog) prog->finish();

      const std::string program = design::program_toml(res.best);
      const std::string growth_cfg = design::growth_config_text(cfg, dc, res.best);
      design::save_history(out, opt.provenance, res.history,
                           [&](core::H5Writer& w) { design::write_design(w, dc, res, program, growth_cfg); });
      if (!prog_file.parent_path().empty()) fs::create_directories(prog_file.parent_path());
      write_text(prog_file, "# written by `stockline design " + o->file + "`: " + design::describe(res.best) +
                                "\n" + program);
      write_text(growth_file, growth_cfg);

      const bool vol = dc.objective.measure == design::Measure::kVolume;
      auto err = [&](double e) {
        std::ostringstream s;
        s << std::setprecision(4) << (vol ? 100.0 * e : 1e3 * e) << (vol ? " %" : " mm");
        return s.str();
      };
      for (const auto& w : res.warnings) std::cerr << "warning: " << w << "\n";
      std::cerr << "design: " << res.status << ": " << res.message << "\n"
                << "  best program: " << design::describe(res.best) << "\n"
                << "  error: " << err(res.best_error) << " ("
                << (vol ? "revolved volume between lines / target volume" : "RMS thickness") << ")\n"
                << "  " << res.identifiability.summary << "\n"
                << "  evaluations: " << res.evaluations << " computed, " << res.replayed
                << " from the history; " << std::fixed << std::setprecision(2) << res.wall_s << " s\n"
                << "wrote " << out.string() << ", " << prog_file.string() << ", " << growth_file.string()
                << "\n";

      nlohmann::json j;
      j["status"] = res.status;
      j["message"] = res.message;
      j["out"] = out.string();
      j["program_file"] = prog_file.string();
      j["growth_config"] = growth_file.string();
      j["error"] = res.best_error;
      j["error_units"] = vol ? "1" : "m";
      j["accept"] = dc.objective.accept;
      for (const auto& r : res.best)
        j["program"].push_back({{"chute_angle_deg", r.chute_angle_deg},
                                {"circles", r.circles},
                                {"mass_per_circle_kg", r.mass_per_circle_kg}});
      j["identifiability"] = {{"unique", res.identifiability.unique},
                              {"distinct", res.identifiability.distinct},
                              {"equivalent", res.identifiability.equivalent},
                              {"summary", res.identifiability.summary},
                              {"angle_min_deg", res.identifiability.spread.angle_min_deg},
                              {"angle_max_deg", res.identifiability.spread.angle_max_deg},
                              {"circles_min", res.identifiability.spread.circles_min},
                              {"circles_max", res.identifiability.spread.circles_max}};
      for (const auto& c : res.candidates) {
        nlohmann::json cj;
        cj["error"] = c.error;
        cj["cluster"] = c.cluster;
        cj["stage"] = c.stage;
        for (const auto& r : c.program)
          cj["program"].push_back({{"chute_angle_deg", r.chute_angle_deg},
                                   {"circles", r.circles},
                                   {"mass_per_circle_kg", r.mass_per_circle_kg}});
        j["candidates"].push_back(cj);
      }
      j["evaluations"] = res.evaluations;
      j["replayed"] = res.replayed;
      j["wall_s"] = res.wall_s;
      j["warnings"] = res.warnings;
      emit_json(o->common, j);
      if (res.status == "unreachable") {
        std::cerr << "error: " << res.message << "\n";
        return static_cast<int>(core::ExitCode::kBadInput);
      }
      return 0;
    }));
  });
}

namespace {
[[maybe_unused]] const bool kKinds =
    register_kinds({{"design", [](core::Section& r) { design::parse_design_config(r); }}});
}  // namespace

}  // namespace stockline::app
