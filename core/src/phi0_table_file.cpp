#include "stockline/core/phi0_table_file.hpp"

#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "stockline/core/config.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"

namespace stockline::core {

namespace {
// The shortest text that reads back as the same double, kept a TOML float.
std::string num(double v) { return format_toml_float(v); }
std::string str(const std::string& s) { return nlohmann::json(s).dump(); }
}  // namespace

std::string to_toml(const Phi0TableFile& t) {
  std::ostringstream o;
  o << "# The phi0 -> coke-coke rolling coefficients table, written by `stockline calibrate` on a\n"
       "# kind = \"phi0-calibration\" config (docs/calibration.md, \"The calibrated phi0 table\"). Case "
       "configs\n"
       "# take it with [material] contact_from = \"phi0_table\", phi0_table_file = \"<this file>\".\n";
  o << "kind = \"phi0-table\"\n";
  o << "material = " << str(t.material) << "\n";
  o << "heap = " << str(t.heap) << "\n";
  for (const auto& l : t.levels) {
    o << "\n[[level]]\n";
    o << "phi0_deg = " << num(l.phi0_deg) << "\n";
    o << "source = " << str(l.source) << "\n";
    o << "calibrated = " << str(l.calibrated) << "\n";
    o << "mu_r = " << num(l.mu_r) << "\n";
    o << "eta_r = " << num(l.eta_r) << "\n";
    o << "uncertainty = " << num(l.uncertainty) << "\n";
    o << "status = " << str(l.status) << "\n";
    o << "evaluations = " << l.evaluations << "\n";
    o << "cpu_s = " << num(l.cpu_s) << "\n";
    o << "contact_file = " << str(l.contact_file) << "\n";
    o << "note = " << str(l.note) << "\n";
  }
  return o.str();
}

void write_phi0_table(const std::filesystem::path& path, const Phi0TableFile& t) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << to_toml(t);
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw InputError(path.string() + ": cannot write the phi0 table");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError(path.string() + ": cannot write the phi0 table (rename failed)");
  }
}

Phi0TableFile read_phi0_table(const std::filesystem::path& path, std::string* text) {
  Config cfg = Config::load_file(path);
  if (text) *text = cfg.provenance_text();
  Section r = cfg.root();
  r.choice("kind", {"phi0-table"}, "what this file holds (written by stockline calibrate)");
  return parse_phi0_table(r);
}

Phi0TableFile parse_phi0_table(Section& r) {
  Phi0TableFile t;
  t.material = r.string("material", "the material of the table");
  t.heap = r.string_or("heap", "", "the repose heap the levels were calibrated on");
  for (auto& s : r.tables("level", 1, "one row per phi0 level")) {
    Phi0Level l;
    l.phi0_deg = s.number("phi0_deg", Range::closed(10.0, 60.0), "natural repose angle of this row (deg)");
    l.source =
        s.choice("source", {"calibrated", "provisional"}, "calibrated, or the built-in provisional values");
    l.calibrated = s.string_or("calibrated", "", "key path of the calibrated coefficient");
    l.mu_r = s.number("mu_r", Range::non_negative(), "coke-coke rolling friction of this row");
    l.eta_r = s.number("eta_r", Range::non_negative(), "coke-coke rolling damping of this row");
    l.uncertainty = s.number_or("uncertainty", 0.0, Range::non_negative(), "of the calibrated value");
    l.status = s.string_or("status", "", "the calibration's status");
    l.evaluations = static_cast<int>(s.integer_or("evaluations", 0, 0, 1 << 30, "DEM evaluations"));
    l.cpu_s = s.number_or("cpu_s", 0.0, Range::non_negative(), "CPU time of the level's calibration (s)");
    l.contact_file = s.string_or("contact_file", "", "the level's contact-parameter file");
    l.note = s.string_or("note", "", "what the calibration said about the parameter choice");
    if (!t.levels.empty() && !(l.phi0_deg > t.levels.back().phi0_deg))
      s.fail("phi0_deg", "levels must be in strictly increasing phi0_deg");
    s.finish();
    t.levels.push_back(std::move(l));
  }
  r.finish();
  return t;
}

}  // namespace stockline::core
