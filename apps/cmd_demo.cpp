// stockline demo: the end-to-end job on the embedded default config (configs/demo/*.toml):
// calibrate -> quick DEM charging -> refit -> growth model -> validation -> figures + report.
// Each step is the subcommand a user would run by hand, run as a child process with its own result file.
#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "common.hpp"
#include "demo_configs.hpp"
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
  int exit_code = 0;
  bool reused = false;
  nlohmann::json summary;
};

const std::vector<std::string> kConfigNames = {"calibration", "charging", "growth"};

std::string shell_join(const std::vector<std::string>& args) {
  std::string s = "stockline";
  for (const auto& a : args) s += " " + (a.find(' ') == std::string::npos ? a : "'" + a + "'");
  return s;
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
                             "calibration., charging. or growth. (e.g. --set charging.circles=10)");
    sets[target].push_back(s.substr(dot + 1));
  }
  auto cfg = [&](const std::string& name) { return (cfg_dir / (name + ".toml")).string(); };
  auto common = [&](const std::string& name, std::vector<std::string> args) {
    for (const auto& s : sets[name]) args.insert(args.end(), {"--set", s});
    if (o.threads > 0) args.insert(args.end(), {"--threads", std::to_string(o.threads)});
    if (o.quiet) args.push_back("--quiet");
    args.push_back("--json");
    return args;
  };
  struct Step {
    std::string name;
    std::vector<std::string> args;
    fs::path product;
  };
  std::vector<Step> steps;
  if (!o.skip_calibration)
    steps.push_back(
        {"calibrate the rolling friction on a small heap",
         common("calibration", {"calibrate", cfg("calibration"), "--out", (out / "calibration.h5").string()}),
         out / "calibration.h5"});
  steps.push_back({"quick DEM charging run",
                   common("charging", {"simulate", cfg("charging"), "--out", (out / "charging.h5").string()}),
                   out / "charging.h5"});
  // --skip-nonfinite: the first circle or two of a quick run may have no measurable outer flank (NaN angle).
  steps.push_back(
      {"refit the angle laws (Eq. 9)",
       common("", {"refit", (out / "charging.h5").string(), "--out", (out / "coeffs.toml").string(),
                   "--report", (out / "refit.h5").string(), "--skip-nonfinite"}),
       out / "refit.h5"});
  steps.push_back({"self-adaption growth model with the refitted laws",
                   common("growth", {"growth", cfg("growth"), "--set",
                                     "angles.law_file=" + (out / "coeffs.toml").string(), "--set",
                                     "trajectory.dem_file=" + (out / "charging.h5").string(), "--out",
                                     (out / "model.h5").string()}),
                   out / "model.h5"});
  steps.push_back({"validation against the DEM stock lines (Eq. 14-18)",
                   common("", {"validate", (out / "model.h5").string(), (out / "charging.h5").string(),
                               "--out", (out / "validation.h5").string()}),
                   out / "validation.h5"});

  std::vector<StepResult> results;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const Step& s = steps[i];
    StepResult r;
    r.name = s.name;
    r.command = shell_join(s.args);
    const fs::path summary_file = s.product.string() + ".summary.json";
    if (!o.fresh && fs::exists(s.product) && fs::exists(summary_file)) {
      r.reused = true;
      r.summary = nlohmann::json::parse(std::ifstream(summary_file));
      r.wall_s = r.summary.value("demo_wall_s", 0.0);
      std::cerr << "[demo " << i + 1 << "/" << steps.size() << "] " << s.name << ": reusing " << s.product
                << "\n";
    } else {
      std::cerr << "[demo " << i + 1 << "/" << steps.size() << "] " << s.name << "\n    $ " << r.command
                << "\n";
      ChildResult c = run_self(s.args);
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
      r.summary["demo_wall_s"] = r.wall_s;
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
    for (const auto& s : steps) plot_args.push_back(s.product.string());
    ChildResult c = run_self(plot_args);
    std::istringstream is(c.stdout_text);
    for (std::string line; std::getline(is, line);)
      if (line.size() > 4 && line.substr(line.size() - 4) == ".png") pngs.push_back(line);
  }

  // Report.
  std::ostringstream md;
  md << "# stockline demo report\n\nstockline " << core::version() << " (" << core::git_revision() << "), "
     << core::utc_now_iso8601() << ", total " << std::fixed << std::setprecision(1) << total << " s.\n\n";
  md << "| step | wall time [s] | exit | command |\n|---|---:|---:|---|\n";
  for (const auto& r : results)
    md << "| " << r.name << (r.reused ? " (reused)" : "") << " | " << r.wall_s << " | " << r.exit_code
       << " | `" << r.command << "` |\n";
  md << "\n## Results\n\n";
  for (const auto& r : results) md << "### " << r.name << "\n\n```json\n" << r.summary.dump(2) << "\n```\n\n";
  md << "## Figures\n\n";
  for (const auto& p : pngs)
    md << "![" << fs::path(p).stem().string() << "](" << fs::relative(p, out).string() << ")\n\n";
  md << "## Scaling up\n\nThe configs used are in `configs/`. The paper's full set-up is in the repository's "
        "`configs/cases/*-paper.toml`; see `stockline demo --help`.\n";
  std::ofstream(out / "report.md") << md.str();
  nlohmann::json j = {{"ok", ok}, {"out", out.string()}, {"total_wall_s", total}, {"figures", pngs}};
  for (const auto& r : results)
    j["steps"].push_back({{"name", r.name},
                          {"wall_s", r.wall_s},
                          {"exit_code", r.exit_code},
                          {"reused", r.reused},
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
      "The end-to-end job on the embedded default config, in minutes on 2 cores:\n"
      "  1. calibrate the coke-coke rolling friction mu_r against the 34 deg angle of repose on a small "
      "heap\n"
      "     (the scan shows the seed's eta_r is not identifiable from this test; docs/calibration.md);\n"
      "  2. a quick DEM charging run of the 1/15 scaled furnace (thin 10 deg sector, coarse particles, 12 "
      "circles);\n"
      "  3. refit the quadratic angle-height laws (Eq. 9) to its angles;\n"
      "  4. the self-adaption growth model (and the one-line and two-line baselines) with those laws;\n"
      "  5. the volume-ratio error (Eq. 14-18) of each model against the DEM stock lines;\n"
      "  then PNG figures and report.md + summary.json in the output folder.\n"
      "Steps whose results exist in the folder are reused (a killed demo resumes); --fresh reruns all.\n"
      "Scaling up: the configs are written to OUT/configs/; change them with --set calibration.KEY=V, "
      "--set charging.KEY=V, --set growth.KEY=V, or run the steps by hand with the paper's set-up in "
      "configs/cases/*-paper.toml (full size distribution, quarter model, 15 circles; hours to days on 2 "
      "cores; "
      "docs/accuracy-vs-time.md says what each fidelity costs).");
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
  sub->add_flag("--skip-calibration", o->skip_calibration, "use the configured rolling damping as is");
  sub->callback([o] { run(guarded([&] { return run_demo(*o); })); });
}

}  // namespace stockline::app
