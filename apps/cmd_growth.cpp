// stockline growth CONFIG: the self-adaption stock-line growth model and its baselines for a charging program
// (Wu et al. 2024, Section 4.1), into a `growth` HDF5 file; optional CSV export of the stock lines.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "common.hpp"
#include "kinds.hpp"
#include "stockline/core/progress.hpp"
#include "stockline/growth/growth_config.hpp"
#include "stockline/growth/results_io.hpp"

namespace stockline::app {

namespace {

namespace fs = std::filesystem;

// The stock lines as CSV, one file per model, written to temporaries; committed by the caller once the
// HDF5 result is complete.
std::vector<std::unique_ptr<core::TextFileWriter>> write_csv(const fs::path& dir,
                                                             const growth::GrowthResult& r) {
  std::vector<std::unique_ptr<core::TextFileWriter>> files;
  for (const auto& run : r.runs) {
    const fs::path f = dir / (run.model + "_stock_lines.csv");
    auto w = std::make_unique<core::TextFileWriter>(f);
    std::ostringstream o;
    o << std::setprecision(9) << "r_m,z_initial_m";
    for (std::size_t k = 0; k < run.circles.size(); ++k) {
      char b[48];
      std::snprintf(b, sizeof b, ",z_circle_%03zu_m", k + 1);
      o << b;
    }
    o << "\n";
    for (std::size_t i = 0; i < r.initial.size(); ++i) {
      o << r.initial.r[i] << "," << r.initial.z[i];
      for (const auto& c : run.circles) o << "," << c.line.z[i];
      o << "\n";
    }
    w->write(o.str());
    files.push_back(std::move(w));
  }
  return files;
}

}  // namespace

void register_growth(CLI::App& app) {
  struct Opts {
    std::string file;
    std::string csv;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("growth",
                                 "Run the self-adaption stock-line growth model (Wu et al. 2024, Section "
                                 "4.1) and the one-line and two-line "
                                 "baselines for a charging program (config kind \"growth\"): stock line per "
                                 "circle, repose angles, packing "
                                 "heights, landing points, achieved volumes.");
  sub->add_option("config", o->file, "growth config (TOML, kind = \"growth\")")->required();
  sub->add_option("--csv", o->csv, "also write the stock lines as CSV, one file per model, into this folder");
  add_common(sub, o->common, "HDF5 result file (default: <config name>.h5 in the current folder)");
  sub->callback([o] {
    run(guarded([&] {
      apply_runtime(o->common);
      core::Config cfg = load_config(o->file, o->common);
      core::Section root = cfg.root();
      root.choice("kind", {"growth"}, "what this config describes");
      growth::GrowthConfig gc = growth::parse_growth_config(root);
      if (!gc.dem_file.empty()) core::note_input(gc.dem_file);
      growth::load_dem_inputs(gc);
      const std::string out =
          o->common.out.empty() ? fs::path(o->file).stem().string() + ".h5" : o->common.out;
      core::require_output_path(out);
      if (!o->csv.empty()) {
        std::error_code ec;
        if (fs::exists(o->csv, ec) && !fs::is_directory(o->csv, ec))
          throw core::InputError("--csv " + o->csv + ": exists and is not a folder");
      }

      const auto t0 = std::chrono::steady_clock::now();
      const double n = static_cast<double>(gc.setup.program.size());
      std::unique_ptr<core::Progress> prog;
      std::string current;
      growth::GrowthResult res = growth::run_growth(gc.setup, [&](const std::string& model, std::size_t k) {
        if (model != current) {
          if (prog) prog->finish();
          prog = std::make_unique<core::Progress>("growth " + model, n, "circles", 1.0);
          current = model;
        }
        prog->update(static_cast<double>(k));
      });
      if (prog) prog->finish();
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

      core::H5Writer w(out);
      w.provenance(provenance(cfg, 0));
      growth::write_growth(w, gc, res);
      w.write_scalar("/wall_time", wall, "s", "wall time of the model runs");
      // Everything is written before anything is committed, so a failure (a full disk) reports an error
      // and leaves no partial result.
      std::vector<std::unique_ptr<core::TextFileWriter>> csv;
      if (!o->csv.empty()) csv = write_csv(o->csv, res);
      w.commit();
      for (auto& f : csv) f->commit();

      nlohmann::json j;
      j["out"] = out;
      j["config"] = o->file;
      j["circles"] = gc.setup.program.size();
      j["wall_s"] = wall;
      std::cerr << "growth: " << gc.setup.program.size() << " circles, law " << gc.law_origin << " ("
                << gc.coefficients << "), edges "
                << (gc.setup.edges == growth::EdgeSource::kDem ? "dem" : "stream") << ", " << std::fixed
                << std::setprecision(1) << wall * 1e3 << " ms\n";
      for (const auto& run : res.runs) {
        const auto& last = run.circles.back();
        double worst = 0.0;
        for (const auto& c : run.circles)
          worst = std::max(worst, std::abs(c.volume - c.set_volume) / c.set_volume);
        std::cerr << "  " << std::left << std::setw(14) << run.model << std::right
                  << " last circle: h = " << std::setprecision(4) << last.packing_height << " m (law "
                  << last.packing_height_law << " m), phi_in = " << std::setprecision(2) << last.phi_in_deg
                  << " deg, phi_out = " << last.phi_out_deg
                  << " deg; max |V - V_k| / V_k = " << std::scientific << std::setprecision(2) << worst
                  << std::fixed << "\n";
        nlohmann::json m;
        for (const auto& c : run.circles) {
          m["phi_in_deg"].push_back(c.phi_in_deg);
          m["phi_out_deg"].push_back(c.phi_out_deg);
          m["packing_height_m"].push_back(c.packing_height);
          m["landing_r_centroid_m"].push_back(c.landing[1].r);
          m["volume_m3"].push_back(c.volume);
          m["set_volume_m3"].push_back(c.set_volume);
        }
        m["max_rel_volume_error"] = worst;
        j["models"][run.model] = m;
      }
      std::cerr << "wrote " << out << "\n";
      emit_json(o->common, j);
      return 0;
    }));
  });
}

namespace {
[[maybe_unused]] const bool kKinds =
    register_kinds({{"growth", [](core::Section& r) { growth::parse_growth_config(r); }}});
}  // namespace

}  // namespace stockline::app
