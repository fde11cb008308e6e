#include "scene_engine.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "stockline/core/progress.hpp"
#include "stockline/core/store.hpp"

namespace stockline::dem::scenes::detail {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

SimulationSettings make_settings(const MaterialConfig& m, const RunControl& r, std::uint64_t seed) {
  SimulationSettings s;
  s.model = contact_model_from_string(m.contact_model);
  s.law.rolling_f = m.rolling_f;
  s.dt_s = r.dt_s;
  s.dt_fraction = r.dt_fraction;
  s.force_dt = r.force_dt;
  s.v_max_m_per_s = r.v_max_m_per_s;
  s.health.max_overlap_ratio = r.max_overlap_ratio;
  s.r_min_m = m.min_radius();
  s.active_set.enabled = r.active_set;
  s.active_set.rest_speed_m_per_s = r.active_rest_speed_m_per_s;
  s.active_set.rest_time_s = r.active_rest_time_s;
  s.active_set.wake_speed_m_per_s = r.active_wake_speed_m_per_s;
  s.active_set.wake_force_ratio = r.active_wake_force_ratio;
  s.active_set.every_steps = r.active_every_steps;
  s.active_set.wake_depth_m = r.active_wake_depth_m;
  s.active_set.wake_overlap_ratio = r.active_wake_overlap_ratio;
  s.seed = seed;
  return s;
}

SceneMaterials add_materials(Simulation& sim, const MaterialConfig& m) {
  SceneMaterials ids;
  Material p{m.name, m.shear_modulus_pa, m.poisson, m.density_kg_per_m3};
  // Walls get the particles' elastic properties (the seed gives no wall modulus; a stiffer wall would only
  // shorten the stable step) and the particle-wall contact coefficients.
  Material w{"wall", m.shear_modulus_pa, m.poisson, m.density_kg_per_m3};
  ids.particle = sim.add_material(p);
  ids.wall = sim.add_material(w);
  auto inter = [](const ContactPair& c) { return Interaction{c.restitution, c.mu_s, c.mu_r, c.eta_r}; };
  sim.set_interaction(ids.particle, ids.particle, inter(m.particle_particle));
  sim.set_interaction(ids.particle, ids.wall, inter(m.particle_wall));
  sim.set_interaction(ids.wall, ids.wall, inter(m.particle_wall));
  return ids;
}

SizeDistribution sizes_of(const MaterialConfig& m) {
  SizeDistribution d;
  d.radii_m = m.radii_m;
  d.mass_fractions = m.mass_fractions;
  return d;
}

Snapshot snapshot(const Simulation& sim) {
  const ParticleStore& p = sim.particles();
  Snapshot s;
  const std::size_t n = p.size();
  s.x.resize(n), s.y.resize(n), s.z.resize(n), s.vx.resize(n), s.vy.resize(n), s.vz.resize(n);
  s.r = p.radius;
  s.m = p.mass;
  s.id = p.id;
  for (std::size_t k = 0; k < n; ++k) {
    s.x[k] = p.x[k].x, s.y[k] = p.x[k].y, s.z[k] = p.x[k].z;
    s.vx[k] = p.v[k].x, s.vy[k] = p.v[k].y, s.vz[k] = p.v[k].z;
  }
  return s;
}

std::string& progress_label_storage() {
  static std::string l;
  return l;
}

namespace {
double ke_per_mass(const Simulation& s) {
  // Translational kinetic energy only: EPSD does not resist twisting, so a particle may keep spinning
  // about its contact normal on a heap that has come to rest.
  const ParticleStore& p = s.particles();
  double mass = 0, ke = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    mass += p.mass[k];
    ke += 0.5 * p.mass[k] * norm2(p.v[k]);
  }
  return mass > 0 ? ke / mass : 0.0;
}

// Throttled progress line of a stage (see set_progress_label).
class StageProgress {
 public:
  StageProgress(const char* stage, double until_s, double threshold)
      : stage_(stage), until_(until_s), threshold_(threshold) {}
  void operator()(const Simulation& s) {
    const std::string& label = progress_label_storage();
    if (label.empty() || !core::Progress::enabled()) return;
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_).count() < 10.0) return;
    last_ = now;
    // One write per line (ranks of a sweep share stderr under mpirun).
    char thr[48] = "";
    if (threshold_ > 0) std::snprintf(thr, sizeof thr, " (settled below %.1e)", threshold_);
    char line[512];
    std::snprintf(line, sizeof line,
                  "[%s] %s: t = %.3f of at most %.3g s simulated, %zu particles, KE/m = %.2e J/kg%s, %.0f s "
                  "in this stage\n",
                  label.c_str(), stage_, s.time(), until_, s.particles().size(), ke_per_mass(s), thr,
                  std::chrono::duration<double>(now - start_).count());
    std::fputs(line, stderr);
  }

 private:
  const char* stage_;
  double until_, threshold_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_ = start_;
};

