#include "study_accuracy.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "common.hpp"
#include "kinds.hpp"
#include "stockline/core/progress.hpp"
#include "stockline/core/store.hpp"
#include "subprocess.hpp"
#if STOCKLINE_HAVE_GROWTH
#include "stockline/growth/results_io.hpp"
#include "stockline/growth/volume_error.hpp"
#define STOCKLINE_STUDY_STOCK_LINES 1
#else
#define STOCKLINE_STUDY_STOCK_LINES 0
#endif

namespace stockline::app {

namespace fs = std::filesystem;

AccuracyStudy parse_accuracy_study(core::Section& root, const fs::path& study_file) {
  AccuracyStudy s;
  s.name = root.string("name", "study name, used in file names and titles");
  const std::string base = root.string("base_config", "config the study varies (path relative to this file)");
  s.base_config = study_file.parent_path() / base;
  s.command =
      root.choice_or("command", "simulate", {"simulate", "growth"}, "subcommand that runs the base config");
  s.metric =
      root.choice_or("metric", "scalar", {"scalar", "stock-lines"},
                     "error measure: a scalar dataset, or the volume-ratio error of stock lines by circle");
  s.dataset = root.string_or("dataset", "/angle", "for metric = \"scalar\": the dataset compared");
  s.seed_key = root.string_or(
      "seed_key", "seed",
      "config key that takes each replicate's seed (\"\" for deterministic models without one)");
  for (double v : root.numbers_or("seeds", {1}, core::Range::closed(0, 9.007199254740992e15), 1, 64,
                                  "replicate seeds; every setting runs with each"))
    s.seeds.push_back(static_cast<std::uint64_t>(v));
  s.threads = static_cast<int>(root.integer_or("threads", 1, 1, 256, "OpenMP threads per run"));
  int refs = 0;
  for (core::Section& t : root.tables("settings", 2, "the settings compared")) {
    AccuracySetting a;
    a.knob = t.string("knob", "the knob this setting varies");
    a.label = t.string("label", "the knob's value as shown in tables");
    a.sets = t.strings_or("set", {}, "--set overrides applied to the base config");
    a.reference = t.boolean_or("reference", false, "the finest setting: errors are measured against it");
    refs += a.reference ? 1 : 0;
    t.finish();
    s.settings.push_back(std::move(a));
  }
  if (refs != 1)
    root.fail("settings", "exactly one setting must have reference = true, found " + std::to_string(refs));
  if (s.metric == "scalar" && s.dataset.empty()) root.fail("dataset", "a scalar metric needs a dataset path");
  std::error_code ec;
  if (!fs::exists(s.base_config, ec)) root.fail("base_config", "no such file: " + s.base_config.string());
  if (fs::equivalent(s.base_config, study_file, ec))
    root.fail("base_config", "is this study itself; it must be the config the study varies");
  root.finish();
  // Every setting is read now with its overrides, so a misspelt `set` key or a bad value is reported
  // before anything runs (a run that fails on it would only show up as a FAILED row).
  for (std::size_t k = 0; k < s.settings.size(); ++k) {
    try {
      core::Config base = core::Config::load_file(s.base_config);
      if (!s.seed_key.empty()) base.set(s.seed_key + "=" + std::to_string(s.seeds.front()));
      for (const auto& o : s.settings[k].sets) base.set(o);
      const std::string kind = validate_config(base);
      if (s.command == "growth" && kind != "growth")
        root.fail("command", "\"growth\" runs growth configs, but the base config is kind \"" + kind + "\"");
      if (s.command == "simulate" && kind != "repose" && kind != "trajectory" && kind != "charging")
        root.fail("command", "\"simulate\" runs scene configs, but the base config is kind \"" + kind + "\"");
    } catch (const core::ConfigError& e) {
      if (e.file() == study_file.string()) throw;
      root.fail("settings", "setting " + std::to_string(k) + " (" + s.settings[k].knob + " = " +
                                s.settings[k].label + "): " + e.what());
    } catch (const core::InputError& e) {
      root.fail("settings", "setting " + std::to_string(k) + " (" + s.settings[k].knob + " = " +
                                s.settings[k].label + "): " + e.what());
    }
  }
  return s;
}

namespace {

struct RunRecord {
  std::size_t setting = 0;
  std::uint64_t seed = 0;
  fs::path result;
  double wall_s = 0.0;
  int exit_code = 0;
};

std::string slug(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

// What every run of a study depends on besides its own arguments: the base config's text and the program.
nlohmann::json study_fingerprint(const AccuracyStudy& s) {
  std::stringstream text;
  text << std::ifstream(s.base_config).rdbuf();
  return {{"base_config_hash", std::to_string(std::hash<std::string>{}(text.str()))},
          {"version", core::version()},
          {"git_revision", core::git_revision()}};
}

// Run (or reuse) one setting x seed. `fingerprint`: study_fingerprint(s).
RunRecord run_one(const AccuracyStudy& s, std::size_t k, std::uint64_t seed, const fs::path& work,
                  const nlohmann::json& fingerprint) {
  RunRecord r;
  r.setting = k;
  r.seed = seed;
  const std::string stem =
      "setting" + std::to_string(k) + "_" + slug(s.settings[k].label) + "_seed" + std::to_string(seed);
  r.result = work / (stem + ".h5");
  const fs::path meta = work / (stem + ".json");
  std::vector<std::string> args = {
      s.command,   s.base_config.string(),   "--out", r.result.string(), "--quiet", "--json",
      "--threads", std::to_string(s.threads)};
  if (!s.seed_key.empty()) {
    args.push_back("--set");
    args.push_back(s.seed_key + "=" + std::to_string(seed));
  }
  for (const auto& o : s.settings[k].sets) {
    args.push_back("--set");
    args.push_back(o);
  }
  // What the run depends on: its arguments, the base config's text and the program. A kept run is reused
  // only when all three match, so a study resumed after a rebuild or a config edit does not mix old and
  // new results.
  nlohmann::json key = fingerprint;
  key["args"] = args;
  if (fs::exists(r.result) && fs::exists(meta)) {
    nlohmann::json j = nlohmann::json::parse(std::ifstream(meta), nullptr, false);
    if (!j.is_discarded() && j.contains("key") && j["key"] == key) {
      r.wall_s = j.at("wall_s").get<double>();
      r.exit_code = j.at("exit_code").get<int>();
      return r;
    }
    std::cerr << "study " << s.name << ": kept run " << stem
              << " came from other arguments, config text or program version; running it again\n";
  }
  ChildResult c = run_self(args, work / (stem + ".log"));
  // The run's own `wall_s` / `wall_time_s` (its computation, without process start-up and file writing) when
  // it reports one in its --json summary; the child's wall clock otherwise.
  r.wall_s = c.wall_s;
  try {
    const auto j = nlohmann::json::parse(c.stdout_text);
    for (const char* key : {"wall_s", "wall_time_s"})
      if (j.contains(key) && j[key].is_number()) r.wall_s = j[key].get<double>();
  } catch (const nlohmann::json::exception&) {
  }
  r.exit_code = c.exit_code;
  if (c.exit_code == 0 || c.exit_code == 3) {
    nlohmann::json j = {{"wall_s", r.wall_s}, {"exit_code", r.exit_code}, {"key", key}};
    const fs::path tmp = meta.string() + ".tmp";
    std::ofstream(tmp) << j.dump();
    fs::rename(tmp, meta);
  }
  return r;
}

#if STOCKLINE_STUDY_STOCK_LINES
// Stock lines of a `charging` (DEM) or `growth` (model; its first model, the self-adaption one) file.
growth::StockLineSet load_lines(const fs::path& file) {
  const std::string kind = core::H5Reader(file).attr_string("/", "kind");
  if (kind == "charging") return growth::read_charging_lines(file);
  if (kind == "growth") {
    std::vector<std::string> order;
    auto models = growth::read_growth_models(file, &order);
    if (order.empty()) throw core::InputError(file.string() + ": no model stock lines");
    return models.at(order.front());
  }
  throw core::InputError(file.string() + ": kind '" + kind +
                         "' has no stock lines (expected charging or growth)");
}

// Mean volume-ratio error (Eq. 14-18) over the circles both files have; V per circle from the reference.
double stock_line_error(const fs::path& a, const fs::path& ref) {
  const growth::StockLineSet la = load_lines(a), lr = load_lines(ref);
  const std::size_t n = std::min(la.circles.size(), lr.circles.size());
  if (n == 0) throw core::InputError(a.string() + " and " + ref.string() + " share no circles");
  if (!(lr.bulk_density > 0))
    throw core::InputError(ref.string() + ": no bulk density to turn mass into volume");
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& cr = lr.circles[i];
    const auto& ca = la.circles[i];
    const double v = cr.mass_kg / lr.bulk_density;
    if (!(v > 0))
      throw core::InputError(ref.string() + ": circle " + std::to_string(i + 1) + " has no charged mass");
    sum += growth::volume_ratio_error(cr.r, cr.z, ca.r, ca.z, v).er;
  }
  return sum / static_cast<double>(n);
}
#endif

double mean(const std::vector<double>& v) {
  return v.empty() ? NAN : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}
double stddev(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

int run_accuracy(const std::string& file, const CommonOptions& o) {
  core::Config cfg = load_config(file, o);
  core::Section root = cfg.root();
  root.choice("kind", {"accuracy-study"}, "what this config describes");
  AccuracyStudy s = parse_accuracy_study(root, file);
  const fs::path out = o.out.empty() ? fs::path(s.name + ".h5") : fs::path(o.out);
  const fs::path work = out.string() + ".runs";
  fs::create_directories(work);

  const std::size_t ref = static_cast<std::size_t>(
      std::find_if(s.settings.begin(), s.settings.end(), [](const auto& a) { return a.reference; }) -
      s.settings.begin());
  const nlohmann::json fingerprint = study_fingerprint(s);
  std::vector<RunRecord> runs;
  core::Progress prog("study " + s.name, static_cast<double>(s.settings.size() * s.seeds.size()), "runs",
                      0.0);
  for (std::size_t k = 0; k < s.settings.size(); ++k) {
    for (auto seed : s.seeds) {
      runs.push_back(run_one(s, k, seed, work, fingerprint));
      prog.update(static_cast<double>(runs.size()),
                  s.settings[k].knob + "=" + s.settings[k].label + " seed " + std::to_string(seed) + ": " +
                      std::to_string(runs.back().wall_s) + " s, exit " +
                      std::to_string(runs.back().exit_code),
                  true);
    }
  }
  auto run_of = [&](std::size_t k, std::uint64_t seed) -> const RunRecord& {
    for (const auto& r : runs)
      if (r.setting == k && r.seed == seed) return r;
    throw std::logic_error("missing run");
  };
  for (auto seed : s.seeds)
    if (run_of(ref, seed).exit_code != 0)
      throw core::PhysicsFailure("the reference setting failed for seed " + std::to_string(seed) + " (see " +
                                 work.string() + ")");

  const std::size_t n = s.settings.size();
  std::vector<double> wall(n), err(n), noise(n), value(n, NAN), value_sd(n, 0.0);
  std::vector<std::int64_t> failed(n, 0);
  std::string err_units = "1";
  for (std::size_t k = 0; k < n; ++k) {
    std::vector<double> w, vals, e;
    for (auto seed : s.seeds) {
      const RunRecord& r = run_of(k, seed);
      w.push_back(r.wall_s);
      if (r.exit_code != 0) {
        ++failed[k];
        continue;
      }
      if (s.metric == "scalar") {
        core::H5Reader rd(r.result);
        vals.push_back(rd.scalar(s.dataset));
        err_units = rd.units(s.dataset);
      } else {
#if STOCKLINE_STUDY_STOCK_LINES
        e.push_back(stock_line_error(r.result, run_of(ref, seed).result));
#else
        not_built("the stock-line metric", "growth");
#endif
      }
    }
    wall[k] = mean(w);
    if (s.metric == "scalar") {
      value[k] = mean(vals);
      value_sd[k] = stddev(vals);
    } else {
      err[k] = mean(e);
    }
  }
  if (s.metric == "scalar") {
    for (std::size_t k = 0; k < n; ++k) {
      err[k] = std::abs(value[k] - value[ref]);
      // Noise floor: the standard error of the difference of two seed means.
      noise[k] = std::sqrt((value_sd[k] * value_sd[k] + value_sd[ref] * value_sd[ref]) / s.seeds.size());
    }
  } else {
#if STOCKLINE_STUDY_STOCK_LINES
    // Noise floor: the reference against itself with other seeds (seed i vs seed i+1).
    std::vector<double> e;
    for (std::size_t i = 0; i + 1 < s.seeds.size(); ++i)
      e.push_back(stock_line_error(run_of(ref, s.seeds[i + 1]).result, run_of(ref, s.seeds[i]).result));
    std::fill(noise.begin(), noise.end(), e.empty() ? 0.0 : mean(e));
#endif
    err_units = "1";
  }
  // Pareto front: no other setting is both faster and at least as accurate.
  std::vector<std::int64_t> pareto(n, 1);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j)
      if (j != k && failed[j] == 0 && wall[j] <= wall[k] && err[j] <= err[k] &&
          (wall[j] < wall[k] || err[j] < err[k]))
        pareto[k] = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (failed[k]) pareto[k] = 0;

  // Printed table.
  std::size_t wk = 6, wl = 6;
  for (const auto& a : s.settings)
    wk = std::max(wk, a.knob.size() + 2), wl = std::max(wl, a.label.size() + 2);
  const int iwk = static_cast<int>(wk), iwl = static_cast<int>(wl);
  std::ostringstream t;
  t << "study " << s.name << " (" << s.seeds.size() << " seed(s) per setting, " << s.threads
    << " thread(s); reference: " << s.settings[ref].knob << " = " << s.settings[ref].label << ")\n";
  t << std::left << std::setw(iwk) << "knob" << std::setw(iwl) << "value" << std::right << std::setw(11)
    << "wall [s]" << std::setw(10) << "speedup" << std::setw(12) << ("error [" + err_units + "]")
    << std::setw(12) << "noise" << std::setw(12) << (s.metric == "scalar" ? "value" : "") << "  pareto\n";
  for (std::size_t k = 0; k < n; ++k) {
    t << std::left << std::setw(iwk) << s.settings[k].knob << std::setw(iwl) << s.settings[k].label
      << std::right << std::fixed << std::setprecision(2) << std::setw(11)
      << std::setprecision(wall[k] < 1 ? 4 : 2) << wall[k] << std::setprecision(2) << std::setw(10)
      << wall[ref] / wall[k] << std::setprecision(4) << std::setw(12) << err[k] << std::setw(12) << noise[k]
      << std::setw(12);
    if (s.metric == "scalar")
      t << value[k];
    else
      t << "";
    t << "  " << (failed[k] ? "FAILED" : (pareto[k] ? "*" : "")) << (k == ref ? " (reference)" : "") << "\n";
  }
  std::cerr << t.str();
  if (!o.json) std::cout << t.str();

  core::H5Writer w(out);
  w.provenance(provenance(cfg, s.seeds.front()));
  w.attr("/", "kind", std::string("accuracy-study"));
  w.attr("/", "study_name", s.name);
  w.attr("/", "metric", s.metric);
  w.attr("/", "reference_index", static_cast<std::int64_t>(ref));
  std::vector<std::string> knobs, labels;
  for (const auto& a : s.settings) knobs.push_back(a.knob), labels.push_back(a.label);
  w.write_strings("/knob", knobs, "fidelity knob varied by each setting");
  w.write_strings("/label", labels, "value of the knob");
  w.write("/wall_time", wall, "s", "mean wall time of one run of the setting");
  w.write("/error", err, err_units, "error against the reference setting");
  w.write("/noise", noise, err_units, "noise floor of the error (seed-to-seed)");
  w.write("/value", value, err_units, "mean value of the scalar metric (NaN for stock-line metrics)");
  w.write("/failed", failed, "1", "runs of this setting that failed");
  w.write("/pareto", pareto, "1", "1 when no other setting is both faster and at least as accurate");
  w.commit();

  nlohmann::json j = {{"study", s.name}, {"out", out.string()}, {"reference", ref}};
  for (std::size_t k = 0; k < n; ++k)
    j["settings"].push_back({{"knob", s.settings[k].knob},
                             {"label", s.settings[k].label},
                             {"wall_s", wall[k]},
                             {"error", err[k]},
                             {"noise", noise[k]},
                             {"pareto", pareto[k] == 1},
                             {"failed", failed[k]}});
  emit_json(o, j);
  return 0;
}

}  // namespace

void add_study_accuracy(CLI::App& study) {
  struct Opts {
    std::string file;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = study.add_subcommand(
      "accuracy",
      "Accuracy versus time: run each fidelity setting of a study (configs/studies/*.toml) for each seed, "
      "record wall time and error against the finest setting, print the table with the Pareto front, write "
      "HDF5 (kind accuracy-study). Resumable: finished runs in OUT.runs/ are reused.");
  sub->add_option("study", o->file, "study config (kind = \"accuracy-study\")")->required();
  add_common(sub, o->common, "HDF5 result (default: <name>.h5); runs are kept in <out>.runs/");
  sub->callback([o] {
    run(guarded([&] {
      apply_runtime(o->common);
      return run_accuracy(o->file, o->common);
    }));
  });
}

}  // namespace stockline::app
