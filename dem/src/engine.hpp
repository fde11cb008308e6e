#pragma once
// Internal: the state behind Simulation, shared by the engine's rooms (docs/dem-engine.md, "Source files"):
//   simulation.cpp     the facade: set-up, run loop, accessors;
//   neighbour_list.cpp cell grid, Verlet half list, re-sort, contact history carried across rebuilds;
//   force_kernel.cpp   the force pass (batched contact law, wall contacts, scatter, kick) and its thread
//                      partition (the only file with special compile flags);
//   wall_runtime.cpp   wall set-up, poses and motions;
//   periodic.cpp       the periodic sector: image pairs and wrapping;
//   placement.cpp      overlap-free placement, sources, fill_region;
//   integrator.cpp     the time step (velocity Verlet, kill plane, domain) and the health checks;
//   active_set.cpp     the active set: freezing particles at rest, waking them;
//   checkpoint.cpp     checkpoint and restart.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "stockline/dem/simulation.hpp"
#include "wall_geometry.hpp"

namespace stockline::dem::detail {

inline constexpr int kWallSlots = 4;  // wall contacts with history per particle

// Below this many particles the loops run on one thread (a parallel region costs more than it saves), so
// such a run gives the one-thread result at any thread count.
inline constexpr std::int64_t kParallelMin = 1024;

// Key of a particle pair by stable ids, oriented: the stored state is that of `a` relative to `b`.
struct PairKey {
  std::uint64_t a = 0, b = 0;
  friend bool operator<(const PairKey& x, const PairKey& y) { return x.a < y.a || (x.a == y.a && x.b < y.b); }
  friend bool operator==(const PairKey& x, const PairKey& y) = default;
};

// Contact history and per-law storage. An empty State (Hertz only) allocates nothing.
template <class Law>
struct LawData {
  using LawType = Law;
  using State = typename Law::State;
  std::vector<State> pair_state;        // parallel to the pair list
  std::vector<std::uint64_t> wall_key;  // particle index * kWallSlots + k; 0 = empty
  std::vector<State> wall_state;        // same layout
  using Carried = std::pair<PairKey, State>;
  std::vector<Carried>
      carried;  // pair history keyed by ids across rebuilds (in row order; read from a checkpoint: sorted)
  // Active set: the history of contacts between two frozen particles (not listed), kept until one wakes.
  std::vector<Carried> frozen_carried;
};

// One alternative per law of STOCKLINE_DEM_CONTACT_LAWS, in its order (alternative k is ContactModel k).
template <std::size_t... K>
auto law_variant_of(std::index_sequence<K...>)
    -> std::variant<LawData<typename LawOf<static_cast<ContactModel>(K)>::type>...>;
using LawVariant = decltype(law_variant_of(std::make_index_sequence<kContactModelCount>{}));

// The empty storage of a model's law.
template <std::size_t K = 0>
inline void emplace_law(LawVariant& v, ContactModel m) {
  if constexpr (K < kContactModelCount) {
    if (static_cast<std::size_t>(m) == K)
      v.template emplace<K>();
    else
      emplace_law<K + 1>(v, m);
  }
}

// Calls f(L) with the law data when its law keeps contact history; for the Hertz-only law (no history) the
// call compiles away. Inside f, std::decay_t<decltype(L)>::LawType and ::State name the law.
template <class F>
inline void with_history(LawVariant& v, F&& f) {
  std::visit(
      [&](auto& L) {
        if constexpr (!std::is_empty_v<typename std::decay_t<decltype(L)>::State>) f(L);
      },
      v);
}

// Angular periodicity about the z axis (SimulationSettings::periodic_sector_rad).
struct Periodic {
  bool on = false;
  double angle = 0.0;             // sector angle alpha, rad
  double cs[5] = {}, sn[5] = {};  // cos, sin of k alpha for k = -2..2 (index k + 2)
  void set(double a) {
    on = true;
    angle = a;
    for (int k = -2; k <= 2; ++k) {
      cs[k + 2] = std::cos(k * a);
      sn[k + 2] = std::sin(k * a);
    }
  }
  // Rotate v by k alpha about z (|k| <= 2 from the table; a larger k, which a contact pair cannot reach while
  // the sector is wider than the cut-off, is computed rather than read out of bounds).
  Vec3 rot(int k, const Vec3& v) const {
    const bool table = k >= -2 && k <= 2;
    const double c = table ? cs[k + 2] : std::cos(k * angle), s = table ? sn[k + 2] : std::sin(k * angle);
    return {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
  }
};

// A law's history in the frame rotated by k alpha (a periodic image).
template <class Law>
inline void rotate_state(typename Law::State& s, const Periodic& per, int k) {
  Law::rotate(s, [&](const Vec3& v) { return per.rot(k, v); });
}

struct WallRuntime {
  WallSpec spec;
  Pose base;           // pose when the motion was set
  double t_set = 0.0;  // time the motion was set, s
  bool enabled = true;
  // Derived at every force evaluation:
  Pose pose;
  Mat3 rot_t;                        // pose.rot transposed
  bool identity = true;              // pose is the identity (skip transforms)
  bool moving = false;               // wall moves now (energy input)
  Vec3 omega;                        // angular velocity vector, rad/s
  Vec3 axis_point;                   // current point on the rotation axis, m
  Vec3 velocity;                     // translation velocity, m/s
  std::shared_ptr<MeshAccel> accel;  // set for a mesh wall only
};

struct SourceRuntime {
  SourceSpec spec;
  SourceState state;
};

// ---- the rooms' state ----

// Linked cells of the last neighbour build (neighbour_list.cpp).
struct CellGrid {
  std::vector<std::uint32_t> cell_of, cell_start, cell_items;
  // The grid's axes, fastest first, as the world axes they are (0 x, 1 y, 2 z): the longest extent of the
  // particles' box is the slowest, so that the force pass's thread ranges, contiguous in cell order, cut
  // across it (neighbour_list.cpp). nx, ny, nz and the cell coordinates are along the grid's axes.
  std::array<int, 3> axis{0, 1, 2};
  int nx = 1, ny = 1, nz = 1;
  Vec3 lo;            // lower corner of cell (0,0,0), world axes, m
  double h = 1.0;     // cell edge, m
  double rmax = 0.0;  // largest radius at the last grid build, m
  // 1, or 2 with the active set: cell_start then counts the active particles' cells (0..nc-1) and after
  // them the frozen particles' (nc..2 nc-1), and cell_items lists them in that order.
  std::size_t groups = 1;
  bool finite = true;  // every position was finite at the last build (else the run has failed)
  // A world vector along the grid's axes.
  Vec3 to_grid(const Vec3& v) const {
    const double c[3] = {v.x, v.y, v.z};
    return {c[axis[0]], c[axis[1]], c[axis[2]]};
  }
};

// The Verlet half list (CSR by the smaller index), its transpose and what the rebuild keeps between calls
// (neighbour_list.cpp).
struct NeighbourList {
  std::vector<std::uint32_t> row_start, nbr, col_start, col_pair;
  std::vector<std::uint8_t> pair_active;
  // Periodic sector: per pair, the image of the second particle (its position rotated by k alpha) that the
  // first one touches (0: the particle itself). Empty when periodicity is off.
  std::vector<std::int8_t> pair_image;
  std::vector<Vec3> x_ref;  // positions at the last build
  bool valid = false;
  bool needs_rebuild = true;
  std::int64_t rebuild_count = 0;
  CellGrid grid;
  // Scratch kept between calls: the per-block partner buffers (their size is the room kept, not the
  // partners found), the particle index by stable id (for carrying the history).
  std::vector<std::vector<std::uint32_t>> found;
  std::vector<std::uint32_t> index_of_id;
  std::vector<double> soa;  // the search's positions x, y, z and radii, n each (AVX-512 builds)

