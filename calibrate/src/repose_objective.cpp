#include "stockline/calibrate/repose_objective.hpp"

#include <sstream>

namespace stockline::calibrate {

namespace {
std::string num(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}
}  // namespace

ReposeObjective::ReposeObjective(dem::scenes::ReposeConfig scene,
                                 std::vector<std::pair<std::string, std::string>> sig)
    : scene_(std::move(scene)), signature_(std::move(sig)) {
  const auto& pp = scene_.material.particle_particle;
  const auto& pw = scene_.material.particle_wall;
  specs_ = {
      {"eta_r", "coke-coke rolling viscous damping ratio (seed Eq. 8, Table 4: 0.32)", "1", pp.eta_r, 0.05,
       1.0, 0.0, 5.0, true},
      {"eta_r_wall", "coke-wall rolling viscous damping ratio (Table 4: 0.64)", "1", pw.eta_r, 0.05, 1.0, 0.0,
       5.0, true},
      {"mu_r", "coke-coke rolling friction coefficient (Table 4: 0.35)", "1", pp.mu_r, 0.05, 0.8, 0.0, 2.0,
       true},
      {"mu_s", "coke-coke sliding friction coefficient (Table 4: 0.57)", "1", pp.mu_s, 0.2, 1.0, 0.0, 2.0,
       true},
      {"mu_r_wall", "coke-wall rolling friction coefficient (Table 4: 0.30)", "1", pw.mu_r, 0.05, 0.8, 0.0,
       2.0, false},
      {"mu_s_wall", "coke-wall sliding friction coefficient (Table 4: 0.50)", "1", pw.mu_s, 0.2, 1.0, 0.0,
       2.0, false},
  };
}

ReposeObjective ReposeObjective::parse(core::Section& scene) {
  // The scene parser reads every key of the table and calls finish(); its resolved values (defaults
  // included) identify the set-up, so a history is resumed only for the same scene.
  dem::scenes::ReposeConfig cfg = dem::scenes::parse_repose_config(scene);
  std::vector<std::pair<std::string, std::string>> sig;
  const auto& m = cfg.material;
  auto add = [&](const std::string& k, double v) { sig.emplace_back(k, num(v)); };
  sig.emplace_back("scene.name", cfg.name);
  sig.emplace_back("scene.pour", cfg.pour);
  sig.emplace_back("scene.material.contact_from", m.contact_from);
  for (std::size_t i = 0; i < m.radii_m.size(); ++i)
    add("scene.material.radius_m." + std::to_string(i), m.radii_m[i]);
  for (std::size_t i = 0; i < m.mass_fractions.size(); ++i)
    add("scene.material.mass_fraction." + std::to_string(i), m.mass_fractions[i]);
  add("scene.material.radius_scale", m.radius_scale);
  add("scene.material.shear_modulus_pa", m.shear_modulus_pa);
  add("scene.material.poisson", m.poisson);
  add("scene.material.density_kg_per_m3", m.density_kg_per_m3);
  add("scene.material.phi0_deg", m.phi0_deg);
  add("scene.material.rolling_f", m.rolling_f);
  for (const auto* pair : {&m.particle_particle, &m.particle_wall}) {
    const std::string k = pair == &m.particle_particle ? "scene.material.pp." : "scene.material.pw.";
    add(k + "restitution", pair->restitution);
    add(k + "mu_s", pair->mu_s);
    add(k + "mu_r", pair->mu_r);
    add(k + "eta_r", pair->eta_r);
  }
  add("scene.base_diameter_m", cfg.base_diameter_m);
  add("scene.kill_depth_m", cfg.kill_depth_m);
  add("scene.pour_height_m", cfg.pour_height_m);
  add("scene.funnel_outlet_diameter_m", cfg.funnel_outlet_diameter_m);
  add("scene.funnel_top_diameter_m", cfg.funnel_top_diameter_m);
  add("scene.funnel_height_m", cfg.funnel_height_m);
  add("scene.cylinder_diameter_m", cfg.cylinder_diameter_m);
  add("scene.cylinder_height_m", cfg.cylinder_height_m);
  add("scene.cylinder_lift_speed_m_per_s", cfg.cylinder_lift_speed_m_per_s);
  add("scene.mass_kg", cfg.mass_kg);
  add("scene.mass_rate_kg_per_s", cfg.mass_rate_kg_per_s);
  add("scene.radial_bins", cfg.radial_bins);
  add("scene.sectors", cfg.sectors);
  add("scene.flank_from", cfg.flank_from);
  add("scene.flank_to", cfg.flank_to);
  const auto& r = cfg.run;
  add("scene.run.dt_fraction", r.dt_fraction);
  add("scene.run.dt_s", r.dt_s);
  add("scene.run.force_dt", r.force_dt ? 1.0 : 0.0);
  add("scene.run.v_max_m_per_s", r.v_max_m_per_s);
  add("scene.run.settle_ke_per_mass", r.settle_ke_per_mass);
  add("scene.run.settle_check_s", r.settle_check_s);
  add("scene.run.min_settle_s", r.min_settle_s);
  add("scene.run.max_time_s", r.max_time_s);
  add("scene.run.max_wall_s", r.max_wall_s);
  return ReposeObjective(std::move(cfg), std::move(sig));
}

ReplicateResult ReposeObjective::run(std::span<const double> v, std::uint64_t seed) const {
  dem::scenes::ReposeOverrides o;
  o.eta_r_pp = v[0];
  o.eta_r_pw = v[1];
  o.mu_r = v[2];
  o.mu_s = v[3];
  o.mu_r_pw = v[4];
  o.mu_s_pw = v[5];
  dem::scenes::ReposeConfig cfg = scene_;
  cfg.run.snapshots = 0;  // no ParaView output from calibration replicates
  const dem::scenes::ReposeResult res = dem::scenes::run_repose_test(cfg, seed, o);
  ReplicateResult r;
  r.ok = res.ok();
  r.angle_deg = res.angle_deg;
  r.time_s = res.wall_time_s;
  if (!r.ok) r.message = std::string(dem::scenes::to_string(res.status)) + ": " + res.status_message;
  return r;
}

}  // namespace stockline::calibrate
