#pragma once
// Private helpers of the scenes: building a Simulation from a MaterialConfig and RunControl, settling,
// copying particle state into monitor arrays, particle snapshots for ParaView.
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "snapshots.hpp"
#include "stockline/dem/monitors/particle_view.hpp"
#include "stockline/dem/scenes/material.hpp"
#include "stockline/dem/scenes/scene_common.hpp"
#include "stockline/dem/scenes/trajectory.hpp"
#include "stockline/dem/simulation.hpp"

namespace stockline::dem::scenes::detail {

struct SceneMaterials {
  MaterialId particle = 0;  // the burden
  MaterialId wall = 1;      // walls with the particle-wall coefficients
};

SimulationSettings make_settings(const MaterialConfig& m, const RunControl& r, std::uint64_t seed);
SceneMaterials add_materials(Simulation& sim, const MaterialConfig& m);
SizeDistribution sizes_of(const MaterialConfig& m);

// Particle state copied into parallel arrays (monitors take spans).
struct Snapshot {
  std::vector<double> x, y, z, r, m, vx, vy, vz;
  std::vector<std::uint64_t> id;
  monitors::ParticleView view() const { return {x, y, z, r, m}; }
};
Snapshot snapshot(const Simulation& sim);

// Run until `until_s` or until the kinetic energy per unit mass is below the threshold (checked every
// settle_check_s, not before `not_before_s`). Returns the engine's summary of the last run() call.
// `snaps` (optional): a timed snapshot series observing every step (snapshots.hpp).
RunSummary settle(Simulation& sim, const RunControl& rc, double not_before_s, double until_s,
                  std::chrono::steady_clock::time_point wall_start, SnapshotSeries* snaps = nullptr);
// Run until every source is done (or until_s).
RunSummary run_sources(Simulation& sim, const RunControl& rc, double until_s,
                       std::chrono::steady_clock::time_point wall_start, SnapshotSeries* snaps = nullptr);

double seconds_since(std::chrono::steady_clock::time_point t0);

// A particle source at the chute tip releasing the stream with the closed-form exit velocity (feed.mode =
// source) towards `azimuth` (rad). box: an axis-aligned box (azimuth 0 only) of stream width (tangential) x
// thickness (radial, A = W / (rho_bulk v_c) / width, at least one largest particle); else a short vertical
// cylinder around the tip. tangential = false drops the tip's circumferential velocity omega rho_t.
// `stream` (optional): velocities recorded at the tip (radial, tangential, vertical; m/s) that the source
// samples instead of the closed-form velocity and its jitter.
SourceSpec tip_source(const ChuteExit& e, const FeedConfig& f, const MaterialConfig& m, MaterialId mat,
                      double azimuth, bool tangential, double mass_rate, double total_mass, double start_s,
                      bool box, const std::vector<Vec3>* stream = nullptr);
// The stream a trajectory test recorded (/stream/u_r, u_t, v_z of a kind = "trajectory" file), as
// (radial, tangential, vertical) velocities. Throws core::InputError naming the file and what is missing.
std::vector<Vec3> read_recorded_stream(const std::string& file);

// The checkpoints a previous resumable run of the same key finished, read from the index <dir>/resume.h5:
// its integer attribute `done_attr` (1 to `most`), or 0 when there is nothing to resume (no dir, no index).
// `kind` not empty: the index's kind attribute must be it as well. A folder of another key or kind, one with
// an unreadable or out-of-range index, or any with `snapshots` (a run with particle snapshots is not resumed)
// is removed and 0 returned, said on stderr.
int resumable_checkpoints(const std::filesystem::path& dir, const std::string& kind,
                          const std::string& done_attr, int most, bool snapshots);

}  // namespace stockline::dem::scenes::detail
