// The neighbour list (docs/dem-engine.md, "Data layout and loops"): the cell grid over the particles'
// bounding box, the re-sort into cell order, the Verlet half list and the contact history carried across
// rebuilds by stable ids.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "engine.hpp"

// The candidate test of the pair search in AVX-512 (compiled with -march=native on a CPU that has it).
#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#define STOCKLINE_SEARCH_AVX512 1
#else
#define STOCKLINE_SEARCH_AVX512 0
#endif

namespace stockline::dem {

using detail::kParallelMin;
using detail::kWallSlots;

namespace detail {

void transpose(const std::vector<std::uint32_t>& second, std::size_t n, std::vector<std::uint32_t>& start,
               std::vector<std::uint32_t>& items) {
  start.assign(n + 1, 0);
  for (const std::uint32_t p : second) ++start[p + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  items.resize(second.size());
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < second.size(); ++k) items[fill[second[k]]++] = static_cast<std::uint32_t>(k);
}

// Capacity for `need` elements and a quarter more: a list that grows from one rebuild to the next (the heap
// forming) is then not reallocated, its fresh pages faulted in and zeroed again, at every rebuild.
template <class V>
void reserve_ahead(V& v, std::size_t need) {
  if (v.capacity() < need) v.reserve(need + need / 4);
}

}  // namespace detail

void Simulation::Impl::snapshot_history() {
  detail::with_history(law, [&](auto& L) {
    using LD = std::decay_t<decltype(L)>;
    using State = typename LD::State;
    using Law = typename LD::LawType;
    if (!nl.valid) return;
    const std::size_t n = nl.row_start.empty() ? 0 : nl.row_start.size() - 1;
    // The contacts of the rows of block t of T, in row order, each in canonical form: the smaller id
    // relative to the other, in its own frame (periodic images: the list holds i's view of j's image k, so
    // the smaller id's view is rotated by -k).
    auto each = [&](int t, int T, auto&& put) {
      for (std::size_t i = n * static_cast<std::size_t>(t) / T; i < n * static_cast<std::size_t>(t + 1) / T;
           ++i)
        for (std::uint32_t q = nl.row_start[i]; q < nl.row_start[i + 1]; ++q) {
          if (!nl.pair_active[q]) continue;
          const std::uint64_t a = p.id[i], b = p.id[nl.nbr[q]];
          State s = L.pair_state[q];
          if (a < b) {
            put(typename LD::Carried{{a, b}, s});
          } else {
            Law::negate(s);
            if (periodic.on && nl.pair_image[q]) detail::rotate_state<Law>(s, periodic, -nl.pair_image[q]);
            put(typename LD::Carried{{b, a}, s});
          }
        }
    };
    // Straight into the carried list, which keeps its room between rebuilds; with threads, one block of
    // rows each, counted first and then written at their offsets (the same list as one pass).
    const int T = static_cast<std::int64_t>(n) > kParallelMin ? omp_get_max_threads() : 1;
    if (T == 1) {
      each(0, 1, [&](const typename LD::Carried& c) { L.carried.push_back(c); });
    } else {
      std::vector<std::size_t> at(static_cast<std::size_t>(T) + 1, 0);
#pragma omp parallel for schedule(static, 1) num_threads(T)
      for (int t = 0; t < T; ++t) {
        std::size_t k = 0;
        const std::uint32_t q0 = nl.row_start[n * static_cast<std::size_t>(t) / T],
                            q1 = nl.row_start[n * static_cast<std::size_t>(t + 1) / T];
        for (std::uint32_t q = q0; q < q1; ++q) k += nl.pair_active[q] != 0;
        at[static_cast<std::size_t>(t) + 1] = k;
      }
      at[0] = L.carried.size();
      for (int t = 0; t < T; ++t) at[static_cast<std::size_t>(t) + 1] += at[static_cast<std::size_t>(t)];
      L.carried.resize(at[static_cast<std::size_t>(T)]);
#pragma omp parallel for schedule(static, 1) num_threads(T)
      for (int t = 0; t < T; ++t) {
        std::size_t k = at[static_cast<std::size_t>(t)];
        each(t, T, [&](const typename LD::Carried& c) { L.carried[k++] = c; });
      }
    }
  });
  nl.valid = false;
}

void Simulation::Impl::reorder(const std::vector<std::uint32_t>& order) {
  if (nl.valid) snapshot_history();
  const std::size_t n_old = p.size();
  p.permute(order);
  // The other per-particle arrays follow the store, in place (ParticleStore::permute_like).
  if (nl.x_ref.size() == n_old) p.permute_like(nl.x_ref);
  if (active.on) {
    active.rest_s.resize(n_old, 0.0);
    p.permute_like(active.rest_s);
  }
  detail::with_history(law, [&](auto& L) {
    if (L.wall_key.size() != n_old * kWallSlots) return;
    if (order.size() != n_old) {
      p.permute_like(L.wall_key, kWallSlots);
      p.permute_like(L.wall_state, kWallSlots);
      return;
    }
    // A permutation moves only the particles with wall history: an empty slot (key 0) holds State{} (the
    // force pass empties slots so), so every other particle's slots are equal and need not move. The
    // moved slots are read out, emptied at their old place and written at the new one.
    using State = typename std::decay_t<decltype(L)>::State;
    struct Moved {
      std::size_t to, from;
      std::uint64_t key[kWallSlots];
      State state[kWallSlots];
    };
    std::vector<Moved> moved;
    std::uint64_t* key = L.wall_key.data();
    State* state = L.wall_state.data();
    for (std::size_t k = 0; k < n_old; ++k) {
      const std::size_t o = order[k];
      if (o == k) continue;
      const std::uint64_t* ko = key + o * kWallSlots;
      bool any = false;
      for (int s = 0; s < kWallSlots; ++s) any |= ko[s] != 0;
      if (!any) continue;
      Moved& m = moved.emplace_back();
      m.to = k;
      m.from = o;
      for (int s = 0; s < kWallSlots; ++s) {
        m.key[s] = ko[s];
        m.state[s] = state[o * kWallSlots + s];
      }
    }
    for (const Moved& m : moved)
      for (int s = 0; s < kWallSlots; ++s) {
        key[m.from * kWallSlots + s] = 0;
        state[m.from * kWallSlots + s] = State{};
      }
    for (const Moved& m : moved)
      for (int s = 0; s < kWallSlots; ++s) {
        key[m.to * kWallSlots + s] = m.key[s];
        state[m.to * kWallSlots + s] = m.state[s];
      }
  });
  nl.needs_rebuild = true;
}

void Simulation::Impl::build_grid(const std::vector<Vec3>& pos) {
  detail::CellGrid& g = nl.grid;
  const std::size_t n = p.size();
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  double rmax = 0.0;
  // Every position is tested: std::min and std::max pass a NaN over unless it comes first.
  bool finite = true;
  if (n) {
    lo = hi = pos[0];
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& x = pos[i];
      finite &= std::isfinite(x.x + x.y + x.z);
      lo = {std::min(lo.x, x.x), std::min(lo.y, x.y), std::min(lo.z, x.z)};
      hi = {std::max(hi.x, x.x), std::max(hi.y, x.y), std::max(hi.z, x.z)};
      rmax = std::max(rmax, p.radius[i]);
    }
  }
  g.rmax = rmax;
  // A particle with a non-finite position (a run that blew up between health checks, with no domain to
  // leave) fails the run here with its name; the grid is then one cell, so that nothing below indexes out
  // of it before the run stops.
  if (!finite) {
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& x = pos[i];
      if (std::isfinite(x.x + x.y + x.z)) continue;
      fail(RunStatus::kDiverged,
           "particle id " + std::to_string(p.id[i]) + " has a non-finite position (" + detail::fmt(x.x) +
               ", " + detail::fmt(x.y) + ", " + detail::fmt(x.z) +
               ") m: the run diverged (a time step too large for the contact stiffness, "
               "or particles placed deep inside each other or a wall)");
      break;
    }
    lo = hi = Vec3{};
  }
  g.finite = finite;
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
  // The axis with the most cells is the slowest in cell order (ties go to z, then y), the other two keep
  // their world order. The force pass gives each thread a contiguous range of particles in this order
  // (partition_work), so its cuts are planes across the longest extent. On the settled 20 000-particle heap
  // (a flat layer, 355 x 349 x 19 mm) 313 contacts cross the median of this order, 2 698 that of the order
  // with z slowest. A falling column keeps z slowest.
  const int cells[3] = {static_cast<int>(ext.x / h) + 1, static_cast<int>(ext.y / h) + 1,
                        static_cast<int>(ext.z / h) + 1};
  int slow = 2;
  for (int k = 1; k >= 0; --k)
    if (cells[k] > cells[slow]) slow = k;
  for (int k = 0, m = 0; k < 3; ++k)
    if (k != slow) g.axis[static_cast<std::size_t>(m++)] = k;
  g.axis[2] = slow;
  g.lo = lo;
  g.h = h;
  g.nx = cells[g.axis[0]];
  g.ny = cells[g.axis[1]];
  g.nz = cells[g.axis[2]];
  const std::size_t nc = static_cast<std::size_t>(g.nx) * g.ny * g.nz;
  // With the active set the cells are counted in two groups, the active particles' cells first and then
  // the frozen particles' (cell_start has 2 nc + 1 entries): the re-sort then puts every frozen particle
  // after every active one, so a frozen particle has no partner j > i to list and its row is not searched.
  g.groups = active.on ? 2 : 1;
  const std::uint8_t* fl = active.on ? p.flags.data() : nullptr;
  auto key = [&](std::size_t i) {
    return fl && (fl[i] & ParticleStore::kFrozen) ? g.cell_of[i] + nc : std::size_t{g.cell_of[i]};
  };
  g.cell_of.resize(n);
  g.cell_start.assign(g.groups * nc + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 a = g.to_grid(pos[i] - lo);
    const int cx = finite ? std::min(g.nx - 1, static_cast<int>(a.x / h)) : 0;
    const int cy = finite ? std::min(g.ny - 1, static_cast<int>(a.y / h)) : 0;
    const int cz = finite ? std::min(g.nz - 1, static_cast<int>(a.z / h)) : 0;
    g.cell_of[i] = static_cast<std::uint32_t>((static_cast<std::size_t>(cz) * g.ny + cy) * g.nx + cx);
    ++g.cell_start[key(i) + 1];
  }
  for (std::size_t c = 0; c < g.groups * nc; ++c) g.cell_start[c + 1] += g.cell_start[c];
  g.cell_items.resize(n);
  std::vector<std::uint32_t> fill(g.cell_start.begin(), g.cell_start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) g.cell_items[fill[key(i)]++] = static_cast<std::uint32_t>(i);
}

