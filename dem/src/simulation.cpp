#include "stockline/dem/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>
#include <unordered_map>

#include "engine.hpp"
#include "stockline/core/errors.hpp"

namespace stockline::dem {

using detail::kWallSlots;
using detail::LawData;
using detail::PairKey;
using detail::WallHit;
using detail::WallRuntime;

namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

// Spatial hash of spheres for overlap-free placement.
class PlacementGrid {
 public:
  explicit PlacementGrid(double h) : h_(h) {}
  void add(const Vec3& x, double r) {
    const auto k = static_cast<int>(pos_.size());
    pos_.push_back(x);
    rad_.push_back(r);
    cells_[key(cell(x.x), cell(x.y), cell(x.z))].push_back(k);
  }
  bool overlaps(const Vec3& x, double r) const {
    const long cx = cell(x.x), cy = cell(x.y), cz = cell(x.z);
    for (long dz = -1; dz <= 1; ++dz)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          auto it = cells_.find(key(cx + dx, cy + dy, cz + dz));
          if (it == cells_.end()) continue;
          for (int k : it->second) {
            const double rr = r + rad_[k];
            if (norm2(pos_[k] - x) < rr * rr) return true;
          }
        }
    return false;
  }

 private:
  long cell(double v) const { return static_cast<long>(std::floor(v / h_)); }
  static std::int64_t key(long x, long y, long z) {
    return ((static_cast<std::int64_t>(x) & 0x1FFFFF) << 42) |
           ((static_cast<std::int64_t>(y) & 0x1FFFFF) << 21) | (static_cast<std::int64_t>(z) & 0x1FFFFF);
  }
  double h_;
  std::vector<Vec3> pos_;
  std::vector<double> rad_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

void region_bounds(const Region& region, Vec3& lo, Vec3& hi) {
  if (const auto* b = std::get_if<BoxRegion>(&region)) {
    lo = b->lo;
    hi = b->hi;
  } else {
    const auto& c = std::get<CylinderRegion>(region);
    lo = c.base - Vec3{c.radius, c.radius, 0.0};
    hi = c.base + Vec3{c.radius, c.radius, c.height};
  }
}

Vec3 sample_in_region(const Region& region, double r, std::mt19937_64& rng) {
  auto lerp = [&](double a, double b) {
    if (b - a <= 2.0 * r) return 0.5 * (a + b);
    return a + r + (b - a - 2.0 * r) * uniform01(rng);
  };
  if (const auto* b = std::get_if<BoxRegion>(&region)) {
    const double x = lerp(b->lo.x, b->hi.x);
    const double y = lerp(b->lo.y, b->hi.y);
    const double z = lerp(b->lo.z, b->hi.z);
    return {x, y, z};
  }
  const auto& c = std::get<CylinderRegion>(region);
  const double rr = std::max(0.0, c.radius - r);
  double u, v;
  do {
    u = 2.0 * uniform01(rng) - 1.0;
    v = 2.0 * uniform01(rng) - 1.0;
  } while (u * u + v * v > 1.0);
  const double z =
      c.height <= 2.0 * r ? c.base.z + 0.5 * c.height : c.base.z + r + (c.height - 2.0 * r) * uniform01(rng);
  return {c.base.x + rr * u, c.base.y + rr * v, z};
}

double draw_radius(const SizeDistribution& d, std::mt19937_64& rng) {
  const auto nf = d.number_fractions();
  const double u = uniform01(rng);
  double acc = 0.0;
  for (std::size_t k = 0; k < nf.size(); ++k) {
    acc += nf[k];
    if (u < acc) return d.radii_m[k];
  }
  return d.radii_m.back();
}

// Below this many particles the loops run on one thread (a parallel region costs more than it saves), so
// such a run gives the one-thread result at any thread count.
constexpr std::int64_t kParallelMin = 1024;
constexpr double kParticleWeight =
    0.25;  // partition weight of a particle's own work, in listed pairs (see rebuild)

// CSR transpose of a list of particle indices: for each particle p < n, the positions k where second[k] == p,
// in increasing k (start: n + 1 offsets into items).
void transpose(const std::vector<std::uint32_t>& second, std::size_t n, std::vector<std::uint32_t>& start,
               std::vector<std::uint32_t>& items) {
  start.assign(n + 1, 0);
  for (const std::uint32_t p : second) ++start[p + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  items.resize(second.size());
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < second.size(); ++k) items[fill[second[k]]++] = static_cast<std::uint32_t>(k);
}

inline std::uint64_t wall_key(std::uint32_t wall, std::uint64_t feature) {
  return (static_cast<std::uint64_t>(wall + 1) << 54) | (feature & ((1ull << 54) - 1));
}

}  // namespace

// ============================================================================================ Impl
void Simulation::Impl::ensure_interactions() {
  const std::size_t n = materials.size();
  if (interactions.size() == n * n) return;
  std::vector<Interaction> next(n * n);
  const std::size_t old = n - 1;
  for (std::size_t a = 0; a < old; ++a)
    for (std::size_t b = 0; b < old; ++b) next[a * n + b] = interactions[a * old + b];
  interactions.swap(next);
}

void Simulation::Impl::fail(RunStatus s, const std::string& msg) {
  if (summary.status != RunStatus::kOk) return;
  summary.status = s;
  summary.message = msg + " (t = " + fmt(time) + " s, step " + std::to_string(steps) + ")";
}

double Simulation::Impl::potential_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) e -= p.mass[i] * dot(settings.gravity, p.x[i]);
  return e;
}

void Simulation::Impl::init() {
  if (initialised) return;
  if (materials.empty()) throw core::InputError("simulation: no material defined");
  table = PairTable(materials, interactions, settings.law.damping, settings.law.limit_force);
  // Particle materials and radii present or to come.
  std::vector<MaterialId> pm;
  double r_min = settings.r_min_m;
  auto note = [&](MaterialId m, double r) {
    if (std::find(pm.begin(), pm.end(), m) == pm.end()) pm.push_back(m);
    if (settings.r_min_m <= 0.0) r_min = r_min > 0.0 ? std::min(r_min, r) : r;
  };
  for (std::size_t i = 0; i < p.size(); ++i) note(p.material[i], p.radius[i]);
  for (const auto& s : sources) note(s.spec.material, s.spec.sizes.min_radius());
  if (pm.empty()) pm.push_back(0);
  if (!(r_min > 0.0))
    throw core::InputError("simulation: no particles or sources to choose the time step from; set r_min_m");
  ts = compute_time_step(materials, pm, r_min, settings.v_max_m_per_s, settings.dt_fraction, settings.dt_s,
                         settings.force_dt);
  dt = ts.dt_s;
  skin = settings.skin_m > 0.0 ? settings.skin_m : 0.5 * r_min;
  if (settings.periodic_sector_rad) {
    const double a = *settings.periodic_sector_rad;
    if (!(a > 0.0 && a <= std::numbers::pi + 1e-12))
      throw core::InputError("simulation: periodic sector angle " + fmt(a * 180.0 / std::numbers::pi) +
                             " deg is outside (0, 180] deg");
    periodic.set(a);
  }
  switch (settings.model) {
    case ContactModel::kHertz:
      law.emplace<LawData<HertzLaw>>();
      break;
    case ContactModel::kHertzMindlin:
      law.emplace<LawData<HertzMindlinLaw>>();
      break;
    case ContactModel::kHertzMindlinEpsd:
      law.emplace<LawData<HertzMindlinEpsdLaw>>();
      break;
  }
  detail::with_history(law, [&](auto& L) {
    L.wall_key.assign(p.size() * kWallSlots, 0);
    L.wall_state.assign(p.size() * kWallSlots, {});
  });
  for (std::size_t k = 0; k < sources.size(); ++k) {
    auto& s = sources[k];
    s.state.rng.seed(splitmix64(settings.seed ^ splitmix64(k + 1)));
    s.state.next_attempt_s = s.spec.start_s;
  }
  initialised = true;
  needs_rebuild = true;
}

void Simulation::Impl::snapshot_history() {
  detail::with_history(law, [&](auto& L) {
    using LD = std::decay_t<decltype(L)>;
    using State = typename LD::State;
    using Law = typename LD::LawType;
    if (!list_valid) return;
    const std::size_t n = row_start.empty() ? 0 : row_start.size() - 1;
    // In blocks of rows, one per thread, joined in row order (the same list as one pass).
    const int T = static_cast<std::int64_t>(n) > kParallelMin ? omp_get_max_threads() : 1;
    std::vector<std::vector<typename LD::Carried>> part_c(static_cast<std::size_t>(T));
#pragma omp parallel for schedule(static, 1) num_threads(T)
    for (int t = 0; t < T; ++t) {
      auto& out = part_c[static_cast<std::size_t>(t)];
      for (std::size_t i = n * static_cast<std::size_t>(t) / T; i < n * static_cast<std::size_t>(t + 1) / T;
           ++i)
        for (std::uint32_t q = row_start[i]; q < row_start[i + 1]; ++q) {
          if (!pair_active[q]) continue;
          const std::uint64_t a = p.id[i], b = p.id[nbr[q]];
          State s = L.pair_state[q];
          if (a < b) {
            out.push_back({{a, b}, s});
          } else {
            // Canonical form: the smaller id relative to the other, in its own frame (periodic images:
            // the list holds i's view of j's image k, so the smaller id's view is rotated by -k).
            detail::negate<Law>(s);
            if (periodic.on && pair_image[q]) detail::rotate_state<Law>(s, periodic, -pair_image[q]);
            out.push_back({{b, a}, s});
          }
        }
    }
    for (auto& c : part_c) L.carried.insert(L.carried.end(), c.begin(), c.end());
  });
  list_valid = false;
}

