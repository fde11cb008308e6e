#include "stockline/dem/scenes/scene_common.hpp"

#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>

#include "stockline/core/format.hpp"
#include "stockline/dem/scenes/material.hpp"

namespace stockline::dem::scenes {

namespace {
std::string num(double v) { return core::format_g(v, 3); }
}  // namespace

RunControl parse_run_control(core::Section& s) {
  using core::Range;
  RunControl r;
  r.dt_fraction = s.number_or("dt_fraction", r.dt_fraction, Range::closed(1e-4, 1.0),
                              "time step as a fraction of min(Rayleigh time, Hertz collision time at v_max)");
  r.dt_s = s.number_or("dt_s", 0.0, Range::closed(0.0, 1.0),
                       "explicit time step in s (0: automatic; else at least 1e-9 s)");
  if (r.dt_s > 0.0 && r.dt_s < 1e-9)
    s.fail("dt_s", "expected 0 (automatic) or a step of at least 1e-9 s, found " + num(r.dt_s) + " s");
  r.force_dt = s.boolean_or("force_dt", false, "accept a dt_s above the stable bound (on purpose only)");
  r.v_max_m_per_s = s.number_or("v_max_m_per_s", r.v_max_m_per_s, Range::positive(),
                                "largest impact speed, for the Hertz collision time (m/s)");
  r.settle_ke_per_mass = s.number_or("settle_ke_J_per_kg", r.settle_ke_per_mass, Range::positive(),
                                     "settled when kinetic energy per unit mass falls below this (J/kg)");
  r.settle_check_s = s.number_or("settle_check_s", r.settle_check_s, Range::positive(),
                                 "simulated time between settling checks (s)");
  r.min_settle_s = s.number_or("min_settle_s", r.min_settle_s, Range::non_negative(),
                               "settle at least this long after an insertion ends (s)");
  r.max_time_s = s.number_or("max_time_s", r.max_time_s, Range::positive(),
                             "simulated-time limit; beyond it the run ends with status timeout (s)");
  r.max_wall_s = s.number_or("max_wall_s", 0.0, Range::non_negative(), "wall-clock limit (s, 0: none)");
  r.max_overlap_ratio =
      s.number_or("max_overlap_ratio", r.max_overlap_ratio, Range::closed(0.01, 1.0),
                  "a contact overlap above this fraction of the smaller radius ends the run as diverged (1)");
  r.snapshots = static_cast<int>(
      s.integer_or("snapshots", 0, 0, 1000,
                   "particle snapshots (XDMF + HDF5 for ParaView) at the end of each stage (each circle of a "
                   "charging run); 0: none"));
  r.snapshot_every_steps =
      s.integer_or("snapshot_every_steps", 0, 0, std::numeric_limits<std::int32_t>::max(),
                   "time series: also a snapshot every N time steps, in the same .xdmf "
                   "collection (0: none)");
  r.snapshot_every_s = s.number_or("snapshot_every_s", 0.0, Range::non_negative(),
                                   "time series: also a snapshot at the first step at or after every T s of "
                                   "simulated time, in the same .xdmf collection (0: none)");
  r.max_particles = static_cast<double>(s.integer_or(
      "max_particles", 2000000, 1, std::int64_t{1} << 40,
      "refuse the config when its estimated particle count (mass / mean particle mass) is above this "
      "(simulate --force runs it anyway)"));
  r.max_steps = static_cast<double>(s.integer_or(
      "max_steps", 2000000000, 1, std::int64_t{1} << 50,
      "refuse the config when its estimated step count (simulated time / dt) is above this (simulate "
      "--force runs it anyway)"));
  auto a = s.table_or_empty("active_set",
                            "the engine's active set: particles at rest are frozen (not integrated, their "
                            "mutual contacts not evaluated) until something moving reaches them");
  r.active_set =
      a.boolean_or("enabled", false, "freeze particles at rest (off: every particle is simulated)");
  r.active_rest_speed_m_per_s =
      1e-3 * a.number_or("rest_speed_mm_per_s", 1e3 * r.active_rest_speed_m_per_s, Range::non_negative(),
                         "at rest below this speed, with a spin speed |w| r below the wake speed (mm/s)");
  r.active_rest_time_s = a.number_or("rest_time_s", r.active_rest_time_s, Range::non_negative(),
                                     "time at rest, with no moving neighbour, before a particle freezes (s)");
  r.active_wake_speed_m_per_s =
      1e-3 * a.number_or("wake_speed_mm_per_s", 1e3 * r.active_wake_speed_m_per_s, Range::positive(),
                         "a neighbour (within the skin) faster than this wakes a frozen particle (mm/s)");
  r.active_wake_force_ratio =
      a.number_or("wake_force_ratio", r.active_wake_force_ratio, Range::positive(),
                  "a frozen particle pushed by active ones harder than this times the weight of the heaviest "
                  "particle wakes (1)");
  r.active_every_steps = static_cast<int>(a.integer_or("every_steps", r.active_every_steps, 1, 1000000,
                                                       "freeze and wake checks every this many time steps"));
  r.active_wake_depth_m =
      1e-3 *
      a.number_or("wake_depth_mm", 1e3 * r.active_wake_depth_m, Range::non_negative(),
                  "a frozen particle deeper than this below the free surface (the top of the particles "
                  "slower than the wake speed) is not woken by its neighbours' speed or force (mm; 0: "
                  "no depth limit)");
  r.active_wake_overlap_ratio =
      a.number_or("wake_overlap_ratio", r.active_wake_overlap_ratio, Range::positive(),
                  "a frozen particle that an active one overlaps by more than this fraction of the smaller "
                  "radius wakes, at any depth (1)");
  if (r.active_wake_speed_m_per_s < r.active_rest_speed_m_per_s)
    a.fail("wake_speed_mm_per_s", "must be at least rest_speed_mm_per_s (" +
                                      std::to_string(1e3 * r.active_rest_speed_m_per_s) + " mm/s)");
  a.finish();
  s.finish();
  return r;
}

namespace {
bool g_force_limits = false;
}  // namespace

void set_force_limits(bool force) { g_force_limits = force; }

InsertionCheck insertion_check(const std::vector<double>& radii_m, const std::vector<double>& mass_fractions,
                               const std::vector<std::int64_t>& counts) {
  InsertionCheck c;
  c.radius_m = radii_m;
  const std::size_t n = radii_m.size();
  double sum = 0.0;
  c.configured.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) sum += c.configured[k] = mass_fractions[k] / std::pow(radii_m[k], 3);
  for (double& p : c.configured) p = sum > 0.0 ? p / sum : 0.0;
  for (std::size_t k = 0; k < n && k < counts.size(); ++k) c.particles += counts[k];
  const double N = static_cast<double>(c.particles);
  c.inserted.assign(n, 0.0);
  c.tolerance.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double p = c.configured[k];
    c.inserted[k] = N > 0 && k < counts.size() ? static_cast<double>(counts[k]) / N : 0.0;
    c.tolerance[k] = N > 0 ? 3.0 * std::sqrt(p * (1.0 - p) / N) + 1.0 / N : 1.0;
    if (N > 0 && std::abs(c.inserted[k] - p) > c.tolerance[k]) c.within = false;
  }
  return c;
}

