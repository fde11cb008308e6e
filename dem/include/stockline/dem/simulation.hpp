#pragma once
// The DEM engine facade. A Simulation owns the particles, materials, walls, sources, neighbour grid,
// contact history and the integrator (velocity Verlet, translation and rotation, gravity).
//
//   Simulation sim(settings);
//   MaterialId coke = sim.add_material(Material{});          // particles
//   MaterialId steel = sim.add_material({"wall", 70e9, 0.3, 7800});
//   sim.set_interaction(coke, coke, {0.18, 0.57, 0.35, 0.32});
//   sim.set_interaction(coke, steel, {0.17, 0.50, 0.30, 0.64});
//   sim.add_wall({PlaneWall{{0,0,0},{0,0,1}}, Motion::fixed(), steel, "floor"});
//   sim.add_source(SourceSpec{...});
//   RunSummary s = sim.run(2.0, 0.01, [](const Simulation& s) { ...; return true; });
//
// Materials, interactions and the contact model are fixed at the first step (initialise()): the pair
// table is precomputed and the time step chosen then. Particles, walls, sources and wall motions can be
// changed at any time between steps.
//
// Determinism: for the same inputs, seed and OpenMP thread count the state is bitwise identical. (The
// force accumulation is in a fixed order that does not depend on the thread count either, so in
// practice 1 and 2 threads agree too; only the same thread count is promised.)
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stockline/dem/contact_law.hpp"
#include "stockline/dem/insertion.hpp"
#include "stockline/dem/material.hpp"
#include "stockline/dem/particles.hpp"
#include "stockline/dem/vec3.hpp"
#include "stockline/dem/walls.hpp"

