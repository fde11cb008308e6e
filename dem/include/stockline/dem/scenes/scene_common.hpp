#pragma once
// Pieces shared by the DEM scenes: run status, the `[run]` table (time step, settling, limits, snapshots).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"
#include "stockline/core/store.hpp"
#include "stockline/dem/simulation.hpp"

namespace stockline::dem::scenes {

// The outcome of a scene run is the engine's dem::RunStatus (a failed physical run is a status, never an
// exception), kUnmeasurable when the scene's measurement is not valid.
using dem::RunStatus;
using dem::to_string;

// `[run]` table of every scene config.
struct RunControl {
  double dt_fraction = 0.2;    // dt = dt_fraction * min(Rayleigh time, Hertz time at v_max), 1
  double dt_s = 0.0;           // dt_s: explicit step (0: automatic), s
  bool force_dt = false;       // force_dt: accept a dt above the stable bound
  double v_max_m_per_s = 3.0;  // v_max_m_per_s: impact speed for the Hertz collision time, m/s
  double settle_ke_per_mass =
      1e-5;                        // settle_ke_J_per_kg: "settled" when translational KE / mass < this, J/kg
  double settle_check_s = 0.01;    // settle_check_s: interval between settling checks, s
  double min_settle_s = 0.05;      // min_settle_s: settle at least this long after insertion ends, s
  double max_time_s = 60.0;        // max_time_s: simulated-time limit of the scene (status kTimeout), s
  double max_wall_s = 0.0;         // max_wall_s: wall-clock limit (0: none), s
  double max_overlap_ratio = 0.3;  // max_overlap_ratio: health limit, overlap / smaller radius (Diverged), 1
  int snapshots = 0;               // snapshots: particle snapshots for ParaView (0: none; else at the end
                                   // of each stage), written as XDMF + HDF5 beside the result
  std::int64_t snapshot_every_steps = 0;  // snapshot_every_steps: also a snapshot every N steps (0: none)
  double snapshot_every_s = 0.0;  // snapshot_every_s: also a snapshot every T s of simulated time (0: none)
  // [run.active_set]: the engine's active set (SimulationSettings::active_set, docs/dem-engine.md), off
  // unless enabled; the keys are in mm/s, s, 1 and steps.
  bool active_set = false;                   // active_set.enabled
  double active_rest_speed_m_per_s = 0.005;  // active_set.rest_speed_mm_per_s
  double active_rest_time_s = 0.02;          // active_set.rest_time_s
  double active_wake_speed_m_per_s = 0.05;   // active_set.wake_speed_mm_per_s
  double active_wake_force_ratio = 50.0;     // active_set.wake_force_ratio
  int active_every_steps = 20;               // active_set.every_steps
  double active_wake_depth_m = 0.0;          // active_set.wake_depth_mm (0: no depth limit)
  double active_wake_overlap_ratio = 0.1;    // active_set.wake_overlap_ratio
  // Any snapshot requested (stage snapshots or a time series).
  bool wants_snapshots() const { return snapshots > 0 || snapshot_every_steps > 0 || snapshot_every_s > 0; }
  double max_particles = 2e6;  // max_particles: refuse a config whose estimated particle count is above
  double max_steps = 2e9;      // max_steps: refuse a config whose estimated step count is above
};

// Refuse (Section::fail at run.max_particles / run.max_steps) a scene whose estimated size cannot finish:
// particles = mass_kg / the material's mean particle mass; steps = simulated_time_s / dt, dt being run.dt_s
// or dt_fraction times the Rayleigh time of the smallest particle (an upper bound of the engine's step, so
// the step count is a lower bound). Skipped when force_limits() is set (`stockline simulate --force`).
struct MaterialConfig;
void check_run_size(core::Section& root, const RunControl& run, const MaterialConfig& material,
                    double mass_kg, double simulated_time_s, const std::string& mass_from);
void set_force_limits(bool force);
bool force_limits();

// The inserted size classes against the configured distribution, by number: per class the configured
// fraction p, the inserted fraction f of the N particles, and the tolerance 3 sqrt(p (1 - p) / N) + 1 / N
// (three standard deviations of a multinomial draw, plus one particle). Written to every scene result
// (/insertion); `within` is false when a class is outside its tolerance.
struct InsertionCheck {
  std::vector<double> radius_m, configured, inserted, tolerance;
  std::int64_t particles = 0;
  bool within = true;
};
InsertionCheck insertion_check(const std::vector<double>& radii_m, const std::vector<double>& mass_fractions,
                               const std::vector<std::int64_t>& counts);
void write_insertion_check(core::H5Writer& w, const InsertionCheck& c);

// Resumable runs: a charging run checkpoints after every circle into `dir` (atomically, H5Writer), tagged
// with `key` (the config text, seed, program version and thread count: whatever changes the result). A
// later run with the same dir and key continues from the last checkpoint and ends with the same result bit
// for bit; with another key the folder is removed and the run starts fresh (said on stderr). Set by
// `stockline simulate` to <out>.resume; empty (the default): no checkpoints. One scene at a time.
void set_resume(const std::filesystem::path& dir, const std::string& key);
const std::filesystem::path& resume_dir();
const std::string& resume_key();

RunControl parse_run_control(core::Section& run);  // reads `[run]` and calls finish()

// Where the scenes write particle snapshots (run.snapshots > 0): <base>_NNN.h5 and <base>.xdmf. Set by the
// CLI next to the result file; empty (the default): no snapshots. Not thread-safe; one scene at a time.
void set_snapshot_base(const std::filesystem::path& base);
const std::filesystem::path& snapshot_base();
// Provenance written into every snapshot file (config, seed, version, units); set by the CLI with the
// result's own. Not thread-safe; one scene at a time.
void set_snapshot_provenance(const core::Provenance& p);

// Progress lines on stderr inside a scene's stages (pouring, settling), about every 10 s of wall time:
// simulated time against the stage's limit, particles, kinetic energy per unit mass against the settling
// threshold. Set by `stockline simulate` (label: the result's name); empty (the default, e.g. inside a
// calibration's parallel replicates): silent. Lines appear only while core::Progress is enabled (not
// --quiet). Not thread-safe; one scene at a time.
void set_progress_label(const std::string& label);

}  // namespace stockline::dem::scenes