  // Maps every stable id in `id` to its index. The map is only ever grown: entries of ids no longer present
  // fail the check against `id` in index_of.
  void map_ids(const std::vector<ParticleId>& id) {
    ParticleId max_id = 0;
    for (const ParticleId k : id) max_id = std::max(max_id, k);
    if (index_of_id.size() <= max_id) index_of_id.resize(max_id + 1, 0);
    for (std::size_t i = 0; i < id.size(); ++i) index_of_id[id[i]] = static_cast<std::uint32_t>(i);
  }
  // The index of stable id `k` after map_ids(id), or -1 when no particle has it.
  std::int64_t index_of(ParticleId k, const std::vector<ParticleId>& id) const {
    if (k >= index_of_id.size()) return -1;
    const std::uint32_t i = index_of_id[k];
    return i < id.size() && id[i] == k ? static_cast<std::int64_t>(i) : -1;
  }
};

// The force pass's partition of the particles over the threads (force_kernel.cpp): one contiguous range
// per thread (balanced by work), size threads + 1. Pairs whose second particle lies beyond the range of
// the thread that owns the row (cross pairs): the row's thread cannot add their j-side force to p.f
// without a race, so it writes it to a slot, and the owner of j adds its slots after the pair loop, in slot
// order. Every other pair adds its j-side force directly. xrow_start (n + 1): the first slot of each row;
// xcol_start (n + 1) / xcol_slot: for each particle, the slots where it is the second particle. One
// thread: no cross pairs and no slots.
struct ThreadPartition {
  std::vector<std::int64_t> ranges;
  std::vector<std::uint32_t> xrow_start, xcol_start, xcol_slot;
  std::vector<Vec3> pair_f, pair_tj;  // per cross slot: force on i and torque on j
  // Active set: the frozen tail [tail_from, n) (Impl::pass_end at the rebuild, for n = tail_size
  // particles) has empty rows and no walls; of it only the particles listed as some row's partner
  // (tail_touched, ascending) can receive a force. The others keep the force of their weight and no
  // torque, set once at the rebuild, and the force pass skips them. tail_from = -1: no tail.
  std::size_t tail_from = static_cast<std::size_t>(-1), tail_size = 0;
  std::vector<std::uint32_t> tail_touched;
  // Whether every particle has one material, found at the rebuild for uniform_size particles
  // (particles_mutable, which may change materials, resets uniform_size).
  bool uniform = false;
  std::size_t uniform_size = static_cast<std::size_t>(-1);
};

// What the last force evaluation found (force_kernel.cpp).
struct ForceStats {
  bool valid = false;  // p.f and p.t belong to the current state
  std::size_t contacts = 0, wall_contacts = 0;
  double max_overlap = 0.0;     // ratio, 1
  double elastic_energy = 0.0;  // J
};

// The energy check between health checks (integrator.cpp).
struct HealthState {
  bool input_since_check = true;  // particles inserted, walls moved or user changes since the last check
  double last_energy = 0.0;       // J
  bool have_last_energy = false;
};

// The active set (active_set.cpp; SimulationSettings::active_set). The frozen flag is ParticleStore::kFrozen;
// what else it keeps per particle follows the store's order (reorder()). Empty when off.
struct ActiveSet {
  bool on = false;
  std::vector<double> rest_s;  // per particle: time at rest so far, s
  std::size_t frozen = 0;      // particles frozen now
  double wake_force2 = 0.0;    // (wake force, N)^2 for the pass-2 test, set at each rebuild
  std::int64_t freezes = 0, wakes = 0;
  bool wake_pending = false;            // pass 2 marked particles to wake (wake_mark)
  std::vector<std::uint8_t> wake_mark;  // per particle, scratch of pass 2
  // The wake counter and removals at the last sort of the frozen history: while neither changed, every
  // pair set aside is still between two frozen particles and is not looked at again.
  std::int64_t wakes_at_sort = -1, removed_at_sort = -1;
  // The depth rule (wake_depth_m; active_set.cpp, prepare_depth): columns over the frozen particles'
  // footprint, their frozen top (a function of the frozen particles alone, which do not move: kept until
  // the next rebuild or change of the frozen set) and the top with the slow active particles added
  // (recomputed at each use).
  struct Columns {
    double xlo = 0.0, ylo = 0.0, edge = 1.0;
    int nx = 0, ny = 0;
    std::vector<double> frozen_top, top;
    bool valid = false;
    std::int64_t freezes = -1, wakes = -1, removed = -1;
  } columns;
  // One past the last particle that is not frozen, valid while the store holds `end_of_size` particles
  // (set at each rebuild, raised by a wake): after a re-sort the frozen particles come last, so the loops
  // over moving particles (drift, kill plane, periodic wrap) stop there.
  std::size_t end = 0, end_of_size = static_cast<std::size_t>(-1);
  // One past the last particle that is not frozen or has listed pairs (set at each rebuild): the force
  // pass's particle loop stops there (beyond: frozen particles with empty rows, no walls evaluated).
  std::size_t rows_end = 0;
};

// Small helpers shared by the rooms.
std::string fmt(double v);  // 4 significant digits
// CSR transpose of a list of particle indices: for each particle p < n, the positions k where second[k] == p,
// in increasing k (start: n + 1 offsets into items).
void transpose(const std::vector<std::uint32_t>& second, std::size_t n, std::vector<std::uint32_t>& start,
               std::vector<std::uint32_t>& items);

}  // namespace stockline::dem::detail

namespace stockline::dem {

struct Simulation::Impl {
  // set-up (simulation.cpp)
  SimulationSettings settings;
  std::vector<Material> materials;
  std::vector<Interaction> interactions;  // n x n
  PairTable table;
  bool initialised = false;
  TimeStepInfo ts;
  double dt = 0.0;
  double skin = 0.0;

