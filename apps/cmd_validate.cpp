// stockline validate MODEL.h5 DEM.h5 [DEM.h5 ...]: volume-ratio error Er (Wu et al. 2024, Eq. 14-18) of every
// model's stock line against the DEM reference (the mean stock line of the DEM runs given), per circle and as
// means, beside the DEM-against-DEM floor (--replica: further runs of the same case) and do-nothing; each
// model in free run and one-step, each Er under both readings of V. A table on stdout and a `validation` HDF5
// file for `stockline plot`.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "common.hpp"
#include "stockline/growth/growth_config.hpp"
#include "stockline/growth/validation.hpp"

namespace stockline::app {

namespace {

double mean_of(const std::vector<double>& v) {
  double s = 0.0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / static_cast<double>(n) : std::nan("");
}

std::string pct(double x) {
  if (!std::isfinite(x)) return "-";
  std::ostringstream o;
  o << std::fixed << std::setprecision(1) << 100.0 * x;
  return o.str();
}

std::string flag_mark(int f) {
  std::string s;
  if (f & 1) s += "n";
  if (f & 2) s += "w";
  if (f & 4) s += "x";
  return s;
}

}  // namespace

void register_validate(CLI::App& app) {
  struct Opts {
    std::string model;
    std::vector<std::string> dem, replicas;
    std::string mode = "both", growth_config;
    std::size_t nodes = 0;
    bool split_floor = false;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand(
      "validate",
      "Volume-ratio error Er = V_n / V (Wu et al. 2024, Eq. 14-18) of the growth-model stock lines (every "
      "model in "
      "MODEL.h5) against a DEM reference: the mean stock line of the DEM `charging` runs given (one run: "
      "itself). "
      "Per circle and as means, beside every model's Er: the floor (the same error between the reference and "
      "replicas of it: --replica, further DEM runs of the same case with other seeds, grouped into ensembles "
      "of "
      "the reference's size; without replicas no floor is known) and do-nothing (the reference's line k - 1 "
      "taken "
      "as its line k). Each model in free run (each circle on its own previous line, as `stockline growth` "
      "ran it) "
      "and one-step (each circle grown here on the reference's line k - 1, with the growth config recorded "
      "in "
      "MODEL.h5 or --growth-config). Every Er under both readings of V in Eq. 18: the volume charged in this "
      "circle, and up to and including this circle. Flags: n = negative rise, w = material reaches the wall, "
      "x = "
      "not solved. Prints tables and writes a `validation` HDF5 file (figures: stockline plot).");
  sub->add_option("model", o->model, "`growth` result (stockline growth)")->required();
  sub->add_option("dem", o->dem,
                  "DEM `charging` result(s) of one case: the reference is their mean stock line")
      ->required();
  sub->add_option(
      "--replica", o->replicas,
      "further DEM runs of the same case (other seeds) for the floor; grouped in order into ensembles "
      "of as many runs as the reference has");
  sub->add_flag(
      "--split-floor", o->split_floor,
      "also estimate the floor from the reference ensemble's own members (N >= 2 runs, no replicas "
      "needed): the Er between the mean lines of two halves, averaged over the splits and scaled by "
      "sqrt((2 / N) / (1 / a + 1 / b)) to two ensembles of N (docs/growth-model.md)");
  sub->add_option("--mode", o->mode, "free, one-step or both (default both)")
      ->check(CLI::IsMember({"free", "one-step", "both"}));
  sub->add_option("--growth-config", o->growth_config,
                  "growth config for the one-step runs (default: the config recorded in MODEL.h5); --set "
                  "overrides apply to it");
  sub->add_option(
         "--nodes", o->nodes,
         "common radial nodes for each comparison, 2 to 100000 (default: the finer of the two lines)")
      ->check(CLI::Range(2, 100000));
  add_common(sub, o->common, "validation HDF5 file (default: validation.h5 beside MODEL.h5)");
  sub->callback([o] {
    run(guarded([&] {
      apply_runtime(o->common);
      namespace fs = std::filesystem;
      std::vector<std::string> inputs_read = {o->model};
      inputs_read.insert(inputs_read.end(), o->dem.begin(), o->dem.end());
      inputs_read.insert(inputs_read.end(), o->replicas.begin(), o->replicas.end());
      if (!o->growth_config.empty()) inputs_read.push_back(o->growth_config);
      note_inputs(inputs_read);
      const std::string out = o->common.out.empty()
                                  ? (fs::path(o->model).parent_path() / "validation.h5").string()
                                  : o->common.out;
      core::require_output_path(out);
      growth::ValidationInputs in;
      in.free_run = growth::read_growth_models(o->model, &in.order);
      for (const auto& f : o->dem) in.reference_runs.push_back(growth::read_charging_lines(f));
      for (const auto& f : o->replicas) in.replica_runs.push_back(growth::read_charging_lines(f));
      in.nodes = o->nodes;
      in.split_floor = o->split_floor;
      std::vector<std::string> notes;
      if (o->mode != "free") {
        growth::GrowthConfig gc;
        try {
          gc = o->growth_config.empty() ? growth::growth_config_of_result(o->model, o->common.sets)
                                        : growth::growth_config_from_file(o->growth_config, o->common.sets);
        } catch (const core::InputError& e) {
          if (o->mode == "one-step") throw;
          notes.push_back(std::string("one-step not run: ") + e.what());
        }
        if (!gc.setup.program.empty()) {
          const growth::StockLineSet ref = growth::ensemble_mean(in.reference_runs);
          const auto previous = growth::one_step_previous(ref, gc.setup.throat_radius_m, gc.setup.nodes);
          const growth::StockLine initial =
              gc.setup.initial.size() ? gc.setup.initial
                                      : growth::StockLine::flat(gc.setup.throat_radius_m, gc.setup.nodes);
          for (const auto& m : in.order) {
            if (std::find(growth::model_names().begin(), growth::model_names().end(), m) ==
                growth::model_names().end())
              continue;
            const auto model = growth::make_model(m);
            in.one_step[m] = growth::run_model_one_step(gc.setup, *model, previous, initial);
          }
        }
      }
      const growth::Validation v = growth::validate(in);
      for (const auto& w : notes) std::cerr << "note: " << w << "\n";
      for (const auto& w : v.warnings) std::cerr << "warning: " << w << "\n";
      core::H5Writer w(out);
      std::string inputs = o->model;
      for (const auto& f : o->dem) inputs += " " + f;
      w.provenance({command_line(), inputs, "", 0});
      growth::write_validation(w, v, o->model);
      w.commit();

      std::ostream& t = o->common.json ? std::cerr : std::cout;
      const std::size_t n = v.circles;
      t << "reference: " << (v.reference_files.size() == 1 ? "one DEM run" : "ensemble mean of") << " "
        << v.reference_files.size() << " run(s); V from the " << v.volume_source << "\n";
      if (v.floor)
        t << "floor: reference against " << v.floor->replicas << " replica(s) of it (mean)\n";
      else if (!v.split_floor)
        t << "floor: no floor is known (give further DEM runs of the same case with --replica)\n";
      if (v.split_floor)
        t << "split floor: the reference's " << v.reference_files.size() << " runs, half against half, "
          << v.split_floor->replicas << " split(s), scaled by " << std::setprecision(4)
          << v.split_floor->scale << std::setprecision(6) << "\n";
      struct Column {
        std::string name;
        std::vector<double> vn;
        std::vector<int> flags;
      };
      std::vector<Column> cols;
      if (v.floor) {
        cols.push_back({"floor", v.floor->free_run.enclosed, {}});
        cols.push_back({"floor-1step", v.floor->one_step.enclosed, {}});
      }
      if (v.split_floor) {
        cols.push_back({"floor-split", v.split_floor->free_run.enclosed, {}});
        cols.push_back({"floor-split-1step", v.split_floor->one_step.enclosed, {}});
      }
      cols.push_back({"do-nothing", v.do_nothing.enclosed, {}});
      for (const auto& m : v.models) {
        const auto& mv = v.per_model.at(m);
        cols.push_back({m + " free", mv.free_run.enclosed, mv.free_flags});
        if (mv.one_step) cols.push_back({m + " 1step", mv.one_step->enclosed, mv.one_step_flags});
      }
      nlohmann::json j;
      j["out"] = out;
      j["circles"] = n;
      j["volume_source"] = v.volume_source;
      j["reference_files"] = v.reference_files;
      j["floor_known"] = v.floor.has_value();
      j["split_floor"] = v.split_floor.has_value();
      if (v.floor) j["floor_replicas"] = v.floor->replicas;
      if (v.split_floor) {
        j["split_floor_splits"] = v.split_floor->replicas;
        j["split_floor_scale"] = v.split_floor->scale;
      }
      for (const auto r : {growth::VolumeReading::kCircle, growth::VolumeReading::kCumulative}) {
        const auto& vol = v.volume(r);
        t << "\nEr = V_n / V in %, V = the volume charged "
          << (r == growth::VolumeReading::kCircle ? "in this circle" : "up to and including this circle")
          << "\n";
        t << "circle";
        for (const auto& c : cols)
          t << std::setw(std::max<int>(12, static_cast<int>(c.name.size()) + 2)) << c.name;
        t << "\n";
        for (std::size_t k = 0; k < n; ++k) {
          t << std::setw(6) << k + 1;
          for (const auto& c : cols) {
            const int wdt = std::max<int>(12, static_cast<int>(c.name.size()) + 2);
            const std::string f = c.flags.empty() ? "" : flag_mark(c.flags[k]);
            t << std::setw(wdt - static_cast<int>(f.size())) << pct(c.vn[k] / vol[k]) << f;
          }
          t << "\n";
        }
        t << "  mean";
        const std::string key = growth::to_string(r);
        for (const auto& c : cols) {
          std::vector<double> er(n);
          for (std::size_t k = 0; k < n; ++k) er[k] = c.vn[k] / vol[k];
          t << std::setw(std::max<int>(12, static_cast<int>(c.name.size()) + 2)) << pct(mean_of(er));
          j["er_" + key][c.name] = er;
          j["mean_er_" + key][c.name] = mean_of(er);
        }
        t << "\n";
      }
      // Compatibility keys: free-run Er of each model with V of this circle.
      for (const auto& m : v.models) {
        std::vector<double> er;
        double mx = 0.0;
        for (std::size_t k = 0; k < n; ++k) {
          er.push_back(v.per_model.at(m).free_run.enclosed[k] / v.charged_volume[k]);
          mx = std::max(mx, er.back());
        }
        j["er"][m] = er;
        j["mean_er"][m] = mean_of(er);
        j["max_er"][m] = mx;
        j["flags_free"][m] = v.per_model.at(m).free_flags;
        if (v.per_model.at(m).one_step) j["flags_one_step"][m] = v.per_model.at(m).one_step_flags;
      }
      std::vector<double> ratio;
      for (std::size_t k = 0; k < n; ++k) ratio.push_back(v.apparent_volume[k] / v.charged_volume[k]);
      j["apparent_volume_ratio"] = ratio;
      t << "\napparent volume of the reference (stock-line increment / charged volume) per circle:";
      for (double x : ratio) t << " " << std::fixed << std::setprecision(2) << x;
      t << "\n";
      std::cerr << "wrote " << out << "\n";
      emit_json(o->common, j);
      return 0;
    }));
  });
}

}  // namespace stockline::app