void Simulation::Impl::reorder(const std::vector<std::uint32_t>& order) {
  if (list_valid) snapshot_history();
  const std::size_t n_old = p.size();
  p.permute(order);
  const auto nn = static_cast<std::int64_t>(order.size());
  if (x_ref.size() == n_old) {
    std::vector<Vec3>& b = x_ref_tmp;
    b.resize(order.size());
#pragma omp parallel for schedule(static) if (nn > kParallelMin)
    for (std::int64_t k = 0; k < nn; ++k)
      b[static_cast<std::size_t>(k)] = x_ref[order[static_cast<std::size_t>(k)]];
    x_ref.swap(b);
  }
  detail::with_history(law, [&](auto& L) {
    if (L.wall_key.size() != n_old * kWallSlots) return;
    auto& k2 = L.wall_key_tmp;
    auto& s2 = L.wall_state_tmp;
    k2.resize(order.size() * kWallSlots);
    s2.resize(order.size() * kWallSlots);
#pragma omp parallel for schedule(static) if (nn > kParallelMin)
    for (std::int64_t kk = 0; kk < nn; ++kk)
      for (int s = 0; s < kWallSlots; ++s) {
        const auto k = static_cast<std::size_t>(kk);
        k2[k * kWallSlots + s] = L.wall_key[order[k] * kWallSlots + s];
        s2[k * kWallSlots + s] = L.wall_state[order[k] * kWallSlots + s];
      }
    L.wall_key.swap(k2);
    L.wall_state.swap(s2);
  });
  needs_rebuild = true;
}