namespace stockline::dem {

// ---- time step (physics.md, "Integration and time step") ----
struct TimeStepInfo {
  double rayleigh_s = 0.0;   // T_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766) of the smallest particle, s
  double hertz_s = 0.0;      // t_c = 2.87 (m*^2 / (R* Y*^2 v_max))^(1/5), smallest over material pairs, s
  double reference_s = 0.0;  // min(rayleigh_s, hertz_s), s
  double bound_s = 0.0;      // largest accepted step: min(kRayleighBound T_R, kHertzBound t_c), s
  double dt_s = 0.0;         // step in use, s
  bool forced = false;       // dt above bound_s accepted because force_dt was set
};
inline constexpr double kRayleighBound = 0.5;  // fraction of T_R accepted without force_dt
inline constexpr double kHertzBound =
    0.2;  // fraction of t_c accepted without force_dt (>= 5 steps per contact)

// Compute the time-step information for particles with radii in [r_min, ...] of the given materials.
// `particle_materials` lists the materials particles can have; walls use every material in the table.
TimeStepInfo compute_time_step(const std::vector<Material>& materials,
                               const std::vector<MaterialId>& particle_materials, double r_min_m,
                               double v_max_m_per_s, double dt_fraction, double dt_requested_s,
                               bool force_dt);

// ---- health checks ----
struct HealthSettings {
  int every_steps = 200;             // check interval, steps
  double max_overlap_ratio = 0.3;    // overlap / smaller radius above this: Diverged, 1
  double max_speed_m_per_s = 100.0;  // any particle faster: Diverged, m/s
  bool check_energy = true;          // energy growth without input: Diverged
  // Diverged when, between two checks with no insertion and no moving wall, KE + PE(gravity) + Hertz elastic
  // energy grows by more than energy_growth_rel * (KE + elastic) + energy_floor_j_per_kg * total mass.
  // (The tangential and rolling springs also store energy that is not counted, hence the margin.)
  double energy_growth_rel = 0.25;
  double energy_floor_j_per_kg = 1e-5;
};

// Outcome of a run. The engine sets the first four; kUnmeasurable is a scene's verdict: the simulation ran,
// but its measurement is not valid (no heap to fit, a repose funnel that blocked and still holds the
// material).
enum class RunStatus { kOk, kDiverged, kEscaped, kTimeout, kUnmeasurable };
const char* to_string(RunStatus s);

// Outcome of a run (never an exception for a physical failure).
struct RunSummary {
  RunStatus status = RunStatus::kOk;
  std::string message;  // what failed, with numbers (empty when ok)
  bool stopped_by_callback = false;
  std::int64_t steps = 0;             // total steps since the start of the simulation
  double time_s = 0.0;                // simulated time reached, s
  double wall_s = 0.0;                // wall-clock time of this run() call, s
  std::int64_t particles = 0;         // particles at the end
  std::int64_t inserted = 0;          // inserted by sources, total
  std::int64_t removed = 0;           // removed (kill plane, escaped with remove_escaped, user), total
  std::int64_t rebuilds = 0;          // neighbour-list rebuilds, total
  double max_overlap_ratio = 0.0;     // largest overlap / min radius seen at health checks, 1
  double kinetic_energy_j = 0.0;      // at the end, J
  double particle_steps_per_s = 0.0;  // throughput of this run() call
  bool ok() const { return status == RunStatus::kOk; }
};

// An axis-aligned box (escape domain).
struct Box {
  Vec3 lo, hi;  // m
  bool contains(const Vec3& p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
};

// The active set (docs/dem-engine.md, "Active set"): particles at rest and away from moving ones are frozen:
// not integrated, their pairs among themselves not listed nor evaluated (their contact history kept), while
// active particles still touch them as static neighbours. Off (no state, nothing in the time loop) unless
// `enabled`. Every `every_steps` steps: a particle whose speed and spin speed (|w| r) stay below
// `rest_speed_m_per_s` for `rest_time_s`, with no listed partner moving faster than that, is frozen (its
// velocity and spin are set to zero); a frozen particle is woken when a listed active partner moves faster
// than `wake_speed_m_per_s` or a moving wall touches it. At every step a frozen particle is woken when the
// force its active partners exert on it exceeds `wake_force_ratio` times the weight of the heaviest
// particle (an impact: a static load, even under a deep bed, stays far below that). Deterministic;
// checkpointed.
struct ActiveSetSettings {
  bool enabled = false;
  double rest_speed_m_per_s = 0.005;  // at rest below this speed (spin speed |w| r below the wake speed), m/s
  double rest_time_s = 0.02;          // dwell time at rest before freezing, s
  double wake_speed_m_per_s = 0.05;   // a listed active partner faster than this wakes a frozen particle, m/s
  double wake_force_ratio = 50.0;  // wake when the active partners' force exceeds this x heaviest weight, 1
  int every_steps = 20;            // freeze and speed/wall wake checks every this many steps
  // A frozen particle deeper than this below the free surface (the top of the particles slower than the
  // wake speed, lowest of its own and the 8 neighbouring columns) is not woken by partners' speed or force
  // (a moving wall still wakes it), m; 0: no depth limit.
  double wake_depth_m = 0.0;
  // A frozen particle that an active partner overlaps by more than this fraction of the smaller radius wakes
  // at any depth (checked at every step; a frozen particle is a rigid obstacle, which holds while its
  // contacts stay near the overlap of a static load), 1.
  double wake_overlap_ratio = 0.1;
};

struct SimulationSettings {
  ContactModel model = ContactModel::kHertzMindlinEpsd;
  LawConstants law;               // rolling_f (default 0 as the seed), limit_force (default on)
  Vec3 gravity{0.0, 0.0, -9.81};  // m/s2
  double dt_s = 0.0;              // requested step (0: automatic), s
  double dt_fraction = 0.2;       // automatic step = dt_fraction * min(T_R, t_c(v_max)), 1
  bool force_dt = false;          // accept dt_s above the bound (a warning in the log, recorded)
  double v_max_m_per_s = 3.0;     // impact speed for the Hertz time, m/s
  double r_min_m = 0.0;           // smallest radius for the step (0: from particles and sources), m
  double skin_m = 0.0;            // Verlet skin (0: half the smallest radius), m
  int resort_every = 1;           // re-sort particles into cell order every this many rebuilds (0: never)
  HealthSettings health;
  std::optional<Box> domain;           // particles leaving it have escaped
  bool remove_escaped = false;         // true: remove escaped particles (counted); false: status Escaped
  std::optional<double> kill_below_z;  // particles with z below this are removed (counted), m
  // Angular periodicity: the sector 0 <= theta < periodic_sector_rad about the z axis through the origin is
  // periodic. A particle leaving through one side re-enters through the other (position, velocity and spin
  // rotated), and particles near one side interact with the rotated images of those near the other. In
  // (0, pi]. Off (no state, no code in the time loop) when unset. Every particle must be farther from the
  // axis than the cut-off over sin(angle) (an inner wall does that); the run fails with Diverged otherwise.
  std::optional<double> periodic_sector_rad;
  ActiveSetSettings active_set;  // off by default
  std::uint64_t seed = 1;        // seeds the sources' RNGs
};

class Simulation {
 public:
  explicit Simulation(SimulationSettings settings = {});
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  // ---- scene (before the first step) ----
  MaterialId add_material(const Material& m);
  // Interaction of a material pair (symmetric). Pairs never set use the default Interaction.
  void set_interaction(MaterialId a, MaterialId b, const Interaction& i);

