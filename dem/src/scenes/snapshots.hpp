#pragma once
// Particle snapshots for ParaView: <base>_NNN.h5 files and one <base>.xdmf temporal collection (open the
// .xdmf: one item, a time step per snapshot). Each snapshot file carries the provenance of the run (config,
// seed, version, units), the particles (position, velocity, speed, radius, mass, id and, in the charging
// scene, the circle that charged each particle) and the scene's walls as triangle meshes in their pose at
// that time (docs/hdf5-layout.md, "Particle snapshots").
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "stockline/core/store.hpp"
#include "stockline/dem/scenes/scene_common.hpp"
#include "stockline/dem/simulation.hpp"
#include "stockline/dem/walls.hpp"

namespace stockline::dem::scenes::detail {

// A wall shape as a triangle mesh in its body frame. Planes become squares of half-size `extent_m` about
// their point; frustums and disks are cut into `segments` facets over the azimuths [0, span_rad] about
// their axis (span_rad < 2 pi: only the part a sector model keeps).
TriangleMesh mesh_of(const WallShape& shape, double extent_m, double span_rad = 6.283185307179586,
                     int segments = 48);

class SnapshotSeries {
 public:
  SnapshotSeries() = default;
  // Snapshots under `base` (empty: disabled, every call is a no-op) with the cadence of `run` (its
  // snapshot_every_steps / snapshot_every_s; stage snapshots are written by the scene through write()).
  SnapshotSeries(std::filesystem::path base, const RunControl& run);
  bool enabled() const { return !base_.empty(); }
  // A time series is requested: the scenes' runs observe every step (see observe()).
  bool timed() const { return enabled() && (every_steps_ > 0 || every_s_ > 0); }

  // Meshes written at every snapshot. add_wall: a wall of the simulation (its pose from wall_pose(id), so a
  // moving wall moves); add_mesh: a body that is not a wall (e.g. the chute above a source-fed bed), posed by
  // `pose(sim)`. Names become HDF5 group names (spaces become underscores).
  void add_wall(WallId id, const WallSpec& spec, double extent_m, double span_rad = 6.283185307179586);
  void add_mesh(const std::string& name, TriangleMesh body, std::function<Pose(const Simulation&)> pose);
  // Particles with ids from `first_id` on were charged by circle `circle` (1-based), until the next call.
  void begin_circle(int circle, ParticleId first_id);

  // A stage snapshot of the current state, labelled (e.g. "circle_003"), when run.snapshots > 0; the
  // .xdmf is rewritten after each snapshot.
  void write(const Simulation& sim, const std::string& label);
  // Called after every step of a timed series: writes a snapshot when one is due (every N steps, or at
  // the first step at or after each multiple of T seconds of simulated time).
  void observe(const Simulation& sim);
  const std::vector<std::filesystem::path>& files() const { return files_; }

 private:
  void write_now(const Simulation& sim, const std::string& label);
  void write_xdmf() const;
  std::filesystem::path base_;
  bool stages_ = false;
  std::int64_t every_steps_ = 0;
  double every_s_ = 0.0;
  double next_s_ = 0.0;
  int timed_count_ = 0;
  struct Body {
    std::string name;
    TriangleMesh mesh;
    std::function<Pose(const Simulation&)> pose;
  };
  std::vector<Body> bodies_;
  std::vector<ParticleId> circle_first_;  // circle k + 1 charged ids [circle_first_[k], circle_first_[k+1])
  struct Entry {
    std::string file;
    double time;
    std::size_t n;
    std::string label;
    std::vector<std::pair<std::size_t, std::size_t>> mesh_sizes;  // vertices, triangles per body
  };
  std::vector<Entry> entries_;
  std::vector<std::filesystem::path> files_;
};

// sim.run(until_s, interval_s, callback, max_wall_s) that also lets a timed snapshot series observe every
// step. The callback is called at the same steps as in sim.run (the run is the same, step for step, with
// or without snapshots); without a timed series this is sim.run itself.
RunSummary run_observed(Simulation& sim, double until_s, double interval_s,
                        const std::function<bool(const Simulation&)>& callback, double max_wall_s,
                        SnapshotSeries* snaps);

}  // namespace stockline::dem::scenes::detail