void Simulation::Impl::build_grid(const std::vector<Vec3>& pos) {
  const std::size_t n = p.size();
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  double rmax = 0.0;
  if (n) {
    lo = hi = pos[0];
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& x = pos[i];
      lo = {std::min(lo.x, x.x), std::min(lo.y, x.y), std::min(lo.z, x.z)};
      hi = {std::max(hi.x, x.x), std::max(hi.y, x.y), std::max(hi.z, x.z)};
      rmax = std::max(rmax, p.radius[i]);
    }
  }
  grid_rmax = rmax;
  // Cells of the largest cut-off (2 r_max + skin). Measured on the heap benchmark (coke radii 0.6-2.65 mm,
  // 20 000 particles, 30 000 steps): cells of half or a third of it, with the search pruned to the cells its
  // cut-off sphere touches, test fewer candidates but run 25 % slower overall (more cells to visit, worse
  // locality after the re-sort), so the coarse grid stays.
  double h = 2.0 * rmax + skin;
  if (!(h > 0.0)) h = 1.0;
  const Vec3 ext = hi - lo;
  const double max_cells = std::max<double>(8.0 * static_cast<double>(n), 64.0);
  auto count = [&](double hh) { return (ext.x / hh + 1.0) * (ext.y / hh + 1.0) * (ext.z / hh + 1.0); };
  while (count(h) > max_cells) h *= 1.25;
  grid_lo = lo;
  grid_h = h;
  nx = static_cast<int>(ext.x / h) + 1;
  ny = static_cast<int>(ext.y / h) + 1;
  nz = static_cast<int>(ext.z / h) + 1;
  const std::size_t nc = static_cast<std::size_t>(nx) * ny * nz;
  cell_of.resize(n);
  cell_start.assign(nc + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = std::min(nx - 1, static_cast<int>((pos[i].x - lo.x) / h));
    const int cy = std::min(ny - 1, static_cast<int>((pos[i].y - lo.y) / h));
    const int cz = std::min(nz - 1, static_cast<int>((pos[i].z - lo.z) / h));
    cell_of[i] = static_cast<std::uint32_t>((static_cast<std::size_t>(cz) * ny + cy) * nx + cx);
    ++cell_start[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < nc; ++c) cell_start[c + 1] += cell_start[c];
  cell_items.resize(n);
  std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_items[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
}

void Simulation::Impl::rebuild(bool from_ref) {
  if (list_valid) snapshot_history();
  // Removals (kill plane, escaped, user) are compacted here.
  bool any_removed = false;
  for (auto fl : p.flags) any_removed |= (fl & ParticleStore::kRemove) != 0;
  if (any_removed) {
    std::vector<std::uint32_t> keep;
    keep.reserve(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!(p.flags[i] & ParticleStore::kRemove)) keep.push_back(static_cast<std::uint32_t>(i));
    removed += static_cast<std::int64_t>(p.size() - keep.size());
    reorder(keep);
  }
  const std::size_t n = p.size();
  // Wall slots follow the particle count (new particles start without wall history).
  detail::with_history(law, [&](auto& L) {
    L.wall_key.resize(n * kWallSlots, 0);
    L.wall_state.resize(n * kWallSlots);
  });
  if (!from_ref) {
    build_grid(p.x);
    if (settings.resort_every > 0 && rebuild_count % settings.resort_every == 0 && n > 1) {
      std::vector<std::uint32_t> order(cell_items.begin(), cell_items.end());
      bool identity = true;
      for (std::size_t k = 0; k < n && identity; ++k) identity = order[k] == k;
      if (!identity) {
        reorder(order);
        // The grid of the re-sorted particles: the same cells, each now holding a run of indices.
        std::vector<std::uint32_t> c2(n);
        for (std::size_t k = 0; k < n; ++k) c2[k] = cell_of[order[k]];
        cell_of.swap(c2);
        for (std::size_t k = 0; k < n; ++k) cell_items[k] = static_cast<std::uint32_t>(k);
      }
    }
    x_ref = p.x;
    ++rebuild_count;
    summary.rebuilds = rebuild_count;
  } else {
    build_grid(x_ref);
  }
  const std::vector<Vec3>& pos = from_ref ? x_ref : p.x;
  // Half list: j > i within r_i + r_j + skin, rows sorted by j. One pass: each thread fills its own buffer
  // for a fixed block of rows, and the blocks are joined in order (the list does not depend on the threads).
  row_start.assign(n + 1, 0);
  const auto ni = static_cast<std::int64_t>(n);
  const double h = grid_h;
  const Vec3 glo = grid_lo;
  // Right after a re-sort each cell holds a contiguous, increasing run of indices: the partners j > i in a
  // row of cells are then one index range, tested without a branch on the outcome (about one candidate in
  // ten is kept), and visiting the rows in increasing order gives a sorted row. Otherwise (between re-sorts,
  // or from a checkpoint's reference positions) each cell's items are tested one by one and the row sorted.
  bool contiguous = true;
  for (std::size_t k = 0; k < n && contiguous; ++k) contiguous = cell_items[k] == k;
  auto visit_row = [&](std::size_t i, std::vector<std::uint32_t>& out) {
    const Vec3 xi = pos[i];
    const double ri = p.radius[i] + skin;
    const double cut = ri + grid_rmax;  // farthest centre a partner can have
    // Cell range of the cut-off sphere, then per cell the distance from xi to the cell box.
    const Vec3 a = xi - glo;
    const int x0 = std::max(0, static_cast<int>(std::floor((a.x - cut) / h)));
    const int x1 = std::min(nx - 1, static_cast<int>(std::floor((a.x + cut) / h)));
    const int y0 = std::max(0, static_cast<int>(std::floor((a.y - cut) / h)));
    const int y1 = std::min(ny - 1, static_cast<int>(std::floor((a.y + cut) / h)));
    const int z0 = std::max(0, static_cast<int>(std::floor((a.z - cut) / h)));
    const int z1 = std::min(nz - 1, static_cast<int>(std::floor((a.z + cut) / h)));
    const double cut2 = cut * cut;
    auto gap = [h](double c, int k) {
      const double lo = k * h, hi = lo + h;
      return c < lo ? lo - c : (c > hi ? c - hi : 0.0);
    };
    const auto first = static_cast<std::uint32_t>(i) + 1;
    const Vec3* __restrict xs = pos.data();
    const double* __restrict rs = p.radius.data();
    for (int z = z0; z <= z1; ++z) {
      const double gz = gap(a.z, z), gz2 = gz * gz;
      if (gz2 > cut2) continue;
      for (int y = y0; y <= y1; ++y) {
        const double gy = gap(a.y, y), gyz2 = gz2 + gy * gy;
        if (gyz2 > cut2) continue;
        const std::size_t row = (static_cast<std::size_t>(z) * ny + y) * nx;
        if (contiguous) {
          // The cells x0..x1 of this row are adjacent in the index order: one run.
          std::uint32_t k0 = cell_start[row + x0], k1 = cell_start[row + x1 + 1];
          for (int x = x0; x <= x1 && gyz2 + gap(a.x, x) * gap(a.x, x) > cut2; ++x)
            k0 = cell_start[row + x + 1];
          for (int x = x1; x >= x0 && gyz2 + gap(a.x, x) * gap(a.x, x) > cut2; --x) k1 = cell_start[row + x];
          k0 = std::max(k0, first);
          if (k0 >= k1) continue;
          std::size_t m = out.size();
          out.resize(m + (k1 - k0));
          std::uint32_t* __restrict o = out.data();
          for (std::uint32_t j = k0; j < k1; ++j) {
            const double rr = ri + rs[j];
            o[m] = j;
            m += norm2(xs[j] - xi) < rr * rr;
          }
          out.resize(m);
          continue;
        }
        for (int x = x0; x <= x1; ++x) {
          const double gx = gap(a.x, x);
          if (gyz2 + gx * gx > cut2) continue;
          const std::size_t cc = row + x;
          for (std::uint32_t k = cell_start[cc]; k < cell_start[cc + 1]; ++k) {
            const std::uint32_t j = cell_items[k];
            if (j < first) continue;
            const double rr = ri + rs[j];
            if (norm2(xs[j] - xi) < rr * rr) out.push_back(j);
          }
        }
      }
    }
  };
  // Blocks of rows, many per thread, taken dynamically: the cost of a row is its cell search, which the
  // force pass's partition does not weigh (a sparse falling column searches as many cells per particle as
  // the heap, for few pairs), so with one block per thread the thread holding the column waited for
  // nothing else. The blocks are joined in order, so the list does not depend on which thread took which.
  const int nthreads = ni > kParallelMin ? omp_get_max_threads() : 1;
  const int nblocks = nthreads > 1 ? 16 * nthreads : 1;
  std::vector<std::int64_t> bounds(static_cast<std::size_t>(nblocks) + 1);
  for (int t = 0; t <= nblocks; ++t) bounds[static_cast<std::size_t>(t)] = ni * t / nblocks;
  found.resize(static_cast<std::size_t>(nblocks));
  for (auto& f : found) f.clear();
  auto block = [&](int t) { return bounds[static_cast<std::size_t>(t)]; };
#pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads)
  for (int t = 0; t < nblocks; ++t) {
    auto& out = found[static_cast<std::size_t>(t)];
    out.reserve(static_cast<std::size_t>(block(t + 1) - block(t)) * 8);
    for (std::int64_t i = block(t); i < block(t + 1); ++i) {
      const std::size_t b = out.size();
      visit_row(static_cast<std::size_t>(i), out);
      if (!contiguous) std::sort(out.begin() + static_cast<std::ptrdiff_t>(b), out.end());
      row_start[i + 1] = static_cast<std::uint32_t>(out.size() - b);
    }
  }
  for (std::size_t i = 0; i < n; ++i) row_start[i + 1] += row_start[i];
  std::size_t np = row_start[n];
  nbr.resize(np);
#pragma omp parallel for schedule(static, 1) num_threads(nthreads)
  for (int t = 0; t < nblocks; ++t)
    std::copy(found[static_cast<std::size_t>(t)].begin(), found[static_cast<std::size_t>(t)].end(),
              nbr.begin() + row_start[block(t)]);
  if (periodic.on) {
    add_periodic_pairs(pos);
    np = row_start[n];
  }
  // Transpose: for each j, the pairs where it is the second particle, in pair order (only the periodic
  // wrap needs it).
  if (periodic.on) {
    transpose(nbr, n, col_start, col_pair);
  } else {
    col_start.clear();
    col_pair.clear();
  }
  pair_active.assign(np, 0);
  // Carry contact history over by stable ids.
  detail::with_history(law, [&](auto& L) {
    using LD = std::decay_t<decltype(L)>;
    using State = typename LD::State;
    using Law = typename LD::LawType;
    L.pair_state.assign(np, State{});
    if (!L.carried.empty()) {
      // Each carried contact looks up its two particles by id and its partner in the (short, sorted) row of
      // the first: one row search per contact instead of a search of all carried contacts per listed pair
      // (that was about a tenth of the step in the pour). Entries for ids no longer present fail the
      // check against p.id, so the map is only ever grown.
      std::uint64_t max_id = 0;
      for (std::size_t i = 0; i < n; ++i) max_id = std::max(max_id, p.id[i]);
      if (index_of_id.size() <= max_id) index_of_id.resize(max_id + 1, 0);
      for (std::size_t i = 0; i < n; ++i) index_of_id[p.id[i]] = static_cast<std::uint32_t>(i);
      auto index = [&](std::uint64_t id) -> std::int64_t {
        if (id >= index_of_id.size()) return -1;
        const std::uint32_t k = index_of_id[id];
        return k < n && p.id[k] == id ? static_cast<std::int64_t>(k) : -1;
      };
      const auto nk = static_cast<std::int64_t>(L.carried.size());
#pragma omp parallel for schedule(static) if (nk > kParallelMin)
      for (std::int64_t c = 0; c < nk; ++c) {
        const auto& [key, state] = L.carried[static_cast<std::size_t>(c)];
        const std::int64_t ia = index(key.a), ib = index(key.b);
        if (ia < 0 || ib < 0) continue;
        const auto i = static_cast<std::uint32_t>(std::min(ia, ib)),
                   j = static_cast<std::uint32_t>(std::max(ia, ib));
        const std::uint32_t* row0 = nbr.data() + row_start[i];
        const std::uint32_t* row1 = nbr.data() + row_start[i + 1];
        // Every listed image of the partner gets the history (rows are sorted by partner, then image).
        for (const std::uint32_t* it = std::lower_bound(row0, row1, j); it != row1 && *it == j; ++it) {
          const auto q = static_cast<std::size_t>(it - nbr.data());
          State st = state;
          if (p.id[i] > p.id[j]) {
            detail::negate<Law>(st);
            if (periodic.on && pair_image[q]) detail::rotate_state<Law>(st, periodic, pair_image[q]);
          }
          L.pair_state[q] = st;
          pair_active[q] = 1;
        }
      }
      L.carried.clear();
    }
  });
  // Work partition for the particle loops: one contiguous range per thread, with equal shares of work
  // rather than equal counts: in cell order a dense heap and a falling stream would otherwise land on
  // different threads. Contiguous ranges keep a particle's partners mostly on its
  // own core (interleaved chunks of 128 made 2 threads no faster than 1: measured).
  {
    const int T = ni > kParallelMin ? omp_get_max_threads() : 1;
    part.assign(static_cast<std::size_t>(T) + 1, ni);
    part[0] = 0;
    // The work of a particle in the force pass is its row (the partner's share is scattered by the row's
    // owner) and its wall contacts; a particle with wall history (in contact at the last step) counts one
    // listed pair more. On a heap the particles on the floor come first in cell order: left out, they
    // all fell to thread 0. The weights were set from the per-thread busy time on the settled heap, 2 threads
    // (docs/benchmarks-dem.md, session 5).
    const std::uint64_t* wkey = nullptr;
    detail::with_history(law, [&](auto& L) {
      if (L.wall_key.size() == n * kWallSlots) wkey = L.wall_key.data();
    });
    auto weight = [&](std::size_t i) {
      return kParticleWeight + (row_start[i + 1] - row_start[i]) +
             (wkey && wkey[i * kWallSlots] != 0 ? 1.0 : 0.0);
    };
    double total = 0.0;
    for (std::size_t i = 0; i < n; ++i) total += weight(i);
    double acc = 0.0;
    int t = 1;
    for (std::size_t i = 0; i < n && t < T; ++i) {
      acc += weight(i);
      while (t < T && acc >= total * t / T)
        part[static_cast<std::size_t>(t++)] = static_cast<std::int64_t>(i) + 1;
    }
  }
  // Cross pairs of that partition (rows sorted by j > i: those with j at or beyond the end of i's range),
  // numbered in pair order, and for each particle the slots where it is the second particle.
  {
    xrow_start.assign(n + 1, 0);
    std::vector<std::uint32_t> partner;  // second particle of each slot
    std::size_t t = 0;
    for (std::size_t i = 0; i < n; ++i) {
      while (static_cast<std::int64_t>(i) >= part[t + 1]) ++t;
      const auto hi = static_cast<std::uint32_t>(part[t + 1]);
      xrow_start[i] = static_cast<std::uint32_t>(partner.size());
      for (std::uint32_t q = row_start[i]; q < row_start[i + 1]; ++q)
        if (nbr[q] >= hi) partner.push_back(nbr[q]);
    }
    xrow_start[n] = static_cast<std::uint32_t>(partner.size());
    transpose(partner, n, xcol_start, xcol_slot);
    pair_f.resize(partner.size());
    pair_tj.resize(partner.size());
  }
  list_valid = true;
  needs_rebuild = false;
}

// Pairs across the periodic sides: particles within the largest cut-off of side 1 against the images
// (rotated by +alpha) of those within it of side 0. Merged into the rows of the half list, each row sorted
// by (partner, image), with pair_image holding the image of the partner.
void Simulation::Impl::add_periodic_pairs(const std::vector<Vec3>& pos) {
  const std::size_t n = p.size();
  const double ca = std::cos(periodic.angle), sa = std::sin(periodic.angle);
  const double cut = 2.0 * grid_rmax + skin;
  auto dist0 = [&](const Vec3& x) { return x.x >= 0.0 ? x.y : std::hypot(x.x, x.y); };
  auto dist1 = [&](const Vec3& x) {
    const double u = x.x * ca + x.y * sa;
    return u >= 0.0 ? x.x * sa - x.y * ca : std::hypot(x.x, x.y);
  };
  std::vector<std::uint32_t> band0, band1;
  for (std::size_t i = 0; i < n; ++i) {
    const bool in0 = dist0(pos[i]) < cut, in1 = dist1(pos[i]) < cut;
    if (in0 && in1) {
      const double r_need = cut / std::sin(std::min(periodic.angle, 0.5 * std::numbers::pi));
      fail(RunStatus::kDiverged, "periodic sector: particle id " + std::to_string(p.id[i]) +
                                     " at r = " + fmt(1e3 * std::hypot(pos[i].x, pos[i].y)) +
                                     " mm is within the cut-off (" + fmt(1e3 * cut) +
                                     " mm) of both sides; keep particles beyond r = " + fmt(1e3 * r_need) +
                                     " mm from the axis (an inner wall)");
      continue;
    }
    if (in0) band0.push_back(static_cast<std::uint32_t>(i));
    if (in1) band1.push_back(static_cast<std::uint32_t>(i));
  }
  struct Triple {
    std::uint32_t i, j;
    std::int8_t k;
  };
  std::vector<Triple> found;
  if (!band0.empty() && !band1.empty()) {
    // Images of band 0 sorted by a cell key of edge `cut`.
    auto cell = [cut](double v) { return static_cast<std::int64_t>(std::floor(v / cut)); };
    auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
      return ((x & 0x1FFFFF) << 42) | ((y & 0x1FFFFF) << 21) | (z & 0x1FFFFF);
    };
    std::vector<std::pair<std::int64_t, std::uint32_t>> img;
    img.reserve(band0.size());
    std::vector<Vec3> ipos(n);
    for (const std::uint32_t b : band0) {
      ipos[b] = periodic.rot(1, pos[b]);
      img.push_back({key(cell(ipos[b].x), cell(ipos[b].y), cell(ipos[b].z)), b});
    }
    std::sort(img.begin(), img.end());
    for (const std::uint32_t a : band1) {
      const Vec3 xa = pos[a];
      const std::int64_t cx = cell(xa.x), cy = cell(xa.y), cz = cell(xa.z);
      for (std::int64_t dz = -1; dz <= 1; ++dz)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dx = -1; dx <= 1; ++dx) {
            const std::int64_t k = key(cx + dx, cy + dy, cz + dz);
            auto it = std::lower_bound(img.begin(), img.end(), std::pair<std::int64_t, std::uint32_t>{k, 0});
            for (; it != img.end() && it->first == k; ++it) {
              const std::uint32_t b = it->second;
              const double rr = p.radius[a] + p.radius[b] + skin;
              if (a == b || norm2(xa - ipos[b]) >= rr * rr) continue;
              if (a < b)
                found.push_back({a, b, 1});
              else
                found.push_back({b, a, -1});
            }
          }
    }
    std::sort(found.begin(), found.end(), [](const Triple& u, const Triple& v) {
      return u.i < v.i || (u.i == v.i && (u.j < v.j || (u.j == v.j && u.k < v.k)));
    });
  }
  // Merge into the rows.
  std::vector<std::uint32_t> rs2(n + 1, 0), nb2;
  std::vector<std::int8_t> im2;
  nb2.reserve(nbr.size() + found.size());
  im2.reserve(nbr.size() + found.size());
  std::size_t f = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rs2[i] = static_cast<std::uint32_t>(nb2.size());
    std::uint32_t q = row_start[i];
    const std::uint32_t qe = row_start[i + 1];
    while (q < qe || (f < found.size() && found[f].i == i)) {
      const bool take_regular =
          q < qe && !(f < found.size() && found[f].i == i &&
                      (found[f].j < nbr[q] || (found[f].j == nbr[q] && found[f].k < 0)));
      if (take_regular) {
        nb2.push_back(nbr[q++]);
        im2.push_back(0);
      } else {
        nb2.push_back(found[f].j);
        im2.push_back(found[f].k);
        ++f;
      }
    }
  }
  rs2[n] = static_cast<std::uint32_t>(nb2.size());
  row_start.swap(rs2);
  nbr.swap(nb2);
  pair_image.swap(im2);
}