void write_insertion_check(core::H5Writer& w, const InsertionCheck& c) {
  w.write("/insertion/class_radius", c.radius_m, "m", "size classes of the material");
  w.write("/insertion/configured_number_fraction", c.configured, "1",
          "number fraction the distribution gives");
  w.write("/insertion/inserted_number_fraction", c.inserted, "1",
          "number fraction of the inserted particles");
  w.write("/insertion/tolerance", c.tolerance, "1", "3 sqrt(p (1 - p) / N) + 1 / N per class");
  w.attr("/insertion", "particles", c.particles);
  w.attr("/insertion", "within_tolerance", static_cast<std::int64_t>(c.within ? 1 : 0));
}

namespace {
std::filesystem::path g_resume_dir;
std::string g_resume_key;
}  // namespace
void set_resume(const std::filesystem::path& dir, const std::string& key) {
  g_resume_dir = dir;
  g_resume_key = key;
}
const std::filesystem::path& resume_dir() { return g_resume_dir; }
const std::string& resume_key() { return g_resume_key; }
bool force_limits() { return g_force_limits; }

void check_run_size(core::Section& root, const RunControl& run, const MaterialConfig& material,
                    double mass_kg, double simulated_time_s, const std::string& mass_from) {
  if (g_force_limits) return;
  const double m = material.mean_particle_mass();
  const double particles = m > 0.0 ? mass_kg / m : 0.0;
  core::Section r = root.table_or_empty("run", "time step, settling and limits");
  if (!(particles <= run.max_particles))
    r.fail("max_particles", "the config asks for about " + num(particles) + " particles (" + num(mass_kg) +
                                " kg from " + mass_from + " at a mean particle mass of " + num(m) +
                                " kg), above run.max_particles = " + num(run.max_particles) +
                                "; lower the mass, raise run.max_particles, or pass --force");
  // Rayleigh time of the smallest particle (Li et al. 2005): pi r sqrt(rho / G) / (0.1631 nu + 0.8766).
  const double rmin = material.min_radius();
  const double tr = std::numbers::pi * rmin *
                    std::sqrt(material.density_kg_per_m3 / material.shear_modulus_pa) /
                    (0.1631 * material.poisson + 0.8766);
  const double dt = run.dt_s > 0.0 ? run.dt_s : run.dt_fraction * tr;
  const double steps = dt > 0.0 ? simulated_time_s / dt : std::numeric_limits<double>::infinity();
  if (!(steps <= run.max_steps))
    r.fail(run.dt_s > 0.0 ? "dt_s" : "dt_fraction",
           "the run may take about " + num(steps) + " steps (" + num(simulated_time_s) +
               " s of simulated time at dt = " + num(dt) +
               " s), above run.max_steps = " + num(run.max_steps) +
               "; raise the step, lower run.max_time_s, raise run.max_steps, or pass --force");
}

}  // namespace stockline::dem::scenes