double remaining_wall(const RunControl& rc, std::chrono::steady_clock::time_point t0) {
  if (rc.max_wall_s <= 0) return 0.0;
  return std::max(1e-3, rc.max_wall_s - seconds_since(t0));
}
}  // namespace

RunSummary settle(Simulation& sim, const RunControl& rc, double not_before_s, double until_s,
                  std::chrono::steady_clock::time_point wall_start, SnapshotSeries* snaps) {
  StageProgress progress("settling", until_s, rc.settle_ke_per_mass);
  auto cb = [&](const Simulation& s) {
    if (s.time() < not_before_s) return true;
    progress(s);
    // An empty scene has nothing to settle (ke_per_mass is then 0; the check stays explicit for a 0
    // threshold).
    return s.particles().size() > 0 && ke_per_mass(s) >= rc.settle_ke_per_mass;
  };
  RunSummary r = run_observed(sim, until_s, rc.settle_check_s, cb, remaining_wall(rc, wall_start), snaps);
  if (r.ok() && !r.stopped_by_callback && sim.time() >= until_s - 0.5 * sim.dt()) {
    r.status = dem::RunStatus::kTimeout;
    r.message = "not settled (translational kinetic energy per mass above " +
                std::to_string(rc.settle_ke_per_mass) + " J/kg) by the time limit " +
                std::to_string(until_s) + " s";
  }
  return r;
}

RunSummary run_sources(Simulation& sim, const RunControl& rc, double until_s,
                       std::chrono::steady_clock::time_point wall_start, SnapshotSeries* snaps) {
  StageProgress progress("inserting", until_s, 0.0);
  auto cb = [&](const Simulation& s) {
    progress(s);
    return !s.sources_done();
  };
  RunSummary r = run_observed(sim, until_s, rc.settle_check_s, cb, remaining_wall(rc, wall_start), snaps);
  if (r.ok() && !sim.sources_done()) {
    r.status = dem::RunStatus::kTimeout;
    r.message = "insertion not finished by the time limit " + std::to_string(until_s) + " s";
  }
  return r;
}

int resumable_checkpoints(const std::filesystem::path& dir, const std::string& kind,
                          const std::string& done_attr, int most, bool snapshots) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path index = dir / "resume.h5";
  if (dir.empty() || !fs::exists(index, ec)) return 0;
  auto start_fresh = [&](const std::string& why) {
    std::fprintf(stderr, "note: %s: %s; starting the run from the beginning\n", dir.c_str(), why.c_str());
    fs::remove_all(dir, ec);
    return 0;
  };
  try {
    core::H5Reader h(index);
    // With no kind asked for (the charging index has none) only the key is compared.
    if ((!kind.empty() && h.attr_string("/", "kind") != kind) ||
        h.attr_string("/", "resume_key") != resume_key())
      return start_fresh(kind.empty()
                             ? "the checkpoints were written with another config, seed, program version "
                               "or thread count, so they are not resumed"
                             : "the checkpoints were written by another scene, config, seed, program "
                               "version or thread count, so they are not resumed");
    if (snapshots) return start_fresh("a run with particle snapshots is not resumed");
    const auto k = static_cast<int>(h.attr_double("/", done_attr));
    if (k < 1 || k > most) return start_fresh("the checkpoint index is out of range");
    return k;
  } catch (const core::InputError& e) {
    return start_fresh(std::string("unreadable checkpoint index (") + e.what() + ")");
  }
}

}  // namespace stockline::dem::scenes::detail

namespace stockline::dem::scenes {
namespace {
std::filesystem::path& base_ref() {
  static std::filesystem::path p;
  return p;
}
}  // namespace
void set_snapshot_base(const std::filesystem::path& base) { base_ref() = base; }
void set_progress_label(const std::string& label) { detail::progress_label_storage() = label; }
const std::filesystem::path& snapshot_base() { return base_ref(); }
}  // namespace stockline::dem::scenes