// Particles that left the sector re-enter through the other side: position, velocity and spin rotated by
// +-alpha, their wall and pair histories rotated with them and the pair images updated, so the contacts
// continue unchanged until the rebuild of this step sees the new geometry.
void Simulation::Impl::wrap_periodic() {
  const std::size_t n = p.size();
  const double a = periodic.angle, ca = std::cos(a), sa = std::sin(a);
  bool any = false;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x = p.x[i];
    if (x.y >= 0.0 && x.x * sa - x.y * ca > 0.0) continue;  // inside the wedge
    if (!any) wrapped.assign(n, 0);
    any = true;
    double th = std::atan2(x.y, x.x);
    if (th < 0.0) th += 2.0 * std::numbers::pi;
    const int k = (th - a < 2.0 * std::numbers::pi - th) ? -1 : 1;
    wrapped[i] = static_cast<std::int8_t>(k);
    p.x[i] = periodic.rot(k, x);
    p.v[i] = periodic.rot(k, p.v[i]);
    p.w[i] = periodic.rot(k, p.w[i]);
    if (x_ref.size() == n) x_ref[i] = periodic.rot(k, x_ref[i]);
  }
  if (!any) return;
  const bool list_ok = list_valid && row_start.size() == n + 1;
  detail::with_history(law, [&](auto& L) {
    using Law = typename std::decay_t<decltype(L)>::LawType;
    for (std::size_t i = 0; i < n; ++i) {
      const int k = wrapped[i];
      if (!k) continue;
      if (L.wall_key.size() == n * kWallSlots)
        for (int sl = 0; sl < kWallSlots; ++sl)
          if (L.wall_key[i * kWallSlots + sl])
            detail::rotate_state<Law>(L.wall_state[i * kWallSlots + sl], periodic, k);
      if (list_ok)
        for (std::uint32_t q = row_start[i]; q < row_start[i + 1]; ++q)
          if (pair_active[q]) detail::rotate_state<Law>(L.pair_state[q], periodic, k);
    }
  });
  if (list_ok)
    for (std::size_t i = 0; i < n; ++i) {
      const int k = wrapped[i];
      if (!k) continue;
      for (std::uint32_t q = row_start[i]; q < row_start[i + 1]; ++q)
        pair_image[q] = static_cast<std::int8_t>(pair_image[q] + k);
      for (std::uint32_t c = col_start[i]; c < col_start[i + 1]; ++c)
        pair_image[col_pair[c]] = static_cast<std::int8_t>(pair_image[col_pair[c]] - k);
    }
  needs_rebuild = true;
}

void Simulation::Impl::update_walls(double t) {
  for (auto& w : walls) {
    const Motion& m = w.spec.motion;
    const double tau = std::max(0.0, t - std::max(w.t_set, m.start_s));
    w.moving = false;
    w.omega = {};
    w.velocity = {};
    w.axis_point = m.point;
    switch (m.kind) {
      case Motion::Kind::kFixed:
        w.pose = w.base;
        break;
      case Motion::Kind::kRotation: {
        const Mat3 r = Mat3::rotation(m.axis, m.omega_rad_per_s * tau);
        w.pose.rot = r * w.base.rot;
        w.pose.shift = r * (w.base.shift - m.point) + m.point;
        if (t >= m.start_s) {
          w.omega = m.axis * m.omega_rad_per_s;
          w.moving = m.omega_rad_per_s != 0.0;
        }
        break;
      }
      case Motion::Kind::kTranslation:
        w.pose.rot = w.base.rot;
        w.pose.shift = w.base.shift + m.velocity * tau;
        if (t >= m.start_s) {
          w.velocity = m.velocity;
          w.moving = norm2(m.velocity) > 0.0;
        }
        break;
    }
    w.rot_t = w.pose.rot.transposed();
    w.identity = w.pose.rot.m[0][0] == 1.0 && w.pose.rot.m[1][1] == 1.0 && w.pose.rot.m[2][2] == 1.0 &&
                 w.pose.rot.m[0][1] == 0.0 && w.pose.rot.m[0][2] == 0.0 && w.pose.rot.m[1][0] == 0.0 &&
                 w.pose.rot.m[1][2] == 0.0 && w.pose.rot.m[2][0] == 0.0 && w.pose.rot.m[2][1] == 0.0 &&
                 w.pose.shift == Vec3{};
    if (w.enabled && w.moving) input_since_check = true;
  }
}

namespace {

// Particle-particle contacts of a thread's rows, collected so that the law runs over many contacts in one
// vectorisable loop (structure of arrays), then scattered in collection order. A particle's force is summed
// in the order of the flushes of this batch and of the wall batch below, which the batch size fixes: the sums
// do not depend on timing (but a different kBatch changes them at round-off). Measured on the settled 20
// 000-particle heap (docs/benchmarks-dem.md): the per-contact law is a chain of square roots and divisions,
// which one contact at a time leaves mostly idle.
constexpr int kBatch = 64;

// What the pair and the wall batches share: the kinematics and parameters a lane feeds the law, its history
// (read and written in place) and the results both scatter.
struct alignas(64) BatchLanes {
  int m = 0;
  alignas(64) double vx[kBatch], vy[kBatch], vz[kBatch];
  alignas(64) double wix[kBatch], wiy[kBatch], wiz[kBatch], wjx[kBatch], wjy[kBatch], wjz[kBatch];
  alignas(64) double y_star[kBatch], g_star[kBatch], damp_c[kBatch], mu_s[kBatch], mu_r[kBatch],
      eta_r[kBatch];
  alignas(64) double sx[kBatch], sy[kBatch], sz[kBatch], mx[kBatch], my[kBatch], mz[kBatch];
  alignas(64) double fx[kBatch], fy[kBatch], fz[kBatch], tix[kBatch], tiy[kBatch], tiz[kBatch], e_el[kBatch];

