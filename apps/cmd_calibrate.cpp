// stockline calibrate CONFIG: fit DEM contact parameters (default: the coke-coke rolling viscous damping
// ratio eta_r) so that the repose test reproduces a measured angle of repose, with NLopt. Resumable: a
// killed run restarted with the same command answers finished evaluations from its history file.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "common.hpp"
#include "kinds.hpp"
#include "stockline/calibrate/config.hpp"
#include "stockline/calibrate/driver.hpp"
#include "stockline/core/contact_file.hpp"
#include "stockline/core/phi0_table_file.hpp"
#include "stockline/core/progress.hpp"
#if STOCKLINE_HAVE_DEM
#include "stockline/dem/scenes/material.hpp"
#endif

namespace stockline::app {

namespace {
std::string default_history(const std::string& config) {
  return std::filesystem::path(config).stem().string() + "-calibration.h5";
}
// The contact-parameter file beside the history: calibration.h5 -> calibration-contact.toml.
std::string default_contact(const std::string& history) {
  std::filesystem::path p(history);
  return (p.parent_path() / (p.stem().string() + "-contact.toml")).string();
}

struct Outcome {
  calibrate::Summary summary;
  nlohmann::json json;
  std::string contact;         // the contact-parameter file written ("" when none)
  std::vector<double> values;  // the full parameter vector at the calibrated point
  std::vector<std::string> names;
  int exit_code = 0;
};

// One calibration of a loaded `kind = "calibration"` config into history `out` (resumed when it exists),
// with the fallback parameters where the scan stops the run, and its contact-parameter file.
Outcome calibrate_one(core::Config& cfg, const std::string& config_name, const std::string& out,
                      const std::string& contact_path, int threads, bool force) {
  core::Section root = cfg.root();
  root.choice("kind", {"calibration"}, "what this config describes");
  calibrate::CalibrationProblem p = calibrate::parse_calibration(root);
  p.settings.threads = threads;
  p.settings.force = force;
  const core::Provenance prov = provenance(cfg, p.settings.seeds.empty() ? 0 : p.settings.seeds.front());
  calibrate::Driver driver(*p.objective, p.settings, out, prov);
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
        l << " " << (specs[k].alias.empty() ? specs[k].name : specs[k].alias) << "=" << std::setprecision(5)
          << e.values[k];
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
  Outcome r;
  calibrate::Summary s = driver.run(hooks);
  // Where the scan stops the run and the config names a fallback, the fallback parameters are calibrated
  // instead, in the same history (the shared evaluations are replayed).
  nlohmann::json first;
  std::string note;
  if ((s.status == "not_identifiable" || s.status == "out_of_reach") && !p.settings.fallback.empty()) {
    first = calibrate::to_json(s, *p.objective, p.settings);
    std::string from, to;
    for (const auto& f : p.settings.free) from += (from.empty() ? "" : ", ") + specs[f.index].name;
    for (auto i : p.settings.fallback) to += (to.empty() ? "" : ", ") + specs[i].name;
    note = from + ": " + s.status + " (" + s.message + "); calibrated " + to + " instead";
    if (talk) std::cerr << "calibration: " << note << "\n";
    p.settings = calibrate::fallback_settings(p.settings, *p.objective);
    calibrate::Driver again(*p.objective, p.settings, out, prov);
    again.validate();
    s = again.run(hooks);
    s.message = note + ". " + s.message;
  }
  r.values = p.settings.fixed_values;
  for (std::size_t i = 0; i < p.settings.free.size() && i < s.value.size(); ++i)
    r.values[p.settings.free[i].index] = s.value[i];
  for (const auto& sp : specs) r.names.push_back(sp.name);
  // A calibration that ended with a value leaves its contact-parameter file.
  if ((s.status == "converged" || s.status == "not_reached") && !s.value.empty()) {
    r.contact = contact_path.empty() ? default_contact(out) : contact_path;
    const calibrate::History h = calibrate::History::load(out);
    core::ContactFile f = calibrate::contact_file_of(s, *p.objective, p.settings, h);
    // Paths relative to the contact file's folder, so that the files can move together.
    const auto here = std::filesystem::absolute(r.contact).parent_path();
    f.calibration_config =
        std::filesystem::absolute(config_name).lexically_normal().lexically_relative(here).string();
    f.history = std::filesystem::absolute(out).lexically_normal().lexically_relative(here).string();
    f.note = note;
    core::write_contact_file(r.contact, f);
  }
  r.json = calibrate::to_json(s, *p.objective, p.settings);
  r.json["history"] = out;
  if (!r.contact.empty()) r.json["contact_file"] = r.contact;
  if (!first.is_null()) r.json["first_calibration"] = first, r.json["note"] = note;
  r.json["text"] = calibrate::to_text(s, *p.objective, p.settings);
  if (s.status == "not_identifiable" || s.status == "out_of_reach") {
    std::cerr << "calibration stopped: " << s.message << "\n";
    r.exit_code = static_cast<int>(core::ExitCode::kBadInput);
  } else if (s.status == "failed") {
    r.exit_code = static_cast<int>(core::ExitCode::kPhysicsFailed);
  }
  r.summary = std::move(s);
  return r;
}

std::string level_name(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// `kind = "phi0-calibration"`: one calibration per phi0 level (the base calibration config with the level
// as target angle and phi0), each with its own resumable history, then the table of every level: calibrated
// where a level's contact file exists, the built-in provisional values where it does not yet.
int calibrate_phi0_table(const std::string& file, const CommonOptions& common,
                         const std::vector<double>& only, bool force) {
  core::Config top = load_config(file, common);
  core::Section root = top.root();
  root.choice("kind", {"phi0-calibration"}, "what this config describes");
  const calibrate::Phi0Calibration pc = calibrate::parse_phi0_calibration(root);
  for (double l : only)
    if (std::find(pc.levels_deg.begin(), pc.levels_deg.end(), l) == pc.levels_deg.end())
      throw core::InputError("--levels " + level_name(l) + ": not a level of " + file);
  std::filesystem::create_directories(pc.runs_dir);
  core::Phi0TableFile table;
  nlohmann::json j;
  int code = 0;
  for (double level : pc.levels_deg) {
    const std::string tag = "phi0-" + level_name(level);
    const std::string history = (std::filesystem::path(pc.runs_dir) / (tag + ".h5")).string();
    const std::string contact = (std::filesystem::path(pc.runs_dir) / (tag + "-contact.toml")).string();
    core::Phi0Level row;
    row.phi0_deg = level;
    const bool selected = only.empty() || std::find(only.begin(), only.end(), level) != only.end();
    if (selected) {
      core::Config c = core::Config::load_file(pc.calibration);
      c.set("target_angle_deg=" + level_name(level));
      // Every level runs the same scene (only the target differs), so a new level's history starts as a
      // copy of the fullest other one: the evaluations they share (the scan) are replayed, not rerun.
      if (!std::filesystem::exists(history)) {
        std::string seed_from;
        std::int64_t most = 0;
        for (double other : pc.levels_deg) {
          const auto h = std::filesystem::path(pc.runs_dir) / ("phi0-" + level_name(other) + ".h5");
          if (other == level || !std::filesystem::exists(h)) continue;
          const auto n = static_cast<std::int64_t>(calibrate::History::load(h).evaluations().size());
          if (n > most) most = n, seed_from = h.string();
        }
        if (!seed_from.empty()) std::filesystem::copy_file(seed_from, history);
      }
      if (core::Progress::enabled()) std::cerr << "[phi0 " << level << " deg] " << history << "\n";
      std::filesystem::remove(contact);  // rewritten below when this level ends with a value
      Outcome r = calibrate_one(c, pc.calibration, history, contact, common.threads, force);
      j["levels"].push_back(r.json);
      code = std::max(code, r.exit_code);
    }
    if (std::filesystem::exists(contact)) {
      const core::ContactFile f = core::read_contact_file(contact);
      table.material = f.material;
      table.heap = f.fidelity.heap;
      row.source = "calibrated";
      row.mu_r = pc.nominal_mu_r, row.eta_r = pc.nominal_eta_r;
      for (const auto& q : f.parameters) {
        if (q.key == "material.particle_particle.rolling_friction") row.mu_r = q.value;
        if (q.key == "material.particle_particle.rolling_damping") row.eta_r = q.value;
        row.calibrated += (row.calibrated.empty() ? "" : ", ") + q.key;
        row.uncertainty = q.uncertainty;
      }
      row.status = f.status;
      row.evaluations = f.evaluations;
      row.cpu_s = f.cpu_s;
      row.contact_file =
          std::filesystem::relative(contact, std::filesystem::path(pc.table).parent_path()).string();
      row.note = f.note;
    } else {
#if STOCKLINE_HAVE_DEM  // calibrate/ builds without dem/ (the analytic objective only)
      const auto [mu_r, eta_r] = dem::scenes::Phi0Table::provisional().lookup(level);
      row.mu_r = mu_r, row.eta_r = eta_r;
#endif
      row.source = "provisional";
      row.note = "not calibrated yet: the built-in provisional values";
    }
    table.levels.push_back(row);
  }
  if (table.heap.empty()) table.heap = pc.heap;
  core::write_phi0_table(pc.table, table);
  j["table"] = pc.table;
  if (common.json) {
    emit_json(common, j);
  } else {
    std::cout << core::to_toml(table) << "table: " << pc.table << "\n";
  }
  return code;
}
}  // namespace

void register_calibrate(CLI::App& app) {
  struct Opts {
    std::string file;
    std::string contact;
    std::vector<double> levels;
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
  sub->add_option(
         "config", o->file,
         "calibration config (kind = \"calibration\"), or a phi0 table's (kind = \"phi0-calibration\")")
      ->required();
  sub->add_flag("--force", o->force, "optimise even when the scan finds the parameter not identifiable");
  sub->add_option("--contact", o->contact,
                  "contact-parameter file to write (TOML; default: <history name>-contact.toml beside the "
                  "history); scene configs take it with contact_from = \"calibration\"");
  sub->add_option(
         "--levels", o->levels,
         "phi0-calibration config: calibrate only these levels (deg) this time; the table lists every "
         "level, calibrated or provisional")
      ->delimiter(',');
  add_common(
      sub, o->common,
      "History file (HDF5, kind calibration; default: <config name>-calibration.h5); resumed if it exists");
  sub->callback([o] {
    run(guarded([&]() -> int {
      apply_runtime(o->common);
      {
        core::Config probe = load_config(o->file, o->common);
        if (probe.kind() == std::optional<std::string>("phi0-calibration"))
          return calibrate_phi0_table(o->file, o->common, o->levels, o->force);
      }
      core::Config cfg = load_config(o->file, o->common);
      const std::string out = o->common.out.empty() ? default_history(o->file) : o->common.out;
      Outcome r = calibrate_one(cfg, o->file, out, o->contact, o->common.threads, o->force);
      if (o->common.json) {
        r.json.erase("text");
        emit_json(o->common, r.json);
      } else {
        std::cout << r.json["text"].get<std::string>() << "history: " << out << "\n";
        if (!r.contact.empty()) std::cout << "contact parameters: " << r.contact << "\n";
      }
      return r.exit_code;
    }));
  });
}

namespace {
[[maybe_unused]] const bool kKinds = register_kinds({
    {"calibration", [](core::Section& r) { calibrate::parse_calibration(r); }},
    {"phi0-calibration", [](core::Section& r) { calibrate::parse_phi0_calibration(r); }},
});
}  // namespace

}  // namespace stockline::app