// Removals (kill plane, escaped, user) are compacted here.
void Simulation::Impl::compact_removed() {
  bool any_removed = false;
  for (auto fl : p.flags) any_removed |= (fl & ParticleStore::kRemove) != 0;
  if (!any_removed) return;
  std::vector<std::uint32_t> keep;
  keep.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(p.flags[i] & ParticleStore::kRemove)) keep.push_back(static_cast<std::uint32_t>(i));
  removed += static_cast<std::int64_t>(p.size() - keep.size());
  reorder(keep);
}

// Every `resort_every` builds the particles are re-sorted into the cell order of the grid just built.
void Simulation::Impl::resort_by_cell() {
  const std::size_t n = p.size();
  if (!(settings.resort_every > 0 && nl.rebuild_count % settings.resort_every == 0 && n > 1)) return;
  detail::CellGrid& g = nl.grid;
  std::vector<std::uint32_t> order(g.cell_items.begin(), g.cell_items.end());
  bool identity = true;
  for (std::size_t k = 0; k < n && identity; ++k) identity = order[k] == k;
  if (identity) return;
  reorder(order);
  // The grid of the re-sorted particles: the same cells, each now holding a run of indices.
  std::vector<std::uint32_t> c2(n);
  for (std::size_t k = 0; k < n; ++k) c2[k] = g.cell_of[order[k]];
  g.cell_of.swap(c2);
  for (std::size_t k = 0; k < n; ++k) g.cell_items[k] = static_cast<std::uint32_t>(k);
}

