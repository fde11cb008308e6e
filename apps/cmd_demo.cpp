// stockline demo: the end-to-end job on the embedded default config (configs/demo/*.toml):
// calibrate -> quick DEM charging (and a replica with the next seed) -> refit on the replica -> growth model
// -> validation beside the floor -> figures + report.
// Each step is the subcommand a user would run by hand, run as a child process with its own result file.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "common.hpp"
#include "demo_configs.hpp"
#include "stockline/core/config.hpp"
#include "stockline/core/store.hpp"
#include "subprocess.hpp"

namespace stockline::app {

namespace fs = std::filesystem;

namespace {

struct DemoOptions {
  std::string out = "demo-out";
  std::vector<std::string> sets;
  int threads = 0;
  bool json = false;
  bool quiet = false;
  bool fresh = false;
  bool skip_calibration = false;
};

struct StepResult {
  std::string name;
  std::string command;
  double wall_s = 0.0;
  double cpu_s = 0.0;  // CPU time of the step's process, all threads
  int exit_code = 0;
  bool reused = false;
  std::string rerun_reason;  // why a step with a result on disk was run again
  nlohmann::json summary;
};

const std::vector<std::string> kConfigNames = {"calibration", "charging", "growth"};

std::string shell_join(const std::vector<std::string>& args) {
  std::string s = "stockline";
  for (const auto& a : args) s += " " + (a.find(' ') == std::string::npos ? a : "'" + a + "'");
  return s;
}

// FNV-1a, 64 bit: a stable digest of a step's inputs (the same text gives the same key on every build).
std::string digest(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001b3ull;
  std::ostringstream o;
  o << std::hex << std::setw(16) << std::setfill('0') << h;
  return o.str();
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

double children_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

// The charging config's seed after the demo's --set overrides (the replica runs with the next one).
long charging_seed(const std::string& config, const std::vector<std::string>& sets) {
  core::Config c = core::Config::load_file(config);
  for (const auto& s : sets) c.set(s);
  return static_cast<long>(c.root().integer_or("seed", 1, 0, std::int64_t{1} << 62, "insertion seed"));
}

const nlohmann::json* find_step(const std::vector<StepResult>& results, const std::string& id) {
  for (const auto& r : results)
    if (r.name.rfind(id, 0) == 0) return &r.summary;
  return nullptr;
}

// The report's first page: what was calibrated, which run used it, what the charging cost, and the
// volume-ratio error of each model beside the floor.
std::string headline(const std::vector<StepResult>& results, const fs::path& out, bool calibrated) {
  std::ostringstream md;
  md << "## Headline\n\n| quantity | value | where it comes from |\n|---|---|---|\n";
  const nlohmann::json* cal = find_step(results, "calibrate");
  std::string key = "material.particle_particle.rolling_damping";
  if (cal && cal->contains("parameters") && !cal->at("parameters").empty()) {
    const auto& p = cal->at("parameters")[0];
    key = p.value("name", key);
    md << "| calibrated " << p.value("alias", key) << " (`" << key << "`) | **"
       << fixed(p.value("value", NAN), 3) << " +- " << fixed(p.value("uncertainty", NAN), 3)
       << "** | `calibrate`: status " << cal->value("status", "?") << ", target "
       << fixed(cal->value("target_angle_deg", NAN), 2) << " deg, "
       << (cal->contains("evaluations") ? cal->at("evaluations").value("total", 0) : 0) << " evaluations, "
       << fixed(cal->value("cpu_s", NAN), 0) << " s CPU; `" << cal->value("contact_file", std::string("?"))
       << "` |\n";
    if (cal->contains("recheck"))
      md << "| angle at the calibrated value | " << fixed(cal->at("recheck").value("mean_angle_deg", NAN), 2)
         << " +- " << fixed(cal->at("recheck").value("stderr_deg", NAN), 2)
         << " deg | fresh seeds (re-check) |\n";
  } else if (!calibrated) {
    md << "| calibration | skipped (`--skip-calibration`) | the committed `configs/calibration-contact.toml` "
          "|\n";
  }
  // Which run used it: the value the charging result holds.
  const fs::path ch = out / "charging.h5";
  if (fs::exists(ch)) {
    try {
      core::H5Reader r(ch);
      const auto pp = r.doubles("/contact/particle_particle");
      std::string from = r.has_attr("/", "contact_from") ? r.attr_string("/", "contact_from") : "?";
      std::string file = r.exists("/contact/calibration_file") ? r.string("/contact/calibration_file") : "";
      md << "| eta_r, mu_r used by the charging run | " << fixed(pp.at(3), 3) << ", " << fixed(pp.at(2), 4)
         << " | `charging.h5` `/contact/particle_particle` (contact_from = " << from
         << (file.empty() ? "" : ", `" + file + "`") << ") |\n";
    } catch (const std::exception& e) {
      md << "| charging run's contact parameters | unreadable | " << e.what() << " |\n";
    }
  }
  for (const auto& r : results)
    if (r.name.rfind("charge", 0) == 0) {
      const auto& s = r.summary;
      md << "| charging cost" << (r.name.find("replica") != std::string::npos ? ", replica" : "") << " | "
         << fixed(r.wall_s, 0) << " s wall, " << fixed(r.cpu_s, 0) << " s CPU"
         << (r.reused ? " (reused)" : "") << " | "
         << (s.contains("circles_done") ? s["circles_done"].dump() : "?") << " circles, case "
         << s.value("case_name", std::string("?")) << " |\n";
    }
  if (const nlohmann::json* v = find_step(results, "validate")) {
    // Er per model and mode beside the floor, both readings of V (validate's mean over the circles).
    const bool floor = v->value("floor_known", false);
    for (const char* reading : {"circle", "cumulative"}) {
      const std::string key = std::string("mean_er_") + reading;
      if (!v->contains(key)) continue;
      const auto& m = v->at(key);
      auto pc = [&](const std::string& col) {
        return m.contains(col) && m.at(col).is_number() ? fixed(100.0 * m.at(col).get<double>(), 1) + " %"
                                                        : std::string("-");
      };
      const std::string what = std::string("`validate`, mean over ") +
                               std::to_string(v->value("circles", 0)) + " circles, V " +
                               (std::string(reading) == "circle" ? "of the circle" : "up to the circle");
      md << "| Er floor, free / one-step (DEM against DEM, V "
         << (std::string(reading) == "circle" ? "of the circle" : "up to the circle") << ") | "
         << (floor ? "**" + pc("floor") + "** / " + pc("floor-1step") : std::string("not known (no replica)"))
         << " | " << what << " |\n";
      md << "| Er do-nothing (line k - 1 as line k) | " << pc("do-nothing") << " | " << what << " |\n";
      for (const char* model : {"self-adaption", "one-line", "two-line"})
        md << "| Er " << model << ", free run / one-step | **" << pc(std::string(model) + " free")
           << "** / **" << pc(std::string(model) + " 1step") << "** | " << what << " |\n";
    }
  }
  md << "\n";
  return md.str();
}

int run_demo(const DemoOptions& o) {
  const fs::path out = fs::absolute(o.out);
  const fs::path cfg_dir = out / "configs", fig_dir = out / "figures";
  fs::create_directories(cfg_dir);
  fs::create_directories(fig_dir);
  // The embedded configs, written out so that every step can be rerun by hand.
  for (const auto& c : kDemoConfigs) {
    if (c.name.empty()) continue;
    std::ofstream(cfg_dir / std::string(c.name)) << c.text;
  }
  // --set NAME.key=value goes to config NAME (calibration, charging, growth).
  std::map<std::string, std::vector<std::string>> sets;
  for (const auto& s : o.sets) {
    const auto dot = s.find('.');
    const std::string target = dot == std::string::npos ? "" : s.substr(0, dot);
    if (std::find(kConfigNames.begin(), kConfigNames.end(), target) == kConfigNames.end())
      throw core::InputError("--set " + s +
                             ": the demo's overrides start with the config they change: "
                             "calibration., charging. or growth. (e.g. --set charging.charge.circles=10)");
    sets[target].push_back(s.substr(dot + 1));
  }
  auto cfg = [&](const std::string& name) { return (cfg_dir / (name + ".toml")).string(); };
  auto common = [&](const std::string& name, std::vector<std::string> args) {
    for (const auto& s : sets[name]) args.insert(args.end(), {"--set", s});
    if (o.threads > 0) args.insert(args.end(), {"--threads", std::to_string(o.threads)});
    return args;
  };
  struct Step {
    std::string name;
    std::vector<std::string> args;
    std::vector<fs::path> products;  // removed before a rerun with other inputs
    std::string config;              // demo config it reads ("" for none)
  };
  const fs::path contact = out / "calibration-contact.toml";
  std::vector<Step> steps;
  if (!o.skip_calibration)
    steps.push_back(
        {"calibrate eta_r on the repose heap",
         common("calibration", {"calibrate", cfg("calibration"), "--out", (out / "calibration.h5").string(),
                                "--contact", contact.string()}),
         {out / "calibration.h5", contact},
         "calibration"});
  // The charging run takes the contact parameters by reference: the calibration just made, or with
  // --skip-calibration the committed one beside the config.
  std::vector<std::string> charge = {"simulate", cfg("charging"), "--out", (out / "charging.h5").string()};
  if (!o.skip_calibration)
    charge.insert(charge.end(), {"--set", "material.calibration_file=" + contact.string()});
  steps.push_back({"charge the furnace with the calibrated material (quick DEM, NA-3)",
                   common("charging", charge),
                   {out / "charging.h5"},
                   "charging"});
  // A replica of the charging run with the next seed: the laws are fitted on it (so the validation is out
  // of sample), and validate measures the floor (what two DEM realisations of the case differ by) from it.
  std::vector<std::string> replica = charge;
  replica[3] = (out / "charging-replica.h5").string();  // {"simulate", config, "--out", file, ...}
  replica.insert(replica.end(),
                 {"--seed", std::to_string(charging_seed(cfg("charging"), sets["charging"]) + 1)});
  steps.push_back({"charge a replica with the next seed (the laws' fit run, and the floor)",
                   common("charging", replica),
                   {out / "charging-replica.h5"},
                   "charging"});
  // --skip-nonfinite: the first circle or two of a quick run may have no measurable outer flank (NaN angle).
  steps.push_back(
      {"refit the angle laws (Eq. 9) on the replica",
       common("", {"refit", (out / "charging-replica.h5").string(), "--out", (out / "coeffs.toml").string(),
                   "--report", (out / "refit.h5").string(), "--skip-nonfinite"}),
       {out / "refit.h5", out / "coeffs.toml"},
       ""});
  steps.push_back({"grow the stock lines with the refitted laws (self-adaption model and baselines)",
                   common("growth", {"growth", cfg("growth"), "--set",
                                     "angles.law_file=" + (out / "coeffs.toml").string(), "--set",
                                     "trajectory.dem_file=" + (out / "charging.h5").string(), "--out",
                                     (out / "model.h5").string()}),
                   {out / "model.h5"},
                   "growth"});
  steps.push_back(
      {"validate against the DEM stock lines (Eq. 14-18), floor from the replica",
       common("", {"validate", (out / "model.h5").string(), (out / "charging.h5").string(), "--replica",
                   (out / "charging-replica.h5").string(), "--out", (out / "validation.h5").string()}),
       {out / "validation.h5"},
       ""});

  std::vector<StepResult> results;
  const auto t0 = std::chrono::steady_clock::now();
  // Each step's key digests its command, the text of the config it reads and the previous step's key, so
  // a change anywhere (a --set, an edited config, a rerun upstream with other inputs) reruns that step and
  // every step after it.
  std::string key;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const Step& s = steps[i];
    StepResult r;
    r.name = s.name;
    r.command = shell_join(s.args);
    key = digest(key + "\n" + r.command + "\n" + (s.config.empty() ? "" : read_text(cfg(s.config))));
    const fs::path summary_file = s.products.front().string() + ".summary.json";
    bool have = fs::exists(summary_file);
    for (const auto& p : s.products) have = have && fs::exists(p);
    nlohmann::json old;
    if (have) old = nlohmann::json::parse(read_text(summary_file), nullptr, false);
    const bool same = have && old.is_object() && old.value("demo_inputs_key", std::string()) == key;
    if (!o.fresh && same) {
      r.reused = true;
      r.summary = old;
      r.wall_s = r.summary.value("demo_wall_s", 0.0);
      r.cpu_s = r.summary.value("demo_cpu_s", 0.0);
      std::cerr << "[demo " << i + 1 << "/" << steps.size() << "] " << s.name << ": reusing "
                << s.products.front() << " (same inputs)\n";
    } else {
      if (have) {
        r.rerun_reason = o.fresh ? "--fresh" : "its inputs changed";
        std::cerr << "[demo " << i + 1 << "/" << steps.size() << "] " << s.name << ": " << r.rerun_reason
                  << ", running it again\n";
      }
      // A result made from other inputs is removed, so that nothing resumes from it (a calibration history
      // of another set-up would be refused, a stale file would be reused).
      if (have || o.fresh)
        for (const auto& p : s.products) fs::remove(p);
      fs::remove(summary_file);
      std::vector<std::string> args = s.args;
      if (o.quiet) args.push_back("--quiet");
      args.push_back("--json");
      std::cerr << "[demo " << i + 1 << "/" << steps.size() << "] " << s.name << "\n    $ " << r.command
                << "\n";
      const double cpu0 = children_cpu_s();
      ChildResult c = run_self(args);
      r.cpu_s = children_cpu_s() - cpu0;
      r.wall_s = c.wall_s;
      r.exit_code = c.exit_code;
      try {
        r.summary = nlohmann::json::parse(c.stdout_text);
      } catch (...) {
        r.summary = {{"stdout", c.stdout_text}};
      }
      if (c.exit_code != 0) {
        std::cerr << "[demo] step failed with exit code " << c.exit_code
                  << "; the files written so far are in " << out << "\n";
        results.push_back(r);
        break;
      }
      if (s.products.front() == out / "calibration.h5" && r.summary.is_object()) {
        double cpu = 0;
        try {
          core::H5Reader h(out / "calibration.h5");
          for (double x : h.doubles("/evaluations/cpu_s"))
            if (std::isfinite(x)) cpu += x;
        } catch (...) {
          cpu = r.cpu_s;
        }
        r.summary["cpu_s"] = cpu;
      }
      r.summary["demo_wall_s"] = r.wall_s;
      r.summary["demo_cpu_s"] = r.cpu_s;
      r.summary["demo_inputs_key"] = key;
      std::ofstream(summary_file) << r.summary.dump(2);
    }
    std::cerr << "[demo " << i + 1 << "/" << steps.size() << "] done in " << std::fixed
              << std::setprecision(1) << r.wall_s << " s\n";
    results.push_back(r);
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const bool ok = results.size() == steps.size() && results.back().exit_code == 0;

  // Figures.
  std::vector<std::string> pngs;
  if (ok) {
    std::vector<std::string> plot_args = {"plot", "--out", fig_dir.string()};
    for (const auto& s : steps) plot_args.push_back(s.products.front().string());
    ChildResult c = run_self(plot_args);
    std::istringstream is(c.stdout_text);
    for (std::string line; std::getline(is, line);)
      if (line.size() > 4 && line.substr(line.size() - 4) == ".png") pngs.push_back(line);
  }

  // Report: the headline table first, then the steps, the figures and each step's summary.
  std::ostringstream md;
  md << "# stockline demo report\n\nstockline " << core::version() << " (" << core::git_revision() << "), "
     << core::utc_now_iso8601() << ", total " << std::fixed << std::setprecision(1) << total
     << " s wall.\n\n";
  md << headline(results, out, !o.skip_calibration);
  md << "## Steps\n\n| step | wall time [s] | CPU [s] | exit | command |\n|---|---:|---:|---:|---|\n";
  for (const auto& r : results)
    md << "| " << r.name << (r.reused ? " (reused: same inputs)" : "")
       << (r.rerun_reason.empty() ? "" : " (rerun: " + r.rerun_reason + ")") << " | " << fixed(r.wall_s, 1)
       << " | " << fixed(r.cpu_s, 1) << " | " << r.exit_code << " | `" << r.command << "` |\n";
  md << "\n## Figures\n\n";
  for (const auto& p : pngs)
    md << "![" << fs::path(p).stem().string() << "](" << fs::relative(p, out).string() << ")\n\n";
  md << "## Scaling up\n\nThe configs used are in `configs/`. The paper's full set-up is in the repository's "
        "`configs/cases/*-paper.toml`; see `stockline demo --help`.\n\n";
  md << "## Step summaries (JSON)\n\n";
  for (const auto& r : results) md << "### " << r.name << "\n\n```json\n" << r.summary.dump(2) << "\n```\n\n";
  std::ofstream(out / "report.md") << md.str();
  nlohmann::json j = {{"ok", ok}, {"out", out.string()}, {"total_wall_s", total}, {"figures", pngs}};
  for (const auto& r : results)
    j["steps"].push_back({{"name", r.name},
                          {"wall_s", r.wall_s},
                          {"cpu_s", r.cpu_s},
                          {"exit_code", r.exit_code},
                          {"reused", r.reused},
                          {"rerun_reason", r.rerun_reason},
                          {"summary", r.summary}});
  std::ofstream(out / "summary.json") << j.dump(2);
  std::cerr << "[demo] " << (ok ? "finished" : "stopped") << " in " << total
            << " s; report: " << (out / "report.md") << ", figures: " << fig_dir << "\n";
  if (o.json) std::cout << j.dump(2) << std::endl;
  if (ok) return 0;
  return results.empty() ? 1 : results.back().exit_code;
}

}  // namespace

void register_demo(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  auto* sub = app.add_subcommand(
      "demo",
      "The seed's method end to end on the embedded default config, in minutes on 2 cores:\n"
      "  1. calibrate the coke-coke rolling damping eta_r (the seed's parameter) against NA-3's natural "
      "repose\n"
      "     angle (34.5 deg) on the cheapest heap where the scan finds it identifiable (40 g on an 80 mm "
      "disk,\n"
      "     4 replicates; docs/calibration.md); it writes a contact-parameter file;\n"
      "  2. a quick DEM charging run of the 1/15 scaled furnace (case NA-3: thin 10 deg sector, coarse\n"
      "     particles, 12 circles) that takes that file by reference (contact_from = \"calibration\");\n"
      "  3. a replica of that run with the next seed;\n"
      "  4. refit the quadratic angle-height laws (Eq. 9) to the replica's angles (out of sample);\n"
      "  5. the self-adaption growth model (and the one-line and two-line baselines) with those laws;\n"
      "  6. the volume-ratio error (Eq. 14-18) of each model against the first run's stock lines, free run\n"
      "     and one-step, beside the floor (the first run against the replica) and do-nothing;\n"
      "  then PNG figures, report.md (a headline table first) and summary.json in the output folder.\n"
      "Each step's result is reused when its inputs are the same (its command, the text of its config and "
      "the\n"
      "steps before it): a killed demo resumes, and a changed --set reruns that step and every step after "
      "it;\n"
      "--fresh reruns all. Scaling up: the configs are written to OUT/configs/; change them with\n"
      "--set calibration.KEY=V, --set charging.KEY=V, --set growth.KEY=V, or run the steps by hand with the\n"
      "paper's set-up in configs/cases/*-paper.toml (full size distribution, quarter model, 15 circles; "
      "hours to\n"
      "days on 2 cores; docs/accuracy-vs-time.md says what each fidelity costs).");
  sub->add_option("--out,-o", o->out, "output folder (default: demo-out)")->each([](const std::string& v) {
    announce_missing_folder(v, true);
  });
  sub->add_option("--set", o->sets,
                  "override a demo config value: calibration.KEY=V, charging.KEY=V, growth.KEY=V");
  sub->add_option("--threads", o->threads, "OpenMP threads per step (0: all cores)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--json", o->json, "print the summary as JSON on stdout");
  sub->add_flag("--quiet,-q", o->quiet, "no progress lines from the steps");
  sub->add_flag("--fresh", o->fresh, "rerun every step even if its result exists");
  sub->add_flag("--skip-calibration", o->skip_calibration,
                "no calibration step: the charging run takes the committed calibration-contact.toml");
  sub->callback([o] { run(guarded([&] { return run_demo(*o); })); });
}

}  // namespace stockline::app
