// stockline export RESULT.h5 --csv DIR: the per-circle tables of a DEM `charging` result as CSV files for
// spreadsheets and pandas (docs/cli.md, "export"): one row per circle (angles, heights, apex, landing radii,
// mass, particles) and the stock lines and radial mass fractions in long form (one row per circle and
// radial column). Column names carry the units; '#' lines at the top carry the provenance.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include "common.hpp"
#include "stockline/core/charging_result.hpp"
#include "stockline/core/format.hpp"

namespace stockline::app {

namespace {
namespace fs = std::filesystem;

// The shortest text that reads back to v; "nan" for any NaN (to_chars would write "-nan" for some).
std::string num(double v) { return std::isnan(v) ? "nan" : core::format_shortest(v); }

// A text file written beside its target and renamed onto it (nothing half-written).
class AtomicText {
 public:
  explicit AtomicText(fs::path target) : target_(std::move(target)), tmp_(target_.string() + ".tmp") {
    out_.open(tmp_);
    if (!out_) throw core::InputError(target_.string() + ": cannot write");
  }
  std::ofstream& out() { return out_; }
  void commit() {
    out_.close();
    if (!out_) throw core::InputError(target_.string() + ": write failed");
    fs::rename(tmp_, target_);
  }
  ~AtomicText() {
    if (out_.is_open()) {
      out_.close();
      std::error_code ec;
      fs::remove(tmp_, ec);
    }
  }

 private:
  fs::path target_, tmp_;
  std::ofstream out_;
};

// Provenance of the result (core::H5Writer's root attributes) and its case and status.
void provenance_lines(std::ostream& o, const core::H5Reader& r, const core::ChargingResultFile& f,
                      const std::string& what) {
  o << "# stockline export: " << what << " of " << r.path().filename().string() << "\n";
  o << "# kind = charging\n";
  if (!f.case_name.empty()) o << "# case_name = " << f.case_name << "\n";
  for (const char* a : {"stockline_version", "git_revision", "config_source"})
    if (r.has_attr("/", a)) o << "# " << a << " = " << r.attr_string("/", a) << "\n";
  if (!f.status.empty()) o << "# status = " << f.status << "\n";
  if (const std::string s = f.short_of_request(); !s.empty()) o << "# short = " << s << "\n";
  if (r.has_attr("/", "seed")) o << "# seed = " << num(r.attr_double("/", "seed")) << "\n";
}

// The per-circle columns: name with its unit (the units of the charging contract) and the value.
struct CircleColumn {
  const char* name;
  std::optional<double> core::ChargingCircle::*value;
};
constexpr CircleColumn kCircleColumns[] = {
    {"phi_in_deg", &core::ChargingCircle::phi_in_deg},
    {"phi_out_deg", &core::ChargingCircle::phi_out_deg},
    {"packing_height_m", &core::ChargingCircle::packing_height_m},
    {"r_apex_m", &core::ChargingCircle::r_apex_m},
    {"mass_charged_kg", &core::ChargingCircle::mass_charged_kg},
    {"landing_r_lower_m", &core::ChargingCircle::landing_r_lower_m},
    {"landing_r_centroid_m", &core::ChargingCircle::landing_r_centroid_m},
    {"landing_r_upper_m", &core::ChargingCircle::landing_r_upper_m},
    {"particles", &core::ChargingCircle::particles},
    {"simulated_time_s", &core::ChargingCircle::simulated_time_s},
};

std::string num_or_nan(const std::optional<double>& v) { return v ? num(*v) : "nan"; }

}  // namespace

// Writes DIR/<stem>_circles.csv and DIR/<stem>_stock_lines.csv; returns their paths.
std::vector<fs::path> export_charging_csv(const fs::path& file, const fs::path& dir) {
  {
    const core::H5Reader probe(file);
    const std::string kind = probe.has_attr("/", "kind") ? probe.attr_string("/", "kind") : "";
    if (kind != "charging")
      throw core::InputError(file.string() +
                             ": export --csv reads DEM charging results (root attribute kind = "
                             "\"charging\", from stockline simulate); this file is kind \"" +
                             kind + "\"");
  }
  // The charging contract's reader (core/charging_result.hpp): units, lengths and stock lines checked.
  const core::ChargingResultFile f = core::read_charging(file);
  const core::H5Reader r(file);
  if (const std::string s = f.short_of_request(); !s.empty())
    std::cerr << "warning: " << file.string() << ": " << s << "; the tables hold the circles charged\n";
  fs::create_directories(dir);
  const std::string stem = file.stem().string();
  std::vector<fs::path> written;
  {
    AtomicText t(dir / (stem + "_circles.csv"));
    auto& o = t.out();
    provenance_lines(o, r, f, "one row per circle");
    o << "circle";
    for (const auto& c : kCircleColumns) o << "," << c.name;
    o << "\n";
    for (const auto& ci : f.circles) {
      o << std::stoi(ci.name);
      for (const auto& c : kCircleColumns) o << "," << num_or_nan(ci.*c.value);
      o << "\n";
    }
    t.commit();
    written.push_back(dir / (stem + "_circles.csv"));
  }
  {
    AtomicText t(dir / (stem + "_stock_lines.csv"));
    auto& o = t.out();
    provenance_lines(o, r, f, "stock line and radial mass fraction per circle (circle 0: before the first)");
    o << "circle,r_m,z_m,mass_fraction\n";
    for (std::size_t k = 0; k < f.initial_r.size(); ++k)
      o << "0," << num(f.initial_r[k]) << "," << num(f.initial_z[k]) << ",0\n";
    for (const auto& ci : f.circles) {
      const auto& mf = ci.mass_fraction;
      for (std::size_t k = 0; k < ci.stock_line_r.size(); ++k)
        o << std::stoi(ci.name) << "," << num(ci.stock_line_r[k]) << "," << num(ci.stock_line_z[k]) << ","
          << (k < mf.size() ? num(mf[k]) : "nan") << "\n";
    }
    t.commit();
    written.push_back(dir / (stem + "_stock_lines.csv"));
  }
  return written;
}

void register_export(CLI::App& app) {
  struct Opts {
    std::string file, csv;
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand(
      "export",
      "Export the per-circle tables of a DEM charging result (stockline simulate) as CSV: "
      "DIR/<name>_circles.csv (one row per circle: repose angles, packing height, apex and landing radii, "
      "mass, particles) and DIR/<name>_stock_lines.csv (stock line and radial mass fraction per circle). "
      "Column names carry the units.");
  sub->add_option("file", o->file, "`charging` HDF5 result")->required();
  sub->add_option("--csv", o->csv, "folder for the CSV files (created if missing; said on stderr)")
      ->required();
  sub->add_flag("--quiet,-q", o->quiet, "Do not list the files written");
  sub->callback([o] {
    run(guarded([&] {
      if (!fs::exists(o->file)) throw core::InputError(o->file + ": no such file");
      if (!fs::exists(o->csv) && !o->quiet)
        std::cerr << "stockline: creating folder " << o->csv << " (--csv)\n";
      for (const auto& p : export_charging_csv(o->file, o->csv))
        if (!o->quiet) std::cerr << "wrote " << p.string() << "\n";
      return 0;
    }));
  });
}

}  // namespace stockline::app