void Simulation::Impl::rebuild(bool from_ref) {
  if (nl.valid) snapshot_history();
  compact_removed();
  const std::size_t n = p.size();
  // Wall slots follow the particle count (new particles start without wall history).
  detail::with_history(law, [&](auto& L) {
    L.wall_key.resize(n * kWallSlots, 0);
    L.wall_state.resize(n * kWallSlots);
  });
  if (!from_ref) {
    build_grid(p.x);
    resort_by_cell();
    nl.x_ref = p.x;
    ++nl.rebuild_count;
    summary.rebuilds = nl.rebuild_count;
  } else {
    build_grid(nl.x_ref);
  }
  const std::vector<Vec3>& pos = from_ref ? nl.x_ref : p.x;
  if (nl.grid.finite) {
    search_pairs(pos);
    if (periodic.on) add_periodic_pairs(pos);
  } else {
    // The run has failed (build_grid): an empty list, so that nothing searches cells from a NaN position.
    nl.row_start.assign(n + 1, 0);
    nl.nbr.clear();
    nl.pair_image.clear();
  }
  // Transpose: for each j, the pairs where it is the second particle, in pair order (only the periodic
  // wrap needs it).
  if (periodic.on) {
    detail::transpose(nl.nbr, n, nl.col_start, nl.col_pair);
  } else {
    nl.col_start.clear();
    nl.col_pair.clear();
  }
  detail::reserve_ahead(nl.pair_active, nl.row_start[n]);
  nl.pair_active.assign(nl.row_start[n], 0);
  if (active.on) {
    set_wake_force();
    active.columns.valid = false;
    sort_frozen_history();
    set_moving_end();
  }
  carry_history();
  partition_work();
  nl.valid = true;
  nl.needs_rebuild = false;
}