  ParticleStore p;
  double time = 0.0;
  std::int64_t steps = 0;
  std::int64_t inserted = 0, removed = 0;

  std::vector<detail::WallRuntime> walls;
  std::vector<detail::SourceRuntime> sources;
  detail::LawVariant law;
  detail::Periodic periodic;

  detail::NeighbourList nl;
  detail::ThreadPartition part;
  detail::ForceStats last;
  detail::HealthState health;
  detail::ActiveSet active;
  RunSummary summary;

  // simulation.cpp
  void ensure_interactions();
  void init();
  // neighbour_list.cpp
  void reorder(const std::vector<std::uint32_t>& order);
  void snapshot_history();
  void build_grid(const std::vector<Vec3>& pos);
  void rebuild(bool from_ref);
  void compact_removed();
  void resort_by_cell();
  void search_pairs(const std::vector<Vec3>& pos);
  void carry_history();
  // force_kernel.cpp
  void partition_work();
  void set_frozen_tail();  // at a rebuild, after the partition
  bool all_one_material() const;
  void evaluate_forces(double dt_hist, bool kick);
  // periodic.cpp
  void wrap_periodic();
  void add_periodic_pairs(const std::vector<Vec3>& pos);
  // wall_runtime.cpp
  void update_walls(double t);
  void cover_radius(double r);  // mesh accelerators cover particles up to radius r
  // placement.cpp
  void insert_from_sources();
  std::size_t place(const Region& region, const SizeDistribution& sizes, MaterialId mat, std::size_t count,
                    std::mt19937_64& rng, const Vec3& vel, double jitter, double mass_limit,
                    double* mass_placed, std::vector<double>* pending, int attempts,
                    const std::vector<Vec3>* velocity_samples = nullptr,
                    std::vector<std::int64_t>* class_counts = nullptr);
  // InputError when source `index` cannot keep up with its rate (its region has no room).
  void check_source_keeps_up(std::size_t index) const;
  // active_set.cpp
  void update_active_set();        // every step with the active set on, before the rebuild check
  void apply_wakes();              // after the force pass, when pass 2 marked particles to wake
  void wake_overlapped();          // after the force pass, when an overlap exceeded the wake overlap ratio
  void sort_frozen_history();      // at a rebuild: history of frozen-frozen pairs aside, woken ones back
  void set_wake_force();           // at a rebuild: the pass-2 threshold from the heaviest particle
  bool prepare_depth();            // the depth rule's surface now (false without a depth limit)
  bool deep(std::size_t i) const;  // after prepare_depth: frozen particle i lies too deep to wake
  void wake(std::size_t i);        // frozen particle i moves from the next step on (the list is rebuilt)
  // Every listed pair at the current positions, f(i, j, xj, k): xj is j's position, or that of its periodic
  // image k that i touches. Cold paths (the overlap diagnostics and the overlap wake); nothing when the list
  // does not belong to the particles.
  template <class F>
  void for_each_listed_pair(F&& f) const {
    const std::size_t n = p.size();
    if (!nl.valid || nl.row_start.size() != n + 1) return;
    const bool img = periodic.on && nl.pair_image.size() == nl.nbr.size();
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t q = nl.row_start[i]; q < nl.row_start[i + 1]; ++q) {
        const std::uint32_t j = nl.nbr[q];
        if (j >= n) continue;
        const int k = img ? nl.pair_image[q] : 0;
        f(i, std::size_t{j}, k ? periodic.rot(k, p.x[j]) : p.x[j], k);
      }
  }
  // Loops over particles that may move run over [0, moving_end()): every particle from there on is frozen.
  std::size_t moving_end() const {
    return active.on && p.size() == active.end_of_size ? active.end : p.size();
  }
  // The force pass's per-particle loop (its wall contacts and its row) runs over [0, pass_end()).
  std::size_t pass_end() const {
    return active.on && p.size() == active.end_of_size ? std::max(active.end, active.rows_end) : p.size();
  }
  void set_moving_end();  // at a rebuild
  // The partition's frozen tail (ThreadPartition::tail_touched) belongs to the particles as they are now.
  bool frozen_tail_valid() const {
    return active.on && part.tail_from == pass_end() && part.tail_size == p.size();
  }
  // integrator.cpp
  bool do_step();
  double drift();  // first half kick and drift; returns the largest squared displacement since the build
  bool remove_lost();
  bool health_check();
  std::string describe_max_overlap() const;  // the worst contact now, in words
  void fail(RunStatus s, const std::string& msg);
  double potential_energy() const;
};

}  // namespace stockline::dem