  // Filling a lane (collection) and reading its history back (scatter).
  void put_kinematics(int c, const Vec3& v_rel, const Vec3& w_i, const Vec3& w_j) {
    vx[c] = v_rel.x, vy[c] = v_rel.y, vz[c] = v_rel.z;
    wix[c] = w_i.x, wiy[c] = w_i.y, wiz[c] = w_i.z;
    wjx[c] = w_j.x, wjy[c] = w_j.y, wjz[c] = w_j.z;
  }
  void put_params(int c, const PairParams& pp) {
    y_star[c] = pp.y_star, g_star[c] = pp.g_star, damp_c[c] = pp.damp_c;
    mu_s[c] = pp.mu_s, mu_r[c] = pp.mu_r, eta_r[c] = pp.eta_r;
  }
  template <class Law>
  void put_state(int c, const typename Law::State& st) {
    if constexpr (Law::kTangential) sx[c] = st.tan.spring.x, sy[c] = st.tan.spring.y, sz[c] = st.tan.spring.z;
    if constexpr (Law::kRolling)
      mx[c] = st.roll.spring_torque.x, my[c] = st.roll.spring_torque.y, mz[c] = st.roll.spring_torque.z;
  }
  template <class Law>
  void get_state(int c, typename Law::State& st) const {
    if constexpr (Law::kTangential) st.tan.spring = {sx[c], sy[c], sz[c]};
    if constexpr (Law::kRolling) st.roll.spring_torque = {mx[c], my[c], mz[c]};
  }
};

// One lane through the law (inside the vectorised loops below): the shared inputs are read from the lane,
// the geometry (n, overlap, effective radius and mass, arms, rolling inertia) is already in `in`.
template <class Law>
[[gnu::always_inline]] inline void evaluate_lane(BatchLanes& b, int k, ContactInput& in,
                                                 const LawConstants& lc, double dt, ContactOutput& out) {
  in.v_rel = {b.vx[k], b.vy[k], b.vz[k]};
  in.w_i = {b.wix[k], b.wiy[k], b.wiz[k]};
  in.w_j = {b.wjx[k], b.wjy[k], b.wjz[k]};
  PairParams pp;
  pp.y_star = b.y_star[k];
  pp.g_star = b.g_star[k];
  pp.damp_c = b.damp_c[k];
  pp.mu_s = b.mu_s[k];
  pp.mu_r = b.mu_r[k];
  pp.eta_r = b.eta_r[k];
  typename Law::State st{};
  b.get_state<Law>(k, st);
  Law::evaluate(pp, lc, in, dt, st, out);
  b.fx[k] = out.force.x, b.fy[k] = out.force.y, b.fz[k] = out.force.z;
  b.tix[k] = out.torque_i.x, b.tiy[k] = out.torque_i.y, b.tiz[k] = out.torque_i.z;
  b.e_el[k] = out.elastic_energy;
  b.put_state<Law>(k, st);
}

struct alignas(64) ContactBatch : BatchLanes {
  // where each contact goes
  std::uint32_t q[kBatch], i[kBatch], j[kBatch], slot[kBatch];
  std::int8_t img[kBatch];
  bool local[kBatch];
  // geometry (j's image already rotated in)
  alignas(64) double dx[kBatch], dy[kBatch], dz[kBatch], dist2[kBatch];
  alignas(64) double ri[kBatch], rj[kBatch], mi[kBatch], mj[kBatch];
  // results for j only
  alignas(64) double tjx[kBatch], tjy[kBatch], tjz[kBatch], ratio[kBatch];
};

// Wall contacts of a thread's particles, batched the same way (a heap on a floor has a wall contact for a
// large share of its particles: evaluated one at a time they were about a quarter of the step, measured on
// the settled 20 000-particle heap, docs/benchmarks-dem.md). The history slot each contact's new state goes
// to is fixed when it is collected.
struct alignas(64) WallBatch : BatchLanes {
  std::uint32_t i[kBatch];
  std::int32_t slot[kBatch];  // index into the wall-history arrays, -1: not kept (all slots taken)
  alignas(64) double nx[kBatch], ny[kBatch], nz[kBatch], overlap[kBatch], ri[kBatch], mi[kBatch];
};

template <class Law>
[[gnu::noinline]] void evaluate_wall_batch(WallBatch& b, const LawConstants& lc, double dt) {
  const int m = b.m;
#pragma omp simd
  for (int k = 0; k < m; ++k) {
    ContactInput in;
    const double ri = b.ri[k], mi = b.mi[k];
    in.n = Vec3{b.nx[k], b.ny[k], b.nz[k]};
    in.overlap = b.overlap[k];
    in.r_eff = ri;
    in.m_eff = mi;
    in.arm_i = ri - in.overlap;
    in.arm_j = 0.0;
    if constexpr (Law::kRolling) in.inertia_r = 1.4 * mi * ri * ri;
    ContactOutput out;
    evaluate_lane<Law>(b, k, in, lc, dt, out);
  }
}

// The law over a batch: the same arithmetic as one contact at a time (Law::evaluate, branch-free), lane by
// lane. Kept out of line: inlined into the force kernel, GCC 12 no longer vectorises the loop.
template <class Law>
[[gnu::noinline]] void evaluate_batch(ContactBatch& b, const LawConstants& lc, double dt) {
  const int m = b.m;
#pragma omp simd
  for (int k = 0; k < m; ++k) {
    const double dist = std::sqrt(b.dist2[k]);
    const bool apart = dist > 0.0;
    const double inv = 1.0 / std::max(dist, kTiny);
    ContactInput in;
    // Coincident centres (d = 0) get a fixed direction, +z; otherwise the + 0.0 leaves n_z as it is.
    in.n = Vec3{b.dx[k] * inv, b.dy[k] * inv, b.dz[k] * inv + (apart ? 0.0 : 1.0)};
    const double ri = b.ri[k], rj = b.rj[k], mi = b.mi[k], mj = b.mj[k];
    const double rsum = ri + rj;
    in.overlap = rsum - dist;
    in.r_eff = ri * rj / rsum;
    in.m_eff = mi * mj / (mi + mj);
    in.arm_i = ri - 0.5 * in.overlap;
    in.arm_j = rj - 0.5 * in.overlap;
    if constexpr (Law::kRolling) {
      const double a = 1.4 * mi * ri * ri, c = 1.4 * mj * rj * rj;
      in.inertia_r = a * c / (a + c);
    }
    ContactOutput out;
    evaluate_lane<Law>(b, k, in, lc, dt, out);
    b.tjx[k] = out.torque_j.x, b.tjy[k] = out.torque_j.y, b.tjz[k] = out.torque_j.z;
    b.ratio[k] = in.overlap / std::min(ri, rj);
  }
}

template <class Law, bool kPeriodic>
void force_kernel(Simulation::Impl& s, LawData<Law>& L, double dt_hist, bool kick) {
  using State = typename Law::State;
  constexpr bool kState = Law::kHasState;
  ParticleStore& p = s.p;
  const auto n = static_cast<std::int64_t>(p.size());
  const LawConstants lc = s.settings.law;
  const PairTable& table = s.table;
  std::size_t contacts = 0, wall_contacts = 0;
  double max_ratio = 0.0, e_el = 0.0;
  const Vec3* __restrict x = p.x.data();
  const Vec3* __restrict v = p.v.data();
  const Vec3* __restrict w = p.w.data();
  const double* __restrict rad = p.radius.data();
  const double* __restrict mass = p.mass.data();
  const MaterialId* __restrict mat = p.material.data();
  const std::uint32_t* __restrict rs = s.row_start.data();
  const std::uint32_t* __restrict nb = s.nbr.data();
  const std::uint32_t* __restrict xrs = s.xrow_start.data();
  std::uint8_t* __restrict act = s.pair_active.data();
  Vec3* __restrict pf = s.pair_f.data();
  Vec3* __restrict ptj = s.pair_tj.data();
  // p.f / p.t are rebuilt here: the first half kick of this step has already used them.
  Vec3* __restrict fo = p.f.data();
  Vec3* __restrict to = p.t.data();
  State* __restrict pst = nullptr;
  if constexpr (kState) pst = L.pair_state.data();
  const std::int8_t* __restrict img = kPeriodic ? s.pair_image.data() : nullptr;
  const detail::Periodic per = s.periodic;
  const auto nwalls = s.walls.size();
  const WallRuntime* walls = s.walls.data();
  std::uint64_t* wkey = nullptr;
  State* wst = nullptr;
  if constexpr (kState) {
    wkey = L.wall_key.data();
    wst = L.wall_state.data();
  }

  const int team = static_cast<int>(s.part.size()) - 1 > 0 ? static_cast<int>(s.part.size()) - 1 : 1;
  const bool part_fits = static_cast<int>(s.part.size()) == team + 1 && s.part.back() == n &&
                         s.xrow_start.size() == static_cast<std::size_t>(n) + 1;
  // Set when the runtime gave the region fewer threads than the partition has ranges: one thread then does
  // every particle, with no cross pairs (and the gather below is skipped).
  bool serial = false;

  // Pass 1, per particle of this thread's range in order: its wall contacts, then its row of pairs. The
  // i-side sums stay in registers; the j-side force goes straight to p.f[j] when j is in this range (it is
  // summed there in row order, so the result does not depend on timing), else to the pair's cross slot.
#pragma omp parallel num_threads(team) reduction(+ : contacts, wall_contacts, e_el) reduction(max : max_ratio) if (n > kParallelMin)
  {
    const int nt = omp_get_num_threads(), tid = omp_get_thread_num();
    std::int64_t i_lo = 0, i_hi = 0;
    if (part_fits && nt == team) {
      i_lo = s.part[static_cast<std::size_t>(tid)];
      i_hi = s.part[static_cast<std::size_t>(tid) + 1];
    } else if (tid == 0) {
      i_lo = 0, i_hi = n;
      serial = true;
    }
    const auto hi = static_cast<std::uint32_t>(i_hi);
    for (std::int64_t i = i_lo; i < i_hi; ++i) fo[i] = Vec3{}, to[i] = Vec3{};
    // Per-thread scratch, outside the particle loop: value-initialising these arrays once per particle and
    // step cost more than the wall contacts themselves (profiled: ~50 % of the step in a falling column).
    std::uint64_t old_key[kWallSlots];
    State old_state[kWallSlots];
    WallHit hits[detail::kMaxHitsPerWall];
    (void)old_key;
    (void)old_state;
    ContactBatch B;
    WallBatch W;
    // The wall contacts likewise: force and torque to p.f[i], the new history to the slot chosen at
    // collection. The particle whose wall contacts are being collected: its old history is read in place, and
    // copied out only when a flush in the middle of its contacts is about to write its new slots over it.
    int old_n = 0;
    const State* old_src = nullptr;
    auto flush_walls = [&]() {
      if constexpr (kState) {
        if (old_n > 0 && old_src != old_state) {
          std::copy(old_src, old_src + old_n, old_state);
          old_src = old_state;
        }
      }
      evaluate_wall_batch<Law>(W, lc, dt_hist);
      for (int c = 0; c < W.m; ++c) {
        const std::uint32_t ii = W.i[c];
        fo[ii] += Vec3{W.fx[c], W.fy[c], W.fz[c]};
        to[ii] += Vec3{W.tix[c], W.tiy[c], W.tiz[c]};
        e_el += W.e_el[c];
        if constexpr (kState) {
          if (W.slot[c] >= 0) W.get_state<Law>(c, wst[W.slot[c]]);
        }
      }
      wall_contacts += static_cast<std::size_t>(W.m);
      W.m = 0;
    };
    // Evaluate the collected contacts and scatter them in collection order: i's share to p.f[i], j's share to
    // p.f[j] when j is in this range, else to the pair's cross slot.
    auto flush = [&]() {
      evaluate_batch<Law>(B, lc, dt_hist);
      for (int c = 0; c < B.m; ++c) {
        const std::uint32_t ii = B.i[c], jj = B.j[c];
        const Vec3 f{B.fx[c], B.fy[c], B.fz[c]};
        fo[ii] += f;
        to[ii] += Vec3{B.tix[c], B.tiy[c], B.tiz[c]};
        // j (or its image, which got -force and torque_j) receives them rotated back to the particle.
        Vec3 fj = f, tj{B.tjx[c], B.tjy[c], B.tjz[c]};
        if constexpr (kPeriodic) {
          if (const int k = B.img[c]) {
            fj = per.rot(-k, fj);
            tj = per.rot(-k, tj);
          }
        }
        if (B.local[c]) {
          fo[jj] -= fj;
          to[jj] += tj;
        } else {
          pf[B.slot[c]] = fj;
          ptj[B.slot[c]] = tj;
        }
        if constexpr (kState) B.get_state<Law>(c, pst[B.q[c]]);
        e_el += B.e_el[c];
        max_ratio = std::max(max_ratio, B.ratio[c]);
      }
      contacts += static_cast<std::size_t>(B.m);
      B.m = 0;
    };
    for (std::int64_t i = i_lo; i < i_hi; ++i) {
      const Vec3 xi = x[i], vi = v[i], wi = w[i];
      const double ri = rad[i], mi = mass[i];
      const MaterialId ma = mat[i];
      if (nwalls) {
        int nslots = 0;
        // Slots are packed from 0, so an empty first slot means no wall history to look up or clear. The old
        // keys are copied out, since the new ones are written as the contacts are collected.
        old_n = 0;
        if constexpr (kState) {
          old_src = wst + i * kWallSlots;
          if (wkey[i * kWallSlots] != 0)
            for (; old_n < kWallSlots && wkey[i * kWallSlots + old_n] != 0; ++old_n)
              old_key[old_n] = wkey[i * kWallSlots + old_n];
        }
        for (std::size_t wn = 0; wn < nwalls; ++wn) {
          const WallRuntime& wr = walls[wn];
          if (!wr.enabled) continue;
          const Vec3 xb = wr.identity ? xi : wr.rot_t * (xi - wr.pose.shift);
          int nh = 0;
          switch (wr.kind) {
            case WallRuntime::Kind::kPlane:
              nh = detail::plane_hits(std::get<PlaneWall>(wr.spec.shape), xb, ri, hits);
              break;
            case WallRuntime::Kind::kDisk:
              nh = detail::disk_hits(std::get<DiskWall>(wr.spec.shape), xb, ri, hits);
              break;
            case WallRuntime::Kind::kFrustum:
              nh = detail::frustum_hits(std::get<FrustumWall>(wr.spec.shape), xb, ri, hits);
              break;
            case WallRuntime::Kind::kMesh:
              nh = wr.accel->hits(xb, ri, hits);
              break;
          }
          if (nh == 0) continue;
          const PairParams& pp = table(ma, wr.spec.material);
          for (int k = 0; k < nh; ++k) {
            const WallHit& hit = hits[k];
            Vec3 nw = hit.n, qw = hit.q;
            if (!wr.identity) {
              nw = wr.pose.rot * hit.n;
              qw = wr.pose.to_world(hit.q);
            }
            Vec3 vw = wr.velocity;
            if (wr.moving) vw += cross(wr.omega, qw - wr.axis_point);
            const Vec3 vr = vi - vw;
            const int c = W.m++;
            W.i[c] = static_cast<std::uint32_t>(i);
            W.nx[c] = nw.x, W.ny[c] = nw.y, W.nz[c] = nw.z, W.overlap[c] = hit.overlap;
            W.ri[c] = ri, W.mi[c] = mi;
            W.put_kinematics(c, vr, wi, wr.omega);
            W.put_params(c, pp);
            max_ratio = std::max(max_ratio, hit.overlap / ri);
            if constexpr (kState) {
              const std::uint64_t key = wall_key(static_cast<std::uint32_t>(wn), hit.feature);
              State st{};
              for (int sl = 0; sl < old_n; ++sl)
                if (old_key[sl] == key) {
                  st = old_src[sl];
                  break;
                }
              W.put_state<Law>(c, st);
              if (nslots < kWallSlots) {
                wkey[i * kWallSlots + nslots] = key;
                W.slot[c] = static_cast<std::int32_t>(i * kWallSlots + nslots);
                ++nslots;
              } else {
                W.slot[c] = -1;
              }
            }
            if (W.m == kBatch) flush_walls();
          }
        }
        if constexpr (kState) {
          // Slots no longer in contact are emptied (the new ones get their state at the flush).
          for (int sl = nslots; sl < old_n; ++sl) {
            wkey[i * kWallSlots + sl] = 0;
            wst[i * kWallSlots + sl] = State{};
          }
          old_n = 0;
        }
      }
      std::uint32_t slot = serial ? 0u : xrs[i];
      // The row in chunks that fit the batch. First the distance test over the chunk, written without a
      // branch on its outcome (in a settled packing about half the listed pairs touch, so that branch is a
      // coin toss): every pair's geometry goes into the next lane, and the lane is kept only if the pair
      // touches. Then the kept lanes are filled in.
      for (std::uint32_t q = rs[i], qe = rs[i + 1]; q < qe;) {
        if (B.m == kBatch) flush();
        const std::uint32_t q_end = std::min<std::uint32_t>(qe, q + static_cast<std::uint32_t>(kBatch - B.m));
        const int c0 = B.m;
        int c = c0;
        for (; q < q_end; ++q) {
          const std::uint32_t j = nb[q];
          const bool local = j < hi;
          Vec3 xj = x[j];
          int k = 0;
          if constexpr (kPeriodic) {
            k = img[q];
            if (k) xj = per.rot(k, xj);
          }
          const Vec3 d = xi - xj;
          const double rj = rad[j];
          const double rsum = ri + rj;
          const double dist2 = norm2(d);
          const bool touch = dist2 < rsum * rsum;
          B.q[c] = q, B.j[c] = j;
          B.img[c] = static_cast<std::int8_t>(k);
          B.local[c] = local;
          B.slot[c] = slot;
          B.dx[c] = d.x, B.dy[c] = d.y, B.dz[c] = d.z, B.dist2[c] = dist2, B.rj[c] = rj;
          if constexpr (kState) {
            if (act[q] & !touch) pst[q] = State{};
          }
          act[q] = touch;
          if (!local & !touch) {
            pf[slot] = Vec3{};
            ptj[slot] = Vec3{};
          }
          slot += !local;
          c += touch;
        }
        for (int l = c0; l < c; ++l) {
          const std::uint32_t j = B.j[l], qq = B.q[l];
          B.i[l] = static_cast<std::uint32_t>(i);
          B.ri[l] = ri, B.mi[l] = mi, B.mj[l] = mass[j];
          const int k = B.img[l];
          const Vec3 vr = vi - (kPeriodic && k ? per.rot(k, v[j]) : v[j]);
          const Vec3 wj = kPeriodic && k ? per.rot(k, w[j]) : w[j];
          B.put_kinematics(l, vr, wi, wj);
          B.put_params(l, table(ma, mat[j]));
          if constexpr (kState) B.put_state<Law>(l, pst[qq]);
        }
        B.m = c;
      }
    }
    flush();
    flush_walls();
  }

  // Pass 2, per particle: the cross slots where it is the second particle (in slot order), gravity, and the
  // second half kick.
  const Vec3 g = s.settings.gravity;
  const double h = 0.5 * s.dt;
  const std::uint32_t* __restrict xcs = s.xcol_start.data();
  const std::uint32_t* __restrict xsl = s.xcol_slot.data();
  const bool gather = !serial && part_fits;
  Vec3* __restrict vo = p.v.data();
  Vec3* __restrict wo = p.w.data();
  const double* __restrict im = p.inv_mass.data();
  const double* __restrict ii = p.inv_inertia.data();
#pragma omp parallel for schedule(static) num_threads(team) if (n > kParallelMin)
  for (std::int64_t i = 0; i < n; ++i) {
    Vec3 F = fo[i] + g * mass[i], T = to[i];
    if (gather)
      for (std::uint32_t k = xcs[i]; k < xcs[i + 1]; ++k) {
        F -= pf[xsl[k]];
        T += ptj[xsl[k]];
      }
    fo[i] = F;
    to[i] = T;
    if (kick) {
      vo[i] += F * (h * im[i]);
      wo[i] += T * (h * ii[i]);
    }
  }
  s.contacts = contacts;
  s.wall_contacts = wall_contacts;
  s.max_overlap = max_ratio;
  s.elastic_energy = e_el;
}

}  // namespace