// Half list: j > i within r_i + r_j + skin, rows sorted by j. One pass: each thread fills its own buffer
// for a fixed block of rows, and the blocks are joined in order (the list does not depend on the threads).
void Simulation::Impl::search_pairs(const std::vector<Vec3>& pos) {
  const detail::CellGrid& g = nl.grid;
  const std::size_t n = p.size();
  nl.row_start.assign(n + 1, 0);
  const auto ni = static_cast<std::int64_t>(n);
  const double h = g.h;
  const Vec3 glo = g.lo;
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  const std::uint32_t* cell_start = g.cell_start.data();
  const std::uint32_t* cell_items = g.cell_items.data();
  // Right after a re-sort each cell holds a contiguous, increasing run of indices: the partners j > i in a
  // row of cells are then one index range, tested without a branch on the outcome (about one candidate in
  // ten is kept), and visiting the rows in increasing order gives a sorted row. Otherwise (between re-sorts,
  // or from a checkpoint's reference positions) each cell's items are tested one by one and the row sorted.
  bool contiguous = true;
  for (std::size_t k = 0; k < n && contiguous; ++k) contiguous = cell_items[k] == k;
  // Active set: frozen-frozen pairs are neither listed nor evaluated (active_set.cpp keeps their history).
  // The cells hold the active particles in a first group and the frozen ones in a second (build_grid).
  // After a re-sort every frozen particle comes after every active one: a frozen particle's row would list
  // only frozen partners, so it is empty and not searched, and an active particle's row lists its active
  // partners (first group) and then its frozen ones (second group), in index order. Otherwise (from a
  // checkpoint's reference positions, or between re-sorts) a frozen particle's row lists its active partners.
  const std::uint8_t* const flags = active.on ? p.flags.data() : nullptr;
  const std::size_t nc = static_cast<std::size_t>(nx) * ny * nz;
  const std::size_t groups = g.groups;
  // The partners of row i are appended to out[used..), out grown as needed (its size is the room kept
  // between calls, `used` what is filled).
  auto room = [](std::vector<std::uint32_t>& out, std::size_t need) {
    if (out.size() < need) out.resize(std::max(need, 2 * out.size()));
    return out.data();
  };
#if STOCKLINE_SEARCH_AVX512
  // The positions and radii as separate arrays, for the vector loop over a run of candidates.
  if (contiguous) {
    nl.soa.resize(4 * n);
    double* sv = nl.soa.data();
    for (std::size_t k = 0; k < n; ++k) {
      sv[k] = pos[k].x;
      sv[n + k] = pos[k].y;
      sv[2 * n + k] = pos[k].z;
      sv[3 * n + k] = p.radius[k];
    }
  }
  const double* __restrict sx = nl.soa.data();
  const double* __restrict sy = sx + n;
  const double* __restrict sz = sy + n;
  const double* __restrict sr = sz + n;
#endif
  auto visit_row = [&](std::size_t i, std::vector<std::uint32_t>& out, std::size_t& used) {
    const std::uint8_t* __restrict frz = flags && (flags[i] & ParticleStore::kFrozen) ? flags : nullptr;
    if (frz && contiguous) return;
    const Vec3 xi = pos[i];
    const double ri = p.radius[i] + skin;
    const double cut = ri + g.rmax;  // farthest centre a partner can have
    // Cell range of the cut-off sphere, then per cell the distance from xi to the cell box (grid axes).
    const Vec3 a = g.to_grid(xi - glo);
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
    // Squared gaps in x of the cells x0..x1, once per particle (cut <= h: at most 4 cells).
    double gx2_tab[4];
    for (int x = x0; x <= x1 && x - x0 < 4; ++x) gx2_tab[x - x0] = gap(a.x, x) * gap(a.x, x);
    auto gx2 = [&](int x) { return x - x0 < 4 ? gx2_tab[x - x0] : gap(a.x, x) * gap(a.x, x); };
    // The rows of cells (z, y) within the cut-off, in increasing order, from row (zs, ys) on; body(row, gyz2)
    // gets the index of the row's cell x = 0 and the squared gap in y and z.
    auto rows = [&](int zs, int ys, auto&& body) {
      for (int z = zs; z <= z1; ++z) {
        const double gz = gap(a.z, z), gz2 = gz * gz;
        if (gz2 > cut2) continue;
        for (int y = z == zs ? ys : y0; y <= y1; ++y) {
          const double gy = gap(a.y, y), gyz2 = gz2 + gy * gy;
          if (gyz2 > cut2) continue;
          body((static_cast<std::size_t>(z) * ny + y) * nx, gyz2);
        }
      }
    };
    const auto first = static_cast<std::uint32_t>(i) + 1;
    const Vec3* __restrict xs = pos.data();
    const double* __restrict rs = p.radius.data();
    if (contiguous) {
      // The cells x0..x1 of a row of cells are adjacent in the index order: one run per group. In the
      // group of i, the rows before i's own hold only indices below i and are not visited.
      const std::size_t cyz = g.cell_of[i] / static_cast<std::size_t>(nx);
      const int cz = static_cast<int>(cyz / static_cast<std::size_t>(ny));
      const int cy = static_cast<int>(cyz % static_cast<std::size_t>(ny));
      for (std::size_t base = 0; base < groups * nc; base += nc) {
        const bool own = base == 0;
        const int zs = own ? std::max(z0, cz) : z0;
        const int ys = own && zs == cz ? std::max(y0, cy) : y0;
        rows(zs, ys, [&](std::size_t r, double gyz2) {
          const std::size_t row = base + r;
          int xa = x0, xb = x1;
          while (xa <= xb && gyz2 + gx2(xa) > cut2) ++xa;
          while (xb >= xa && gyz2 + gx2(xb) > cut2) --xb;
          const std::uint32_t k0 = std::max(cell_start[row + xa], first), k1 = cell_start[row + xb + 1];
          if (k0 >= k1) return;
          std::uint32_t* __restrict o = room(out, used + (k1 - k0) + 8);
          std::size_t m = used;
#if STOCKLINE_SEARCH_AVX512
          // Eight candidates at a time, the same operations in the same order as the scalar loop. The
          // arrays are read through local copies of their pointers: the vector store may alias anything,
          // and would make the compiler load the captured pointers again after each store.
          const double *const px = sx, *const py = sy, *const pz = sz, *const pr = sr;
          const __m512d vx = _mm512_set1_pd(xi.x), vy = _mm512_set1_pd(xi.y), vz = _mm512_set1_pd(xi.z);
          const __m512d vr = _mm512_set1_pd(ri);
          __m256i vj = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k0)),
                                        _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
          for (std::uint32_t j = k0; j < k1; j += 8) {
            const __mmask8 lm = k1 - j >= 8 ? __mmask8(0xFF) : static_cast<__mmask8>((1u << (k1 - j)) - 1u);
            const __m512d dx = _mm512_sub_pd(_mm512_maskz_loadu_pd(lm, px + j), vx);
            const __m512d dy = _mm512_sub_pd(_mm512_maskz_loadu_pd(lm, py + j), vy);
            const __m512d dz = _mm512_sub_pd(_mm512_maskz_loadu_pd(lm, pz + j), vz);
            const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                             _mm512_mul_pd(dz, dz));
            const __m512d rr = _mm512_add_pd(vr, _mm512_maskz_loadu_pd(lm, pr + j));
            const __mmask8 keep = _mm512_mask_cmp_pd_mask(lm, d2, _mm512_mul_pd(rr, rr), _CMP_LT_OQ);
            // Compressed in a register and stored whole (a compressing store to memory is slow on some CPUs);
            // the lanes past the kept ones fall in the padding and are overwritten or cut.
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + m), _mm256_maskz_compress_epi32(keep, vj));
            m += static_cast<std::size_t>(__builtin_popcount(keep));
            vj = _mm256_add_epi32(vj, _mm256_set1_epi32(8));
          }
#else
          for (std::uint32_t j = k0; j < k1; ++j) {
            const double rr = ri + rs[j];
            o[m] = j;
            m += norm2(xs[j] - xi) < rr * rr;
          }
#endif
          used = m;
        });
      }
      return;
    }
    rows(z0, y0, [&](std::size_t row, double gyz2) {
      for (int x = x0; x <= x1; ++x) {
        if (gyz2 + gx2(x) > cut2) continue;
        for (std::size_t cc = row + x; cc < groups * nc; cc += nc)
          for (std::uint32_t k = cell_start[cc]; k < cell_start[cc + 1]; ++k) {
            const std::uint32_t j = cell_items[k];
            if (j < first || (frz && (frz[j] & ParticleStore::kFrozen))) continue;
            const double rr = ri + rs[j];
            if (norm2(xs[j] - xi) < rr * rr) {
              room(out, used + 1)[used] = j;
              ++used;
            }
          }
      }
    });
  };
  // Blocks of rows, many per thread, taken dynamically: the cost of a row is its cell search, which the
  // force pass's partition does not weigh (a sparse falling column searches as many cells per particle as
  // the heap, for few pairs), so with one block per thread the thread holding the column waited for
  // nothing else. The blocks are joined in order, so the list does not depend on which thread took which.
  const int nthreads = ni > kParallelMin ? omp_get_max_threads() : 1;
  const int nblocks = nthreads > 1 ? 16 * nthreads : 1;
  std::vector<std::int64_t> bounds(static_cast<std::size_t>(nblocks) + 1);
  for (int t = 0; t <= nblocks; ++t) bounds[static_cast<std::size_t>(t)] = ni * t / nblocks;
  nl.found.resize(static_cast<std::size_t>(nblocks));
  std::vector<std::size_t> found_used(static_cast<std::size_t>(nblocks), 0);
  auto block = [&](int t) { return bounds[static_cast<std::size_t>(t)]; };
  std::uint32_t* row_start = nl.row_start.data();
#pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads)
  for (int t = 0; t < nblocks; ++t) {
    auto& out = nl.found[static_cast<std::size_t>(t)];
    room(out, static_cast<std::size_t>(block(t + 1) - block(t)) * 8);
    std::size_t used = 0;
    for (std::int64_t i = block(t); i < block(t + 1); ++i) {
      const std::size_t b = used;
      visit_row(static_cast<std::size_t>(i), out, used);
      if (!contiguous)
        std::sort(out.begin() + static_cast<std::ptrdiff_t>(b),
                  out.begin() + static_cast<std::ptrdiff_t>(used));
      row_start[i + 1] = static_cast<std::uint32_t>(used - b);
    }
    found_used[static_cast<std::size_t>(t)] = used;
  }
  for (std::size_t i = 0; i < n; ++i) row_start[i + 1] += row_start[i];
  nl.nbr.resize(row_start[n]);
#pragma omp parallel for schedule(static, 1) num_threads(nthreads)
  for (int t = 0; t < nblocks; ++t) {
    const auto& f = nl.found[static_cast<std::size_t>(t)];
    std::copy(f.begin(), f.begin() + static_cast<std::ptrdiff_t>(found_used[static_cast<std::size_t>(t)]),
              nl.nbr.begin() + row_start[block(t)]);
  }
}

