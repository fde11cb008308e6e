#include "stockline/core/contact_file.hpp"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "stockline/core/config.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"

namespace stockline::core {

namespace {
// A TOML float that reads back bit for bit (the shortest text of the double, kept a float).
std::string toml_number(double v) { return format_toml_float(v); }
std::string toml_string(const std::string& s) { return nlohmann::json(s).dump(); }
std::string toml_numbers(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + toml_number(v[i]);
  return s + "]";
}
std::string list_mm(const std::vector<double>& v) {
  std::ostringstream o;
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
  return o.str();
}
bool same(const std::vector<double>& a, const std::vector<double>& b, double rel) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::abs(a[i] - b[i]) > rel * std::max(std::abs(a[i]), std::abs(b[i]))) return false;
  return true;
}
}  // namespace

const ContactParameter* ContactFile::find(const std::string& key) const {
  for (const auto& p : parameters)
    if (p.key == key || (!p.alias.empty() && p.alias == key)) return &p;
  return nullptr;
}

std::string to_toml(const ContactFile& f) {
  std::ostringstream o;
  o << "# Contact parameters calibrated by `stockline calibrate` (docs/calibration.md). A scene config "
       "takes\n"
       "# them by reference: [material] contact_from = \"calibration\", calibration_file = \"<this "
       "file>\".\n";
  o << "kind = \"contact-parameters\"\n";
  o << "material = " << toml_string(f.material) << "\n";
  o << "status = " << toml_string(f.status) << "\n";
  o << "target_angle_deg = " << toml_number(f.target_angle_deg) << "\n";
  o << "angle_deg = " << toml_number(f.angle_deg) << "\n";
  o << "angle_stderr_deg = " << toml_number(f.angle_stderr_deg) << "\n";
  o << "evaluations = " << f.evaluations << "\n";
  o << "replicate_runs = " << f.replicate_runs << "\n";
  o << "cpu_s = " << toml_number(f.cpu_s) << "\n";
  o << "calibration_config = " << toml_string(f.calibration_config) << "\n";
  o << "history = " << toml_string(f.history) << "\n";
  o << "note = " << toml_string(f.note) << "\n";
  o << "stockline_version = " << toml_string(f.stockline_version) << "\n";
  o << "git_revision = " << toml_string(f.git_revision) << "\n";
  o << "created_utc = " << toml_string(f.created_utc) << "\n";
  for (const auto& p : f.parameters) {
    o << "\n[[parameter]]\n";
    o << "key = " << toml_string(p.key) << "\n";
    o << "alias = " << toml_string(p.alias) << "\n";
    o << "value = " << toml_number(p.value) << "\n";
    o << "uncertainty = " << toml_number(p.uncertainty) << "\n";
    o << "unit = " << toml_string(p.unit) << "\n";
  }
  const auto& d = f.fidelity;
  o << "\n[fidelity]\n";
  o << "radii_mm = " << toml_numbers(d.radii_mm) << "\n";
  o << "mass_percent = " << toml_numbers(d.mass_percent) << "\n";
  o << "radius_scale = " << toml_number(d.radius_scale) << "\n";
  o << "dt_fraction = " << toml_number(d.dt_fraction) << "\n";
  o << "dt_s = " << toml_number(d.dt_s) << "\n";
  o << "heap = " << toml_string(d.heap) << "\n";
  o << "base_diameter_mm = " << toml_number(d.base_diameter_mm) << "\n";
  o << "mass_kg = " << toml_number(d.mass_kg) << "\n";
  return o.str();
}

void write_contact_file(const std::filesystem::path& path, const ContactFile& f) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << to_toml(f);
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw InputError(path.string() + ": cannot write the contact-parameter file");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError(path.string() + ": cannot write the contact-parameter file (rename failed)");
  }
}

ContactFile read_contact_file(const std::filesystem::path& path, std::string* text) {
  Config cfg = Config::load_file(path);
  if (text) *text = cfg.provenance_text();
  Section r = cfg.root();
  r.choice("kind", {"contact-parameters"}, "what this file holds (written by stockline calibrate)");
  return parse_contact_file(r);
}