void Simulation::Impl::evaluate_forces(double dt_hist, bool kick) {
  std::visit(
      [&](auto& L) {
        if (periodic.on)
          force_kernel<typename std::decay_t<decltype(L)>::LawType, true>(*this, L, dt_hist, kick);
        else
          force_kernel<typename std::decay_t<decltype(L)>::LawType, false>(*this, L, dt_hist, kick);
      },
      law);
}

std::size_t Simulation::Impl::place(const Region& region, const SizeDistribution& sizes, MaterialId mat,
                                    std::size_t count, std::mt19937_64& rng, const Vec3& vel, double jitter,
                                    double mass_limit, double* mass_placed, bool* pending,
                                    double* pending_radius, int attempts,
                                    const std::vector<Vec3>* velocity_samples) {
  Vec3 lo, hi;
  region_bounds(region, lo, hi);
  double rmax = sizes.max_radius();
  for (double r : p.radius) rmax = std::max(rmax, r);
  PlacementGrid grid(2.0 * rmax);
  const Vec3 pad{2 * rmax, 2 * rmax, 2 * rmax};
  const Box near{lo - pad, hi + pad};
  for (std::size_t i = 0; i < p.size(); ++i)
    if (near.contains(p.x[i]) && !(p.flags[i] & ParticleStore::kRemove)) grid.add(p.x[i], p.radius[i]);
  const double rho = materials.at(mat).density_kg_per_m3;
  // Draw the batch first and place the largest particles first: random sequential placement of a wide size
  // distribution jams early when a large sphere comes late among many small ones.
  std::vector<double> batch;
  {
    const double mass_budget = mass_limit > 0.0 ? mass_limit - *mass_placed : 0.0;
    double m_drawn = 0.0;
    if (pending && *pending) {
      batch.push_back(*pending_radius);
      m_drawn += rho * 4.0 / 3.0 * std::numbers::pi * std::pow(*pending_radius, 3);
      *pending = false;
    }
    while (batch.size() < count && (mass_limit <= 0.0 || m_drawn < mass_budget)) {
      const double r = draw_radius(sizes, rng);
      batch.push_back(r);
      m_drawn += rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    }
    std::stable_sort(batch.begin(), batch.end(), std::greater<double>());
  }
  std::size_t placed = 0;
  double mass = 0.0;
  for (const double r : batch) {
    bool ok = false;
    Vec3 xpos;
    for (int a = 0; a < attempts && !ok; ++a) {
      xpos = sample_in_region(region, r, rng);
      ok = !grid.overlaps(xpos, r);
    }
    if (!ok) {
      // No room now: a source retries the largest such particle at its next attempt; smaller ones go on.
      if (pending && !*pending) {
        *pending = true;
        *pending_radius = r;
      }
      continue;
    }
    ParticleInit pi;
    pi.x = xpos;
    pi.radius = r;
    pi.material = mat;
    pi.v = vel;
    if (velocity_samples && !velocity_samples->empty()) {
      const auto k = static_cast<std::size_t>(uniform01(rng) * static_cast<double>(velocity_samples->size()));
      pi.v = (*velocity_samples)[std::min(k, velocity_samples->size() - 1)];
    } else if (jitter > 0.0) {
      pi.v.x += jitter * (2.0 * uniform01(rng) - 1.0);
      pi.v.y += jitter * (2.0 * uniform01(rng) - 1.0);
      pi.v.z += jitter * (2.0 * uniform01(rng) - 1.0);
    }
    p.add(pi, rho);
    grid.add(xpos, r);
    mass += p.mass.back();
    ++placed;
  }
  if (mass_placed) *mass_placed += mass;
  if (placed) {
    needs_rebuild = true;
    input_since_check = true;
  }
  return placed;
}

