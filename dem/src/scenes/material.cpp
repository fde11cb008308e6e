#include "stockline/dem/scenes/material.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "stockline/dem/contact_law.hpp"

namespace stockline::dem::scenes {

Phi0Table Phi0Table::provisional() {
  // Provisional, uncalibrated (docs/scenes.md): the seed's coke point (34 deg -> mu_r 0.35, eta_r 0.32,
  // Table 4) and the other levels placed by scaling mu_r with tan(phi0) / tan(34 deg), eta_r kept.
  // Replace by the calibration output (issue 5) through `phi0_table_*` in the config.
  Phi0Table t;
  t.phi0_deg = {26.0, 28.5, 31.5, 34.0, 34.5, 37.5, 40.0};
  for (double p : t.phi0_deg) {
    t.mu_r.push_back(0.35 * std::tan(p * std::numbers::pi / 180.0) /
                     std::tan(34.0 * std::numbers::pi / 180.0));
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
ContactPair parse_pair(core::Section& s, ContactPair d, bool rolling_from_table) {
  using core::Range;
  ContactPair p;
  p.restitution =
      s.number_or("restitution", d.restitution, Range::open_closed(0.0, 1.0), "restitution coefficient e");
  p.mu_s = s.number_or("sliding_friction", d.mu_s, Range::non_negative(), "sliding (static) friction mu_s");
  if (rolling_from_table) {
    for (const char* k : {"rolling_friction", "rolling_damping"})
      if (s.has(k))
        s.fail(
            k,
            "given together with contact_from = \"phi0_table\", which sets it from the natural repose angle; "
            "remove it or set contact_from = \"explicit\"");
    p.mu_r = d.mu_r;
    p.eta_r = d.eta_r;
  } else {
    p.mu_r = s.number_or("rolling_friction", d.mu_r, Range::non_negative(),
                         "EPSD rolling friction mu_r (the seed's 'rolling stiffness coefficient')");
    p.eta_r = s.number_or("rolling_damping", d.eta_r, Range::non_negative(),
                          "EPSD rolling viscous damping ratio eta_r");
  }
  s.finish();
  return p;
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
  m.phi0_deg = s.number_or(
      "phi0_deg", 34.0, Range::closed(10.0, 60.0),
      "natural repose angle of the material (deg; recorded, and drives contact_from = phi0_table)");
  m.contact_from = s.choice_or("contact_from", "explicit", {"explicit", "phi0_table"},
                               "where the coke-coke rolling parameters come from");
  m.rolling_f = s.number_or("rolling_f", 0.0, Range::closed(0.0, 1.0), "EPSD factor f of Eq. 6 (seed: 0)");
  m.contact_model = s.choice_or("contact_model", m.contact_model, contact_model_names(),
                                "contact law of the DEM engine (docs/physics.md)");
  const bool table = m.contact_from == "phi0_table";
  Phi0Table t = Phi0Table::provisional();
  if (s.has("phi0_table_deg") || s.has("phi0_table_mu_r") || s.has("phi0_table_eta_r")) {
    t.phi0_deg =
        s.numbers("phi0_table_deg", Range::closed(0.0, 90.0), 1, 64, "phi0 rows of the contact table (deg)");
    t.mu_r = s.numbers("phi0_table_mu_r", Range::non_negative(), t.phi0_deg.size(), t.phi0_deg.size(),
                       "coke-coke mu_r for each phi0 row");
    t.eta_r = s.numbers("phi0_table_eta_r", Range::non_negative(), t.phi0_deg.size(), t.phi0_deg.size(),
                        "coke-coke eta_r for each phi0 row");
    for (std::size_t k = 1; k < t.phi0_deg.size(); ++k)
      if (!(t.phi0_deg[k] > t.phi0_deg[k - 1])) s.fail("phi0_table_deg", "must be strictly increasing");
    if (!table) s.fail("phi0_table_deg", "given but contact_from is not \"phi0_table\"");
  }
  ContactPair pp_default;
  if (table) {
    try {
      const auto [mu_r, eta_r] = t.lookup(m.phi0_deg);
      pp_default.mu_r = mu_r;
      pp_default.eta_r = eta_r;
    } catch (const core::InputError& e) {
      s.fail("phi0_deg", e.what());
    }
  }
  auto pp = s.table_or_empty("particle_particle", "coke-coke contact coefficients (seed Table 4)");
  m.particle_particle = parse_pair(pp, pp_default, table);
  auto pw = s.table_or_empty("particle_wall", "coke-wall contact coefficients (seed Table 4)");
  m.particle_wall = parse_pair(pw, ContactPair{0.17, 0.50, 0.30, 0.64}, false);
  s.finish();
  return m;
}

}  // namespace stockline::dem::scenes