// Carry contact history over by stable ids.
void Simulation::Impl::carry_history() {
  const std::size_t n = p.size();
  const std::size_t np = nl.row_start[n];
  detail::with_history(law, [&](auto& L) {
    using LD = std::decay_t<decltype(L)>;
    using State = typename LD::State;
    using Law = typename LD::LawType;
    detail::reserve_ahead(L.pair_state, np);
    L.pair_state.assign(np, State{});
    if (L.carried.empty()) return;
    // Each carried contact looks up its two particles by id and its partner in the (short, sorted) row of
    // the first: one row search per contact instead of a search of all carried contacts per listed pair
    // (that was about a tenth of the step in the pour). Entries for ids no longer present fail the
    // check against p.id, so the map is only ever grown.
    nl.map_ids(p.id);
    auto index = [&](std::uint64_t id) { return nl.index_of(id, p.id); };
    const auto nk = static_cast<std::int64_t>(L.carried.size());
#pragma omp parallel for schedule(static) if (nk > kParallelMin)
    for (std::int64_t c = 0; c < nk; ++c) {
      const auto& [key, state] = L.carried[static_cast<std::size_t>(c)];
      const std::int64_t ia = index(key.a), ib = index(key.b);
      if (ia < 0 || ib < 0) continue;
      const auto i = static_cast<std::uint32_t>(std::min(ia, ib)),
                 j = static_cast<std::uint32_t>(std::max(ia, ib));
      const std::uint32_t* row0 = nl.nbr.data() + nl.row_start[i];
      const std::uint32_t* row1 = nl.nbr.data() + nl.row_start[i + 1];
      // Every listed image of the partner gets the history (rows are sorted by partner, then image).
      for (const std::uint32_t* it = std::lower_bound(row0, row1, j); it != row1 && *it == j; ++it) {
        const auto q = static_cast<std::size_t>(it - nl.nbr.data());
        State st = state;
        if (p.id[i] > p.id[j]) {
          Law::negate(st);
          if (periodic.on && nl.pair_image[q]) detail::rotate_state<Law>(st, periodic, nl.pair_image[q]);
        }
        L.pair_state[q] = st;
        nl.pair_active[q] = 1;
      }
    }
    L.carried.clear();
  });
}

}  // namespace stockline::dem