void Simulation::Impl::insert_from_sources() {
  for (auto& src : sources) {
    SourceState& st = src.state;
    if (st.done || time + 1e-12 < st.next_attempt_s) continue;
    const SourceSpec& sp = src.spec;
    const double due =
        sp.mass_rate_kg_per_s > 0.0
            ? std::min(sp.total_mass_kg, sp.mass_rate_kg_per_s * (time - sp.start_s + sp.interval_s))
            : sp.total_mass_kg;
    if (st.inserted_mass_kg < due) {
      const bool was_pending = st.pending;
      const std::size_t got =
          place(sp.region, sp.sizes, sp.material, std::numeric_limits<std::size_t>::max(), st.rng,
                sp.velocity, sp.velocity_jitter_m_per_s, due, &st.inserted_mass_kg, &st.pending,
                &st.pending_radius, sp.attempts_per_particle, &sp.velocity_samples);
      st.inserted_count += static_cast<std::int64_t>(got);
      inserted += static_cast<std::int64_t>(got);
      if (st.pending && !was_pending) ++st.deferred;
    }
    st.next_attempt_s += sp.interval_s;
    if (st.inserted_mass_kg >= sp.total_mass_kg) st.done = true;
  }
}

bool Simulation::Impl::health_check() {
  const HealthSettings& hs = settings.health;
  const std::size_t n = p.size();
  double vmax2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 &x = p.x[i], &v = p.v[i];
    if (!std::isfinite(x.x + x.y + x.z + v.x + v.y + v.z)) {
      fail(RunStatus::kDiverged, "non-finite position or velocity of particle id " + std::to_string(p.id[i]));
      return false;
    }
    vmax2 = std::max(vmax2, norm2(v));
  }
  if (std::sqrt(vmax2) > hs.max_speed_m_per_s) {
    fail(RunStatus::kDiverged, "particle speed " + fmt(std::sqrt(vmax2)) + " m/s above the limit " +
                                   fmt(hs.max_speed_m_per_s) + " m/s");
    return false;
  }
  summary.max_overlap_ratio = std::max(summary.max_overlap_ratio, max_overlap);
  if (max_overlap > hs.max_overlap_ratio) {
    fail(RunStatus::kDiverged, "overlap " + fmt(max_overlap) + " of the radius above the limit " +
                                   fmt(hs.max_overlap_ratio) + " (time step too large or impact too fast)");
    return false;
  }
  if (hs.check_energy) {
    const double ke = p.kinetic_energy();
    const double e = ke + potential_energy() + elastic_energy;
    if (have_last_energy && !input_since_check) {
      const double allowed =
          hs.energy_growth_rel * (ke + elastic_energy) + hs.energy_floor_j_per_kg * p.total_mass();
      if (e - last_energy > allowed) {
        fail(RunStatus::kDiverged,
             "energy grew by " + fmt(e - last_energy) + " J without input (allowed " + fmt(allowed) + " J)");
        return false;
      }
    }
    last_energy = e;
    have_last_energy = true;
  }
  input_since_check = false;
  return true;
}

bool Simulation::Impl::do_step() {
  if (summary.status != RunStatus::kOk) return false;
  if (!initialised) init();
  if (!forces_valid) {
    if (needs_rebuild || !list_valid) rebuild(false);
    update_walls(time);
    evaluate_forces(0.0, false);
    forces_valid = true;
  }
  const auto n = static_cast<std::int64_t>(p.size());
  const double h = 0.5 * dt;
  double disp2 = 0.0;
  {
    Vec3* __restrict x = p.x.data();
    Vec3* __restrict v = p.v.data();
    Vec3* __restrict w = p.w.data();
    const Vec3* __restrict f = p.f.data();
    const Vec3* __restrict t = p.t.data();
    const double* __restrict im = p.inv_mass.data();
    const double* __restrict ii = p.inv_inertia.data();
    const Vec3* __restrict xr = x_ref.size() == p.size() ? x_ref.data() : nullptr;
    const double step = dt;
#pragma omp parallel for schedule(static) reduction(max : disp2) if (n > kParallelMin)
    for (std::int64_t i = 0; i < n; ++i) {
      v[i] += f[i] * (h * im[i]);
      w[i] += t[i] * (h * ii[i]);
      x[i] += v[i] * step;
      if (xr) disp2 = std::max(disp2, norm2(x[i] - xr[i]));
    }
  }
  time += dt;
  ++steps;
  if (periodic.on) wrap_periodic();
  if (!sources.empty()) insert_from_sources();
  // Kill plane and escape domain.
  if (settings.kill_below_z || settings.domain) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.flags[i] & ParticleStore::kRemove) continue;
      if (settings.kill_below_z && p.x[i].z < *settings.kill_below_z) {
        p.flags[i] |= ParticleStore::kRemove;
        needs_rebuild = true;
      } else if (settings.domain && !settings.domain->contains(p.x[i])) {
        if (settings.remove_escaped) {
          p.flags[i] |= ParticleStore::kRemove;
          needs_rebuild = true;
        } else {
          fail(RunStatus::kEscaped, "particle id " + std::to_string(p.id[i]) + " left the domain at (" +
                                        fmt(p.x[i].x) + ", " + fmt(p.x[i].y) + ", " + fmt(p.x[i].z) + ") m");
          return false;
        }
      }
    }
  }
  if (needs_rebuild || !list_valid || disp2 > 0.25 * skin * skin) rebuild(false);
  update_walls(time);
  evaluate_forces(dt, true);
  if (settings.health.every_steps > 0 && steps % settings.health.every_steps == 0) return health_check();
  return true;
}

// ============================================================================================ facade
Simulation::Simulation(SimulationSettings settings) : impl_(std::make_unique<Impl>()) {
  impl_->settings = std::move(settings);
  impl_->law.emplace<LawData<HertzLaw>>();
}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

MaterialId Simulation::add_material(const Material& m) {
  if (impl_->initialised) throw core::InputError("add_material: the simulation is already initialised");
  if (impl_->materials.size() >= 65535) throw core::InputError("too many materials");
  impl_->materials.push_back(m);
  impl_->ensure_interactions();
  return static_cast<MaterialId>(impl_->materials.size() - 1);
}

void Simulation::set_interaction(MaterialId a, MaterialId b, const Interaction& i) {
  if (impl_->initialised) throw core::InputError("set_interaction: the simulation is already initialised");
  const std::size_t n = impl_->materials.size();
  if (a >= n || b >= n) throw core::InputError("set_interaction: unknown material");
  impl_->interactions[a * n + b] = i;
  impl_->interactions[b * n + a] = i;
}

WallId Simulation::add_wall(const WallSpec& spec) {
  WallRuntime w;
  w.spec = spec;
  if (spec.material >= impl_->materials.size())
    throw core::InputError("add_wall '" + spec.name + "': unknown material");
  if (auto* pl = std::get_if<PlaneWall>(&w.spec.shape)) {
    w.kind = WallRuntime::Kind::kPlane;
    pl->normal = normalized(pl->normal);
  } else if (auto* d = std::get_if<DiskWall>(&w.spec.shape)) {
    w.kind = WallRuntime::Kind::kDisk;
    d->normal = normalized(d->normal);
  } else if (auto* f = std::get_if<FrustumWall>(&w.spec.shape)) {
    w.kind = WallRuntime::Kind::kFrustum;
    f->axis = normalized(f->axis);
    if (!(f->length > 0.0))
      throw core::InputError("add_wall '" + spec.name + "': frustum length must be > 0");
  } else {
    w.kind = WallRuntime::Kind::kMesh;
    const auto& mesh = std::get<std::shared_ptr<const TriangleMesh>>(w.spec.shape);
    if (!mesh || mesh->triangles.empty()) throw core::InputError("add_wall '" + spec.name + "': empty mesh");
    double rmax = 0.0;
    for (double r : impl_->p.radius) rmax = std::max(rmax, r);
    for (const auto& s : impl_->sources) rmax = std::max(rmax, s.spec.sizes.max_radius());
    if (rmax <= 0.0) rmax = 0.01;
    w.accel = std::make_shared<detail::MeshAccel>(mesh, rmax * 1.05);
  }
  w.t_set = impl_->time;
  impl_->walls.push_back(std::move(w));
  impl_->update_walls(impl_->time);
  impl_->forces_valid = false;
  return static_cast<WallId>(impl_->walls.size() - 1);
}

void Simulation::set_wall_motion(WallId id, const Motion& m) {
  auto& w = impl_->walls.at(id);
  impl_->update_walls(impl_->time);
  w.base = w.pose;
  w.t_set = impl_->time;
  w.spec.motion = m;
  if (m.kind == Motion::Kind::kRotation) w.spec.motion.axis = normalized(m.axis);
  impl_->update_walls(impl_->time);
  impl_->input_since_check = true;
}

void Simulation::set_wall_enabled(WallId id, bool enabled) {
  impl_->walls.at(id).enabled = enabled;
  impl_->forces_valid = false;
  impl_->input_since_check = true;
}

std::size_t Simulation::wall_count() const { return impl_->walls.size(); }
Pose Simulation::wall_pose(WallId id) const { return impl_->walls.at(id).pose; }

