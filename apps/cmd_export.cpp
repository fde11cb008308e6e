// stockline export RESULT.h5 --csv DIR: the per-circle tables of a DEM `charging` result as CSV files for
// spreadsheets and pandas (docs/cli.md, "export"): one row per circle (angles, heights, apex, landing radii,
// mass, particles) and the stock lines and radial mass fractions in long form (one row per circle and
// radial column). Column names carry the units; '#' lines at the top carry the provenance.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "common.hpp"
#include "stockline/core/format.hpp"

namespace stockline::app {

namespace {
namespace fs = std::filesystem;

// The shortest text that reads back to v; "nan" for any NaN (to_chars would write "-nan" for some).
std::string num(double v) { return std::isnan(v) ? "nan" : core::format_shortest(v); }

// Column name with its unit as a suffix ("phi_in" in deg -> "phi_in_deg"; dimensionless: no suffix).
std::string column(const std::string& name, const std::string& units) {
  if (units.empty() || units == "1") return name;
  std::string u = units;
  for (char& c : u)
    if (c == '/') c = '_';
  if (u == "m_s") u = "m_per_s";
  return name + "_" + u;
}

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

void provenance_lines(std::ostream& o, const core::H5Reader& r, const std::string& what) {
  o << "# stockline export: " << what << " of " << r.path().filename().string() << "\n";
  for (const char* a : {"kind", "case_name", "stockline_version", "git_revision", "config_source", "status"})
    if (r.has_attr("/", a)) o << "# " << a << " = " << r.attr_string("/", a) << "\n";
  if (r.has_attr("/", "seed")) o << "# seed = " << num(r.attr_double("/", "seed")) << "\n";
}

}  // namespace

// Writes DIR/<stem>_circles.csv and DIR/<stem>_stock_lines.csv; returns their paths.
std::vector<fs::path> export_charging_csv(const fs::path& file, const fs::path& dir) {
  const core::H5Reader r(file);
  const std::string kind = r.has_attr("/", "kind") ? r.attr_string("/", "kind") : "";
  if (kind != "charging")
    throw core::InputError(file.string() +
                           ": export --csv reads DEM charging results (root attribute kind = "
                           "\"charging\", from stockline simulate); this file is kind \"" +
                           kind + "\"");
  const std::vector<std::string> circles =
      r.exists("/circles") ? r.list("/circles") : std::vector<std::string>{};
  const std::vector<std::string> scalars = {
      "phi_in",       "phi_out",         "packing_height",     "r_apex",
      "mass_charged", "landing_r_lower", "landing_r_centroid", "landing_r_upper",
      "particles",    "simulated_time"};
  fs::create_directories(dir);
  const std::string stem = file.stem().string();
  std::vector<fs::path> written;
  {
    AtomicText t(dir / (stem + "_circles.csv"));
    auto& o = t.out();
    provenance_lines(o, r, "one row per circle");
    o << "circle";
    const std::string first = circles.empty() ? "" : "/circles/" + circles.front() + "/";
    for (const auto& s : scalars)
      o << "," << column(s, circles.empty() || !r.exists(first + s) ? "" : r.units(first + s));
    o << "\n";
    for (const auto& c : circles) {
      const std::string g = "/circles/" + c + "/";
      o << std::stoi(c);
      for (const auto& s : scalars) o << "," << (r.exists(g + s) ? num(r.scalar(g + s)) : "nan");
      o << "\n";
    }
    t.commit();
    written.push_back(dir / (stem + "_circles.csv"));
  }
  {
    AtomicText t(dir / (stem + "_stock_lines.csv"));
    auto& o = t.out();
    provenance_lines(o, r, "stock line and radial mass fraction per circle (circle 0: before the first)");
    const std::string ur = r.units("/initial/stock_line_r"), uz = r.units("/initial/stock_line_z");
    o << "circle," << column("r", ur) << "," << column("z", uz) << ",mass_fraction\n";
    const auto r0 = r.doubles("/initial/stock_line_r"), z0 = r.doubles("/initial/stock_line_z");
    for (std::size_t k = 0; k < r0.size() && k < z0.size(); ++k)
      o << "0," << num(r0[k]) << "," << num(z0[k]) << ",0\n";
    for (const auto& c : circles) {
      const std::string g = "/circles/" + c + "/";
      const auto rr = r.doubles(g + "stock_line_r"), zz = r.doubles(g + "stock_line_z");
      const auto mf = r.exists(g + "mass_fraction") ? r.doubles(g + "mass_fraction") : std::vector<double>{};
      for (std::size_t k = 0; k < rr.size() && k < zz.size(); ++k)
        o << std::stoi(c) << "," << num(rr[k]) << "," << num(zz[k]) << ","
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
