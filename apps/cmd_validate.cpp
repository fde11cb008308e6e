// stockline validate MODEL.h5 DEM.h5: volume-ratio error Er (Wu et al. 2024, Eq. 14-18) of every model's
// stock line against the DEM stock line, per circle; a table on stdout and a `validation` HDF5 file for
// `stockline plot` (stock lines of DEM and models by circle; Er by circle).
#include "common.hpp"

#if STOCKLINE_HAVE_GROWTH
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "stockline/growth/results_io.hpp"
#endif

namespace stockline::app {

void register_validate(CLI::App& app) {
#if STOCKLINE_HAVE_GROWTH
  struct Opts {
    std::string model, dem;
    std::size_t nodes = 0;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand(
      "validate",
      "Volume-ratio error Er = V_n / V (Wu et al. 2024, Eq. 14-18) of the growth-model stock lines (every "
      "model in "
      "MODEL.h5) against the DEM stock lines of a `charging` result, per circle; prints a table and writes a "
      "`validation` HDF5 file (figures: stockline plot).");
  sub->add_option("model", o->model, "`growth` result (stockline growth)")->required();
  sub->add_option("dem", o->dem, "DEM `charging` result (stockline simulate)")->required();
  sub->add_option("--nodes", o->nodes,
                  "common radial nodes for the comparison (default: the finer of the two lines)");
  add_common(sub, o->common, "validation HDF5 file (default: validation.h5 beside MODEL.h5)");
  sub->callback([o] {
    run(guarded([&] {
      apply_runtime(o->common);
      namespace fs = std::filesystem;
      std::vector<std::string> order;
      const auto models = growth::read_growth_models(o->model, &order);
      const auto dem = growth::read_charging_lines(o->dem);
      const auto v = growth::validate_models(models, order, dem, o->nodes);
      for (const auto& w : v.warnings) std::cerr << "warning: " << w << "\n";
      const std::string out = o->common.out.empty()
                                  ? (fs::path(o->model).parent_path() / "validation.h5").string()
                                  : o->common.out;
      core::H5Writer w(out);
      w.provenance({command_line(), o->model + " " + o->dem, "", 0});
      growth::write_validation(w, v, o->model, o->dem, dem);
      w.commit();

      std::ostream& t = o->common.json ? std::cerr : std::cout;
      t << "volume-ratio error Er = V_n / V per circle (Eq. 14-18), V from the " << v.volume_source << "\n";
      t << "circle";
      for (const auto& m : v.models) t << std::setw(16) << m;
      t << "\n" << std::fixed << std::setprecision(2);
      nlohmann::json j;
      j["out"] = out;
      j["circles"] = v.circles;
      j["volume_source"] = v.volume_source;
      for (std::size_t k = 0; k < v.circles; ++k) {
        t << std::setw(6) << k + 1;
        for (const auto& m : v.models) t << std::setw(15) << 100.0 * v.per_model.at(m)[k].er << "%";
        t << "\n";
      }
      t << "  mean";
      for (const auto& m : v.models) {
        double s = 0.0, mx = 0.0;
        for (const auto& x : v.per_model.at(m))
          s += x.er, mx = std::max(mx, x.er), j["er"][m].push_back(x.er);
        const double mean = v.circles ? s / static_cast<double>(v.circles) : 0.0;
        t << std::setw(15) << 100.0 * mean << "%";
        j["mean_er"][m] = mean;
        j["max_er"][m] = mx;
      }
      t << "\n";
      std::cerr << "wrote " << out << "\n";
      emit_json(o->common, j);
      return 0;
    }));
  });
#else
  auto* sub = app.add_subcommand("validate",
                                 "Volume-ratio error (Eq. 14-18) of growth-model stock lines against DEM "
                                 "stock lines, per circle. [not built]");
  sub->allow_extras();
  sub->callback([] { run(guarded([]() -> int { not_built("stockline validate", "growth/, issue 7"); })); });
#endif
}

}  // namespace stockline::app