  // ---- scene (any time) ----
  WallId add_wall(const WallSpec& w);
  void set_wall_motion(WallId id, const Motion& m);  // keeps the current pose
  void set_wall_enabled(WallId id, bool enabled);
  std::size_t wall_count() const;
  Pose wall_pose(WallId id) const;              // current pose (body -> world)
  std::size_t add_source(const SourceSpec& s);  // returns the source index
  const SourceState& source_state(std::size_t index) const;
  bool sources_done() const;  // every source has inserted its total mass
  ParticleId add_particle(const ParticleInit& p);
  // Fill a region at once with `count` particles from `sizes` (random, non-overlapping with each other and
  // the existing particles, seeded by `seed`). Returns the number placed (less when the region is full).
  std::size_t fill_region(const Region& region, const SizeDistribution& sizes, MaterialId material,
                          std::size_t count, std::uint64_t seed, const Vec3& velocity = {});
  // Remove particles; `pred(store, index)` returns true for those to remove. Returns the count.
  std::size_t remove_if(const std::function<bool(const ParticleStore&, std::size_t)>& pred);

  // ---- running ----
  void initialise();  // idempotent; called by the first step(). Throws core::InputError for a bad setup
                      // (e.g. a requested dt above the bound, with the bound in the message).
  // One step. Returns false (and sets the summary status) when a health check failed.
  bool step();
  // Run until simulated time `until_s`; every `interval_s` of simulated time (and at the end) call
  // `callback(*this)`; a false return stops the run. max_wall_s > 0 gives status Timeout past that wall time.
  RunSummary run(double until_s, double interval_s = 0.0,
                 const std::function<bool(const Simulation&)>& callback = {}, double max_wall_s = 0.0);
  const RunSummary& summary() const;

  // ---- state ----
  const ParticleStore& particles() const;
  ParticleStore& particles_mutable();  // change velocities etc. between steps (not the ordering)
  double time() const;
  std::int64_t step_count() const;
  double dt() const;
  const TimeStepInfo& time_step() const;
  const SimulationSettings& settings() const;
  const std::vector<Material>& materials() const;
  double kinetic_energy() const;      // J
  double potential_energy() const;    // gravity, relative to the origin, J
  std::size_t contact_count() const;  // particle-particle contacts at the last force evaluation
  std::size_t wall_contact_count() const;
  double max_overlap_ratio() const;  // at the last force evaluation, 1
  // Active set (settings.active_set): particles frozen now (ParticleStore::kFrozen in their flags), and the
  // freeze and wake events so far.
  std::size_t frozen_count() const;
  std::int64_t freeze_events() const;
  std::int64_t wake_events() const;
  std::size_t memory_bytes() const;  // particles + neighbour list + history

  // ---- checkpoint (HDF5, root attribute kind = "checkpoint") ----
  // Write everything needed to continue bitwise identically: particles in array order, contact histories,
  // neighbour-list reference positions, wall poses and motions, source states and RNGs, counters.
  void write_checkpoint(const std::filesystem::path& file) const;
  // Restore into a Simulation built with the same settings, materials, walls and sources (the scene), e.g.
  // by the same code path. Throws core::InputError when the file does not match the scene.
  void read_checkpoint(const std::filesystem::path& file);

  struct Impl;  // internal (dem/src/engine.hpp)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace stockline::dem