ContactFile parse_contact_file(Section& r) {
  ContactFile f;
  f.material = r.string("material", "the material the parameters were calibrated for");
  f.status = r.string_or("status", "", "the calibration's status");
  f.target_angle_deg = r.number("target_angle_deg", Range{0.0, 90.0, true, true}, "calibration target (deg)");
  f.angle_deg = r.number_or("angle_deg", 0.0, Range::any(), "angle measured at the calibrated point (deg)");
  f.angle_stderr_deg =
      r.number_or("angle_stderr_deg", 0.0, Range::non_negative(), "its standard error (deg)");
  f.evaluations = static_cast<int>(r.integer_or("evaluations", 0, 0, 1 << 30, "DEM evaluations"));
  f.replicate_runs = static_cast<int>(r.integer_or("replicate_runs", 0, 0, 1 << 30, "replicate runs"));
  f.cpu_s = r.number_or("cpu_s", 0.0, Range::non_negative(), "CPU time of the calibration (s)");
  f.calibration_config = r.string_or("calibration_config", "", "the calibration config");
  f.history = r.string_or("history", "", "the calibration history file");
  f.note = r.string_or("note", "", "what the calibration said about the parameter choice");
  f.stockline_version = r.string_or("stockline_version", "", "version that wrote the file");
  f.git_revision = r.string_or("git_revision", "", "git revision that wrote the file");
  f.created_utc = r.string_or("created_utc", "", "when the file was written");
  for (auto& p : r.tables("parameter", 1, "the calibrated parameters")) {
    ContactParameter c;
    c.key = p.string("key", "key path in a scene config");
    c.alias = p.string_or("alias", "", "short name");
    c.value = p.number("value", Range::any(), "calibrated value");
    c.uncertainty = p.number_or("uncertainty", 0.0, Range::non_negative(), "standard uncertainty");
    c.unit = p.string_or("unit", "1", "unit");
    for (const auto& q : f.parameters)
      if (q.key == c.key) p.fail("key", "parameter '" + c.key + "' is given twice");
    p.finish();
    f.parameters.push_back(std::move(c));
  }
  auto d = r.table_or_empty("fidelity", "the fidelity the calibration ran at");
  auto& fd = f.fidelity;
  fd.radii_mm = d.numbers_or("radii_mm", {}, Range::positive(), 0, 64, "size classes (mm)");
  fd.mass_percent = d.numbers_or("mass_percent", {}, Range::non_negative(), 0, 64, "their mass shares (wt%)");
  if (fd.mass_percent.size() != fd.radii_mm.size())
    d.fail("mass_percent", "has " + std::to_string(fd.mass_percent.size()) + " entries, radii_mm " +
                               std::to_string(fd.radii_mm.size()));
  fd.radius_scale = d.number_or("radius_scale", 1.0, Range::positive(), "coarse-graining factor");
  fd.dt_fraction = d.number_or("dt_fraction", 0.0, Range::non_negative(), "time step fraction of the bound");
  fd.dt_s = d.number_or("dt_s", 0.0, Range::non_negative(), "explicit time step (s)");
  fd.heap = d.string_or("heap", "", "the repose heap");
  fd.base_diameter_mm = d.number_or("base_diameter_mm", 0.0, Range::non_negative(), "heap base (mm)");
  fd.mass_kg = d.number_or("mass_kg", 0.0, Range::non_negative(), "mass poured (kg)");
  d.finish();
  r.finish();
  return f;
}

std::vector<std::string> fidelity_differences(const ContactFidelity& cal, const ContactFidelity& run) {
  std::vector<std::string> out;
  std::ostringstream o;
  if (!cal.radii_mm.empty() &&
      (!same(cal.radii_mm, run.radii_mm, 1e-9) || !same(cal.mass_percent, run.mass_percent, 1e-6))) {
    o << "size classes " << list_mm(run.radii_mm) << " mm (" << list_mm(run.mass_percent) << " wt%) here, "
      << list_mm(cal.radii_mm) << " mm (" << list_mm(cal.mass_percent) << " wt%) in the calibration";
    out.push_back(o.str());
  }
  if (std::abs(cal.radius_scale - run.radius_scale) > 1e-12) {
    o.str("");
    o << "radius_scale " << run.radius_scale << " here, " << cal.radius_scale << " in the calibration";
    out.push_back(o.str());
  }
  const bool cal_dt = cal.dt_s > 0 || cal.dt_fraction > 0;
  if (cal_dt &&
      (std::abs(cal.dt_s - run.dt_s) > 1e-15 || std::abs(cal.dt_fraction - run.dt_fraction) > 1e-12)) {
    o.str("");
    auto dt = [](const ContactFidelity& f) {
      std::ostringstream s;
      if (f.dt_s > 0)
        s << "dt_s " << f.dt_s << " s";
      else
        s << "dt_fraction " << f.dt_fraction;
      return s.str();
    };
    o << "time step " << dt(run) << " here, " << dt(cal) << " in the calibration";
    out.push_back(o.str());
  }
  return out;
}

}  // namespace stockline::core
