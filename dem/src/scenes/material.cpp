#include "stockline/dem/scenes/material.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>

#include "stockline/core/phi0_table_file.hpp"
#include "stockline/core/units.hpp"
#include "stockline/dem/contact_law.hpp"

namespace stockline::dem::scenes {

Phi0Table Phi0Table::provisional() {
  // Provisional, uncalibrated (docs/scenes.md): the seed's coke point (34 deg -> mu_r 0.35, eta_r 0.32,
  // Table 4) and the other levels placed by scaling mu_r with tan(phi0) / tan(34 deg), eta_r kept.
  // Replace by the calibration output through `phi0_table_*` in the config.
  Phi0Table t;
  t.phi0_deg = {26.0, 28.5, 31.5, 34.0, 34.5, 37.5, 40.0};
  for (double p : t.phi0_deg) {
    t.mu_r.push_back(0.35 * std::tan(core::deg_to_rad(p)) / std::tan(core::deg_to_rad(34.0)));
    t.eta_r.push_back(0.32);
  }
  return t;
}

std::pair<double, double> Phi0Table::lookup(double phi0) const {
  if (phi0_deg.empty() || phi0 < phi0_deg.front() || phi0 > phi0_deg.back()) {
    std::ostringstream m;
    m << "natural repose angle " << phi0 << " deg is outside the phi0 -> contact table ["
      << (phi0_deg.empty() ? 0.0 : phi0_deg.front()) << ", " << (phi0_deg.empty() ? 0.0 : phi0_deg.back())
      << "] deg";
    throw core::InputError(m.str());
  }
  std::size_t i = 0;
  while (i + 2 < phi0_deg.size() && phi0 > phi0_deg[i + 1]) ++i;
  if (phi0_deg.size() == 1) return {mu_r[0], eta_r[0]};
  const double t = (phi0 - phi0_deg[i]) / (phi0_deg[i + 1] - phi0_deg[i]);
  return {mu_r[i] + t * (mu_r[i + 1] - mu_r[i]), eta_r[i] + t * (eta_r[i + 1] - eta_r[i])};
}

double MaterialConfig::min_radius() const { return *std::min_element(radii_m.begin(), radii_m.end()); }
double MaterialConfig::max_radius() const { return *std::max_element(radii_m.begin(), radii_m.end()); }
double MaterialConfig::mean_particle_mass() const {
  // By number: n_k proportional to w_k / m_k; mean mass = sum(w) / sum(w / m).
  double inv = 0;
  for (std::size_t k = 0; k < radii_m.size(); ++k) {
    const double m = density_kg_per_m3 * 4.0 / 3.0 * std::numbers::pi * std::pow(radii_m[k], 3);
    inv += mass_fractions[k] / m;
  }
  return 1.0 / inv;
}

namespace {
const char* const kPairKeys[] = {"restitution", "sliding_friction", "rolling_friction", "rolling_damping"};

// Reads one [material.particle_*] table. `given` holds the coefficients set from elsewhere (the phi0
// table or a calibration file, named by `source`): they must not be given here too.
ContactPair parse_pair(core::Section& s, ContactPair d, const std::vector<std::string>& given,
                       const std::string& source) {
  using core::Range;
  auto set_elsewhere = [&](const char* k) {
    if (std::find(given.begin(), given.end(), k) == given.end()) return false;
    if (s.has(k)) s.fail(k, "given together with " + source + ", which sets it; remove one of them");
    return true;
  };
  ContactPair p = d;
  if (!set_elsewhere("restitution"))
    p.restitution =
        s.number_or("restitution", d.restitution, Range::open_closed(0.0, 1.0), "restitution coefficient e");
  if (!set_elsewhere("sliding_friction"))
    p.mu_s = s.number_or("sliding_friction", d.mu_s, Range::non_negative(), "sliding (static) friction mu_s");
  if (!set_elsewhere("rolling_friction"))
    p.mu_r = s.number_or("rolling_friction", d.mu_r, Range::non_negative(),
                         "EPSD rolling friction mu_r (the seed's 'rolling stiffness coefficient')");
  if (!set_elsewhere("rolling_damping"))
    p.eta_r = s.number_or("rolling_damping", d.eta_r, Range::non_negative(),
                          "EPSD rolling viscous damping ratio eta_r");
  s.finish();
  return p;
}

double& pair_field(ContactPair& p, const std::string& leaf) {
  if (leaf == "restitution") return p.restitution;
  if (leaf == "sliding_friction") return p.mu_s;
  if (leaf == "rolling_friction") return p.mu_r;
  return p.eta_r;
}
}  // namespace

MaterialConfig parse_material(core::Section& s) {
  using core::Range;
  MaterialConfig m;
  m.name = s.string_or("name", "coke", "material name");
  const auto radii_mm = s.numbers_or("radii_mm", {0.6, 1.125, 1.7, 2.325, 2.65}, Range::positive(), 1, 64,
                                     "particle radius of each size class (mm; seed Table 2)");
  const auto pct = s.numbers_or("mass_percent", {4.0, 21.0, 46.0, 24.0, 5.0}, Range::non_negative(), 1, 64,
                                "mass percentage of each size class (wt%; seed Table 2)");
  if (pct.size() != radii_mm.size())
    s.fail("mass_percent", "has " + std::to_string(pct.size()) + " entries but radii_mm has " +
                               std::to_string(radii_mm.size()));
  const double min_r =
      s.number_or("min_radius_mm", 0.0, Range::non_negative(),
                  "truncate the distribution: drop classes below this radius (mm) and renormalise");
  m.radius_scale = s.number_or("radius_scale", 1.0, Range::closed(1.0, 20.0),
                               "coarse graining: multiply every radius by this factor (1: none)");
  double sum = 0;
  for (std::size_t k = 0; k < radii_mm.size(); ++k)
    if (radii_mm[k] >= min_r && pct[k] > 0) {
      m.radii_m.push_back(radii_mm[k] * 1e-3 * m.radius_scale);
      m.mass_fractions.push_back(pct[k]);
      sum += pct[k];
    }
  if (m.radii_m.empty() || !(sum > 0))
    s.fail("min_radius_mm", "leaves no size class with a positive mass percentage");
  for (double& f : m.mass_fractions) f /= sum;
  m.shear_modulus_pa =
      1e6 * s.number_or("shear_modulus_MPa", 5.0, Range::positive(), "shear modulus G (MPa)");
  m.poisson = s.number_or("poisson_ratio", 0.22, {-1.0, 0.5, true, true}, "Poisson ratio nu");
  m.density_kg_per_m3 =
      s.number_or("density_kg_per_m3", 1000.0, Range::positive(), "particle density (kg/m3)");
  m.contact_from = s.choice_or("contact_from", "explicit", {"explicit", "phi0_table", "calibration"},
                               "where the contact coefficients come from: the keys below, the phi0 table "
                               "(coke-coke rolling), or a calibration file");
  const bool table = m.contact_from == "phi0_table";
  const bool calibrated = m.contact_from == "calibration";
  if (!calibrated)
    for (const char* k : {"calibration_file", "calibration_parameters"})
      if (s.has(k)) s.fail(k, "given but contact_from is not \"calibration\"");
  ContactPair pp_default, pw_default{0.17, 0.50, 0.30, 0.64};
  std::vector<std::string> pp_given, pw_given;
  double phi0_default = 34.0;
  if (calibrated) {
    m.calibration_file =
        s.string("calibration_file",
                 "contact-parameter file written by stockline calibrate (relative to this config)");
    std::filesystem::path p(m.calibration_file);
    if (p.is_relative()) p = std::filesystem::path(s.source_name()).parent_path() / p;
    m.calibration_path = p.lexically_normal().string();
    try {
      m.calibration = core::read_contact_file(p, &m.calibration_text);
    } catch (const core::InputError& e) {
      s.fail("calibration_file", std::string("cannot use it: ") + e.what());
    }
    const auto& f = m.calibration;
    if (f.material != m.name)
      s.fail("calibration_file", m.calibration_path + ": key 'material' is \"" + f.material +
                                     "\", this config's material is \"" + m.name +
                                     "\"; a calibration holds only for the material it was made with");
    std::string held;
    for (const auto& q : f.parameters) held += (held.empty() ? "" : ", ") + q.key;
    const auto need =
        s.strings_or("calibration_parameters", {},
                     "key paths this config takes from the calibration file (default: all it holds)");
    for (const auto& k : need)
      if (!f.find(k))
        s.fail("calibration_parameters",
               m.calibration_path + ": has no parameter '" + k + "' (it holds: " + held + ")");
    for (const auto& q : f.parameters) {
      const std::string pre_pp = "material.particle_particle.", pre_pw = "material.particle_wall.";
      const bool is_pp = q.key.rfind(pre_pp, 0) == 0, is_pw = q.key.rfind(pre_pw, 0) == 0;
      const std::string leaf = q.key.substr(is_pp ? pre_pp.size() : is_pw ? pre_pw.size() : 0);
      const bool known = std::find(std::begin(kPairKeys), std::end(kPairKeys), leaf) != std::end(kPairKeys);
      if (!(is_pp || is_pw) || !known)
        s.fail("calibration_file",
               m.calibration_path + ": key '" + q.key +
                   "' is not a contact coefficient this material takes from a file "
                   "(material.particle_particle.* or material.particle_wall.*: restitution, "
                   "sliding_friction, rolling_friction, rolling_damping)");
      pair_field(is_pp ? pp_default : pw_default, leaf) = q.value;
      (is_pp ? pp_given : pw_given).push_back(leaf);
    }
    if (f.status != "converged")
      m.warnings.push_back(m.calibration_path + ": the calibration's status is \"" + f.status +
                           "\", not converged; its values may miss the target angle");
    phi0_default = f.target_angle_deg;
  }
  m.phi0_deg = s.number_or(
      "phi0_deg", phi0_default, Range::closed(10.0, 60.0),
      "natural repose angle of the material (deg; recorded, and drives contact_from = phi0_table; with a "
      "calibration file: its target angle)");
  if (calibrated && std::abs(m.phi0_deg - m.calibration.target_angle_deg) > 1e-9) {
    std::ostringstream w;
    w << "phi0_deg = " << m.phi0_deg << " deg here, but " << m.calibration_path << " was calibrated against "
      << m.calibration.target_angle_deg << " deg";
    m.warnings.push_back(w.str());
  }
  m.rolling_f = s.number_or("rolling_f", 0.0, Range::closed(0.0, 1.0), "EPSD factor f of Eq. 6 (seed: 0)");
  m.contact_model = s.choice_or("contact_model", m.contact_model, contact_model_names(),
                                "contact law of the DEM engine (docs/physics.md)");
  Phi0Table t = Phi0Table::provisional();
  std::vector<std::string> row_source(t.phi0_deg.size(), "provisional"), row_status(t.phi0_deg.size());
  const bool inline_table = s.has("phi0_table_deg") || s.has("phi0_table_mu_r") || s.has("phi0_table_eta_r");
  if (s.has("phi0_table_file")) {
    if (!table) s.fail("phi0_table_file", "given but contact_from is not \"phi0_table\"");
    if (inline_table) s.fail("phi0_table_file", "given together with phi0_table_deg/_mu_r/_eta_r; keep one");
    m.phi0_table_file = s.string("phi0_table_file", "calibrated phi0 table file (relative to this config)");
    std::filesystem::path p(m.phi0_table_file);
    if (p.is_relative()) p = std::filesystem::path(s.source_name()).parent_path() / p;
    m.phi0_table_path = p.lexically_normal().string();
    core::Phi0TableFile f;
    try {
      f = core::read_phi0_table(p, &m.phi0_table_text);
    } catch (const core::InputError& e) {
      s.fail("phi0_table_file", std::string("cannot use it: ") + e.what());
    }
    if (f.material != m.name)
      s.fail("phi0_table_file", m.phi0_table_path + ": key 'material' is \"" + f.material +
                                    "\", this config's material is \"" + m.name + "\"");
    t = Phi0Table{};
    row_source.clear();
    row_status.clear();
    for (const auto& l : f.levels) {
      t.phi0_deg.push_back(l.phi0_deg);
      t.mu_r.push_back(l.mu_r);
      t.eta_r.push_back(l.eta_r);
      row_source.push_back(l.source);
      row_status.push_back(l.status);
    }
  } else if (inline_table) {
    t.phi0_deg =
        s.numbers("phi0_table_deg", Range::closed(0.0, 90.0), 1, 64, "phi0 rows of the contact table (deg)");
    t.mu_r = s.numbers("phi0_table_mu_r", Range::non_negative(), t.phi0_deg.size(), t.phi0_deg.size(),
                       "coke-coke mu_r for each phi0 row");
    t.eta_r = s.numbers("phi0_table_eta_r", Range::non_negative(), t.phi0_deg.size(), t.phi0_deg.size(),
                        "coke-coke eta_r for each phi0 row");
    for (std::size_t k = 1; k < t.phi0_deg.size(); ++k)
      if (!(t.phi0_deg[k] > t.phi0_deg[k - 1])) s.fail("phi0_table_deg", "must be strictly increasing");
    if (!table) s.fail("phi0_table_deg", "given but contact_from is not \"phi0_table\"");
    row_source.assign(t.phi0_deg.size(), "given");
    row_status.assign(t.phi0_deg.size(), "");
  }
  if (table) {
    try {
      const auto [mu_r, eta_r] = t.lookup(m.phi0_deg);
      pp_default.mu_r = mu_r;
      pp_default.eta_r = eta_r;
    } catch (const core::InputError& e) {
      s.fail("phi0_deg", e.what() + (m.phi0_table_path.empty() ? std::string() : " of " + m.phi0_table_path));
    }
    pp_given = {"rolling_friction", "rolling_damping"};
    // The rows the value comes from (one when phi0 is a row, else the two around it).
    std::vector<std::size_t> rows;
    for (std::size_t k = 0; k < t.phi0_deg.size(); ++k)
      if (t.phi0_deg[k] == m.phi0_deg) rows = {k};
    if (rows.empty())
      for (std::size_t k = 0; k + 1 < t.phi0_deg.size(); ++k)
        if (t.phi0_deg[k] < m.phi0_deg && m.phi0_deg < t.phi0_deg[k + 1]) rows = {k, k + 1};
    std::ostringstream w;
    if (m.phi0_table_path.empty() && !inline_table) {
      w << "phi0 " << m.phi0_deg
        << " deg: mu_r, eta_r from the built-in phi0 table, which is provisional (not "
        << "calibrated; docs/scenes.md); give phi0_table_file = the calibrated table "
        << "(configs/calibration/phi0-table.toml)";
      m.warnings.push_back(w.str());
    } else if (!m.phi0_table_path.empty()) {
      for (auto k : rows) {
        w.str("");
        if (row_source[k] != "calibrated")
          w << "phi0 " << m.phi0_deg << " deg: the row phi0 = " << t.phi0_deg[k] << " deg of "
            << m.phi0_table_path << " is provisional, not calibrated yet";
        else if (row_status[k] != "converged")
          w << "phi0 " << m.phi0_deg << " deg: the calibration of the row phi0 = " << t.phi0_deg[k]
            << " deg of " << m.phi0_table_path << " ended " << row_status[k]
            << ": its values miss that angle";
        if (!w.str().empty()) m.warnings.push_back(w.str());
      }
    }
  }
  const std::string source =
      table ? "contact_from = \"phi0_table\"" : "contact_from = \"calibration\" (" + m.calibration_path + ")";
  auto pp = s.table_or_empty("particle_particle", "coke-coke contact coefficients (seed Table 4)");
  m.particle_particle = parse_pair(pp, pp_default, pp_given, source);
  auto pw = s.table_or_empty("particle_wall", "coke-wall contact coefficients (seed Table 4)");
  m.particle_wall = parse_pair(pw, pw_default, pw_given, source);
  s.finish();
  return m;
}

void note_calibration_fidelity(MaterialConfig& m, double dt_fraction, double dt_s) {
  if (m.contact_from != "calibration") return;
  core::ContactFidelity run;
  for (double r : m.radii_m) run.radii_mm.push_back(r * 1e3 / m.radius_scale);
  for (double f : m.mass_fractions) run.mass_percent.push_back(100.0 * f);
  run.radius_scale = m.radius_scale;
  run.dt_fraction = dt_fraction;
  run.dt_s = dt_s;
  for (const auto& d : core::fidelity_differences(m.calibration.fidelity, run))
    m.warnings.push_back("another fidelity than the calibration " + m.calibration_path + ": " + d +
                         " (the calibrated values hold for the calibration's fidelity)");
}

void write_contact_source(core::H5Writer& w, const MaterialConfig& m) {
  if (!m.phi0_table_path.empty()) {
    w.write_string("/contact/phi0_table_file", m.phi0_table_path,
                   "phi0 table file (contact_from = phi0_table)");
    w.write_string("/contact/phi0_table_text", m.phi0_table_text, "that file's text as read");
  }
  if (m.contact_from == "calibration") {
    w.write_string("/contact/calibration_file", m.calibration_path,
                   "contact-parameter file the coefficients came from (contact_from = calibration)");
    w.write_string("/contact/calibration_text", m.calibration_text, "that file's text as read");
    std::vector<std::string> keys;
    std::vector<double> values, unc;
    for (const auto& p : m.calibration.parameters)
      keys.push_back(p.key), values.push_back(p.value), unc.push_back(p.uncertainty);
    w.write_strings("/contact/calibrated_keys", keys, "key paths of the calibrated coefficients");
    w.write("/contact/calibrated_values", values, "1", "their calibrated values");
    w.write("/contact/calibrated_uncertainty", unc, "1", "their standard uncertainties");
  }
  if (!m.warnings.empty())
    w.write_strings("/contact/warnings", m.warnings, "warnings of the material reader");
}

}  // namespace stockline::dem::scenes