std::size_t Simulation::add_source(const SourceSpec& s) {
  s.sizes.validate();
  if (s.material >= impl_->materials.size()) throw core::InputError("add_source: unknown material");
  if (!(s.total_mass_kg > 0.0)) throw core::InputError("add_source: total_mass_kg must be > 0");
  if (!(s.interval_s > 0.0)) throw core::InputError("add_source: interval_s must be > 0");
  detail::SourceRuntime r;
  r.spec = s;
  r.state.next_attempt_s = s.start_s;
  const std::size_t k = impl_->sources.size();
  r.state.rng.seed(splitmix64(impl_->settings.seed ^ splitmix64(k + 1)));
  impl_->sources.push_back(std::move(r));
  // A mesh accelerator must cover the largest radius a source can insert.
  for (auto& w : impl_->walls)
    if (w.kind == WallRuntime::Kind::kMesh && w.accel->inflate() < s.sizes.max_radius())
      w.accel = std::make_shared<detail::MeshAccel>(
          std::get<std::shared_ptr<const TriangleMesh>>(w.spec.shape), s.sizes.max_radius() * 1.05);
  return k;
}

const SourceState& Simulation::source_state(std::size_t index) const {
  return impl_->sources.at(index).state;
}

bool Simulation::sources_done() const {
  for (const auto& s : impl_->sources)
    if (!s.state.done) return false;
  return true;
}

ParticleId Simulation::add_particle(const ParticleInit& pi) {
  if (pi.material >= impl_->materials.size()) throw core::InputError("add_particle: unknown material");
  for (auto& w : impl_->walls)
    if (w.kind == WallRuntime::Kind::kMesh && w.accel->inflate() < pi.radius)
      w.accel = std::make_shared<detail::MeshAccel>(
          std::get<std::shared_ptr<const TriangleMesh>>(w.spec.shape), pi.radius * 1.05);
  const ParticleId id = impl_->p.add(pi, impl_->materials[pi.material].density_kg_per_m3);
  impl_->needs_rebuild = true;
  impl_->forces_valid = false;
  impl_->input_since_check = true;
  return id;
}

std::size_t Simulation::fill_region(const Region& region, const SizeDistribution& sizes, MaterialId material,
                                    std::size_t count, std::uint64_t seed, const Vec3& velocity) {
  sizes.validate();
  if (material >= impl_->materials.size()) throw core::InputError("fill_region: unknown material");
  for (auto& w : impl_->walls)
    if (w.kind == WallRuntime::Kind::kMesh && w.accel->inflate() < sizes.max_radius())
      w.accel = std::make_shared<detail::MeshAccel>(
          std::get<std::shared_ptr<const TriangleMesh>>(w.spec.shape), sizes.max_radius() * 1.05);
  std::mt19937_64 rng(splitmix64(seed));
  double m = 0.0;
  const std::size_t got =
      impl_->place(region, sizes, material, count, rng, velocity, 0.0, 0.0, &m, nullptr, nullptr, 200);
  impl_->forces_valid = false;
  return got;
}

std::size_t Simulation::remove_if(const std::function<bool(const ParticleStore&, std::size_t)>& pred) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < impl_->p.size(); ++i)
    if (!(impl_->p.flags[i] & ParticleStore::kRemove) && pred(impl_->p, i)) {
      impl_->p.flags[i] |= ParticleStore::kRemove;
      ++k;
    }
  if (k) {
    if (impl_->initialised) {
      impl_->rebuild(false);
    } else {
      impl_->p.compact();
      impl_->removed += static_cast<std::int64_t>(k);
    }
    impl_->forces_valid = false;
  }
  return k;
}

void Simulation::initialise() { impl_->init(); }

bool Simulation::step() {
  const bool ok = impl_->do_step();
  return ok;
}

RunSummary Simulation::run(double until, double interval, const std::function<bool(const Simulation&)>& cb,
                           double max_wall_s) {
  impl_->init();
  const auto t0 = std::chrono::steady_clock::now();
  double psteps = 0.0;
  double next_cb = interval > 0.0 ? impl_->time + interval : std::numeric_limits<double>::infinity();
  bool stopped = false;
  double last_cb_time = -1.0;
  while (impl_->time < until - 0.5 * impl_->dt) {
    const double n = static_cast<double>(impl_->p.size());
    if (!impl_->do_step()) break;
    psteps += n;
    if (impl_->time >= next_cb - 0.5 * impl_->dt) {
      next_cb += interval;
      last_cb_time = impl_->time;
      if (cb && !cb(*this)) {
        stopped = true;
        break;
      }
    }
    if (max_wall_s > 0.0 && impl_->steps % 64 == 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > max_wall_s) {
      impl_->fail(RunStatus::kTimeout, "wall-clock limit " + fmt(max_wall_s) + " s reached");
      break;
    }
  }
  if (!stopped && cb && interval > 0.0 && last_cb_time != impl_->time && impl_->summary.ok()) cb(*this);
  RunSummary& s = impl_->summary;
  s.stopped_by_callback = stopped;
  s.steps = impl_->steps;
  s.time_s = impl_->time;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.particles = static_cast<std::int64_t>(impl_->p.size());
  s.inserted = impl_->inserted;
  s.removed = impl_->removed;
  s.rebuilds = impl_->rebuild_count;
  s.max_overlap_ratio = std::max(s.max_overlap_ratio, impl_->max_overlap);
  s.kinetic_energy_j = impl_->p.kinetic_energy();
  s.particle_steps_per_s = s.wall_s > 0.0 ? psteps / s.wall_s : 0.0;
  return s;
}

const RunSummary& Simulation::summary() const { return impl_->summary; }
const ParticleStore& Simulation::particles() const { return impl_->p; }
ParticleStore& Simulation::particles_mutable() {
  impl_->input_since_check = true;
  return impl_->p;
}
double Simulation::time() const { return impl_->time; }
std::int64_t Simulation::step_count() const { return impl_->steps; }
double Simulation::dt() const { return impl_->dt; }
const TimeStepInfo& Simulation::time_step() const { return impl_->ts; }
const SimulationSettings& Simulation::settings() const { return impl_->settings; }
const std::vector<Material>& Simulation::materials() const { return impl_->materials; }
double Simulation::kinetic_energy() const { return impl_->p.kinetic_energy(); }
double Simulation::potential_energy() const { return impl_->potential_energy(); }
std::size_t Simulation::contact_count() const { return impl_->contacts; }
std::size_t Simulation::wall_contact_count() const { return impl_->wall_contacts; }
double Simulation::max_overlap_ratio() const { return impl_->max_overlap; }

std::size_t Simulation::memory_bytes() const {
  const Impl& s = *impl_;
  auto b = [](const auto& v) {
    return v.capacity() * sizeof(typename std::decay_t<decltype(v)>::value_type);
  };
  std::size_t m = b(s.p.x) + b(s.p.v) + b(s.p.w) + b(s.p.f) + b(s.p.t) + b(s.p.radius) + b(s.p.mass) +
                  b(s.p.inv_mass) + b(s.p.inv_inertia) + b(s.p.material) + b(s.p.flags) + b(s.p.id) +
                  b(s.x_ref);
  m += b(s.row_start) + b(s.nbr) + b(s.col_start) + b(s.col_pair) + b(s.pair_active) + b(s.pair_f) +
       b(s.pair_tj) + b(s.xrow_start) + b(s.xcol_start) + b(s.xcol_slot) + b(s.cell_of) + b(s.cell_start) +
       b(s.cell_items);
  // Scratch kept between rebuilds counts too.
  m += s.p.scratch_bytes() + b(s.x_ref_tmp) + b(s.index_of_id);
  for (const auto& f : s.found) m += b(f);
  std::visit(
      [&](const auto& L) {
        m += b(L.pair_state) + b(L.wall_key) + b(L.wall_state) + b(L.wall_key_tmp) + b(L.wall_state_tmp) +
             b(L.carried);
      },
      s.law);
  return m;
}

// ============================================================================================ time step
TimeStepInfo compute_time_step(const std::vector<Material>& materials, const std::vector<MaterialId>& pm,
                               double r, double v_max, double dt_fraction, double dt_req, bool force) {
  TimeStepInfo ts;
  ts.rayleigh_s = std::numeric_limits<double>::infinity();
  ts.hertz_s = std::numeric_limits<double>::infinity();
  const double vol = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  for (MaterialId a : pm) {
    const Material& ma = materials.at(a);
    ts.rayleigh_s =
        std::min(ts.rayleigh_s, std::numbers::pi * r * std::sqrt(ma.density_kg_per_m3 / ma.shear_modulus_pa) /
                                    (0.1631 * ma.poisson + 0.8766));
    for (std::size_t b = 0; b < materials.size(); ++b) {
      const bool particle_b = std::find(pm.begin(), pm.end(), b) != pm.end();
      const double y = PairTable::combine(ma, materials[b], Interaction{}, DampingMode::kFormula).y_star;
      const double m_a = ma.density_kg_per_m3 * vol;
      double m_eff, r_eff;
      if (particle_b) {
        const double m_b = materials[b].density_kg_per_m3 * vol;
        m_eff = m_a * m_b / (m_a + m_b);
        r_eff = 0.5 * r;
      } else {
        m_eff = m_a;
        r_eff = r;
      }
      ts.hertz_s = std::min(ts.hertz_s, 2.87 * std::pow(m_eff * m_eff / (r_eff * y * y * v_max), 0.2));
    }
  }
  ts.reference_s = std::min(ts.rayleigh_s, ts.hertz_s);
  ts.bound_s = std::min(kRayleighBound * ts.rayleigh_s, kHertzBound * ts.hertz_s);
  const double dt = dt_req > 0.0 ? dt_req : dt_fraction * ts.reference_s;
  if (dt > ts.bound_s && !force) {
    std::ostringstream m;
    m.precision(4);
    m << (dt_req > 0.0 ? "requested time step " : "time step dt_fraction * min(T_R, t_c) = ") << dt
      << " s is above the stable bound " << ts.bound_s << " s = min(" << kRayleighBound << " T_R, "
      << kHertzBound << " t_c) with Rayleigh time T_R = " << ts.rayleigh_s << " s (r = " << r
      << " m) and Hertz time t_c = " << ts.hertz_s << " s (v = " << v_max
      << " m/s); use a smaller step or force it (force_dt)";
    throw core::InputError(m.str());
  }
  ts.dt_s = dt;
  ts.forced = dt > ts.bound_s;
  return ts;
}

}  // namespace stockline::dem
