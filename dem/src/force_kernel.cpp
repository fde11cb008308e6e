// The force kernel (docs/dem-engine.md, "Force loop"): per thread, the wall contacts and the row of listed
// pairs of each particle in its range, batched so that the contact law runs in a vectorised loop, then
// scattered in collection order; a second pass adds the cross slots, gravity and the second half kick.
// Also the thread partition the pass runs on, set at each neighbour rebuild. This is the only file built
// with -fno-math-errno -fno-trapping-math (dem/CMakeLists.txt).
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include "contact_batch.hpp"
#include "engine.hpp"

namespace stockline::dem {

using detail::ContactBatch;
using detail::evaluate_batch;
using detail::evaluate_wall_batch;
using detail::kBatch;
using detail::kParallelMin;
using detail::kWallSlots;
using detail::LawData;
using detail::WallBatch;
using detail::WallHit;
using detail::WallRuntime;

namespace {

inline std::uint64_t wall_key(std::uint32_t wall, std::uint64_t feature) {
  return (static_cast<std::uint64_t>(wall + 1) << 54) | (feature & ((1ull << 54) - 1));
}

// Partition weights in listed pairs (see partition_work): a particle's own work, and a particle in contact
// with a wall.
constexpr double kParticleWeight = 2.0;
constexpr double kWallWeight = 4.0;

// What every thread of the force pass reads: the particle arrays, the list and its partition, the history
// arrays, the walls. Built once per evaluation.
template <class Law, bool kPeriodic>
struct PassInput {
  using State = typename Law::State;
  LawConstants lc;
  PairParams uniform;  // the pair parameters of every particle pair when all particles have one material
  const PairTable* table;
  double dt_hist;
  const Vec3* __restrict x;
  const Vec3* __restrict v;
  const Vec3* __restrict w;
  const double* __restrict rad;
  const double* __restrict mass;
  const MaterialId* __restrict mat;
  const std::uint32_t* __restrict rs;
  const std::uint32_t* __restrict nb;
  const std::uint32_t* __restrict xrs;
  std::uint8_t* __restrict act;
  Vec3* __restrict pf;
  Vec3* __restrict ptj;
  Vec3* __restrict fo;  // p.f, p.t: rebuilt here (the first half kick of this step has already used them)
  Vec3* __restrict to;
  State* __restrict pst = nullptr;
  const std::int8_t* __restrict img;
  detail::Periodic per;
  const std::uint8_t* __restrict frozen = nullptr;  // p.flags with the active set on, else null
  std::int64_t rows_end = 0;  // beyond: frozen particles with empty rows (Impl::pass_end)
  // With a valid frozen tail (ThreadPartition::tail_from == rows_end): its particles that can receive a
  // force, ascending; the rest of the tail is neither zeroed nor summed.
  const std::uint32_t* tail = nullptr;
  std::size_t ntail = 0;
  std::size_t nwalls;
  const WallRuntime* walls;
  std::uint64_t* wkey = nullptr;
  State* wst = nullptr;
};

// One thread's share of pass 1: its batches, the wall history of the particle being collected and its sums.
// kUniform: all particles have one material, so every pair has in.uniform and the batch lanes carry no
// parameters (on the one-material settled heap, 1 thread, that copy was about 5 % of the step).
template <class Law, bool kPeriodic, bool kUniform>
struct ThreadPass {
  using State = typename Law::State;
  static constexpr bool kState = Law::kHasState;
  const PassInput<Law, kPeriodic>& in;
  std::uint32_t hi = 0;  // end of this thread's range: a partner below it is local
  bool serial = false;   // one thread does every particle (no cross slots)
  std::size_t contacts = 0, wall_contacts = 0;
  double max_ratio = 0.0, e_el = 0.0;
  // Per-thread scratch, outside the particle loop: value-initialising these arrays once per particle and
  // step cost more than the wall contacts themselves (profiled: ~50 % of the step in a falling column).
  std::uint64_t old_key[kWallSlots];
  State old_state[kWallSlots];
  WallHit hits[detail::kMaxHitsPerWall];
  ContactBatch<Law> B;
  WallBatch<Law> W;
  // The particle whose wall contacts are being collected: its old history is read in place, and copied out
  // only when a flush in the middle of its contacts is about to write its new slots over it.
  int old_n = 0;
  const State* old_src = nullptr;

  explicit ThreadPass(const PassInput<Law, kPeriodic>& input) : in(input) {}

  // The wall contacts: force and torque to p.f[i], the new history to the slot chosen at collection.
  void flush_walls() {
    if constexpr (kState) {
      if (old_n > 0 && old_src != old_state) {
        std::copy(old_src, old_src + old_n, old_state);
        old_src = old_state;
      }
    }
    evaluate_wall_batch<Law>(W, in.lc, in.dt_hist);
    for (int c = 0; c < W.m; ++c) {
      const std::uint32_t ii = W.i[c];
      in.fo[ii] += Vec3{W.fx[c], W.fy[c], W.fz[c]};
      in.to[ii] += Vec3{W.tix[c], W.tiy[c], W.tiz[c]};
      e_el += W.e_el[c];
      if constexpr (kState) {
        if (W.slot[c] >= 0) W.get_state(c, in.wst[W.slot[c]]);
      }
    }
    wall_contacts += static_cast<std::size_t>(W.m);
    W.m = 0;
  }

  // Evaluate the collected contacts and scatter them in collection order: i's share to p.f[i], j's share to
  // p.f[j] when j is in this range, else to the pair's cross slot.
  void flush() {
    evaluate_batch<Law, kUniform>(B, in.lc, in.dt_hist, in.uniform);
    for (int c = 0; c < B.m; ++c) {
      const std::uint32_t ii = B.i[c], jj = B.j[c];
      const Vec3 f{B.fx[c], B.fy[c], B.fz[c]};
      in.fo[ii] += f;
      in.to[ii] += Vec3{B.tix[c], B.tiy[c], B.tiz[c]};
      // j (or its image, which got -force and torque_j) receives them rotated back to the particle.
      Vec3 fj = f, tj{B.tjx[c], B.tjy[c], B.tjz[c]};
      if constexpr (kPeriodic) {
        if (const int k = B.img[c]) {
          fj = in.per.rot(-k, fj);
          tj = in.per.rot(-k, tj);
        }
      }
      if (B.local[c]) {
        in.fo[jj] -= fj;
        in.to[jj] += tj;
      } else {
        in.pf[B.slot[c]] = fj;
        in.ptj[B.slot[c]] = tj;
      }
      if constexpr (kState) B.get_state(c, in.pst[B.q[c]]);
      e_el += B.e_el[c];
      max_ratio = std::max(max_ratio, B.ratio[c]);
    }
    contacts += static_cast<std::size_t>(B.m);
    B.m = 0;
  }

  // The wall contacts of particle i into the wall batch, each with its history slot.
  [[gnu::always_inline]] inline void collect_walls(std::int64_t i, const Vec3& xi, const Vec3& vi,
                                                   const Vec3& wi, double ri, double mi, MaterialId ma) {
    int nslots = 0;
    // Slots are packed from 0, so an empty first slot means no wall history to look up or clear. The old
    // keys are copied out, since the new ones are written as the contacts are collected.
    old_n = 0;
    if constexpr (kState) {
      old_src = in.wst + i * kWallSlots;
      if (in.wkey[i * kWallSlots] != 0)
        for (; old_n < kWallSlots && in.wkey[i * kWallSlots + old_n] != 0; ++old_n)
          old_key[old_n] = in.wkey[i * kWallSlots + old_n];
    }
    for (std::size_t wn = 0; wn < in.nwalls; ++wn) {
      const WallRuntime& wr = in.walls[wn];
      if (!wr.enabled) continue;
      const Vec3 xb = wr.identity ? xi : wr.rot_t * (xi - wr.pose.shift);
      const int nh = detail::wall_hits(wr.spec.shape, wr.accel.get(), xb, ri, hits);
      if (nh == 0) continue;
      const PairParams& pp = (*in.table)(ma, wr.spec.material);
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
          W.put_state(c, st);
          if (nslots < kWallSlots) {
            in.wkey[i * kWallSlots + nslots] = key;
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
        in.wkey[i * kWallSlots + sl] = 0;
        in.wst[i * kWallSlots + sl] = State{};
      }
      old_n = 0;
    }
  }

  // The row of particle i in chunks that fit the batch. First the distance test over the chunk, written
  // without a branch on its outcome (in a settled packing about half the listed pairs touch, so that branch
  // is a coin toss): every pair's geometry goes into the next lane, and the lane is kept only if the pair
  // touches. Then the kept lanes are filled in.
  [[gnu::always_inline]] inline void collect_row(std::int64_t i, const Vec3& xi, const Vec3& vi,
                                                 const Vec3& wi, double ri, double mi, MaterialId ma) {
    std::uint32_t slot = serial ? 0u : in.xrs[i];
    for (std::uint32_t q = in.rs[i], qe = in.rs[i + 1]; q < qe;) {
      if (B.m == kBatch) flush();
      const std::uint32_t q_end = std::min<std::uint32_t>(qe, q + static_cast<std::uint32_t>(kBatch - B.m));
      const int c0 = B.m;
      int c = c0;
      for (; q < q_end; ++q) {
        const std::uint32_t j = in.nb[q];
        const bool local = j < hi;
        Vec3 xj = in.x[j];
        int k = 0;
        if constexpr (kPeriodic) {
          k = in.img[q];
          if (k) xj = in.per.rot(k, xj);
        }
        const Vec3 d = xi - xj;
        const double rj = in.rad[j];
        const double rsum = ri + rj;
        const double dist2 = norm2(d);
        const bool touch = dist2 < rsum * rsum;
        B.q[c] = q, B.j[c] = j;
        B.img[c] = static_cast<std::int8_t>(k);
        B.local[c] = local;
        B.slot[c] = slot;
        B.dx[c] = d.x, B.dy[c] = d.y, B.dz[c] = d.z, B.dist2[c] = dist2, B.rj[c] = rj;
        if constexpr (kState) {
          if (in.act[q] & !touch) in.pst[q] = State{};
        }
        in.act[q] = touch;
        if (!local & !touch) {
          in.pf[slot] = Vec3{};
          in.ptj[slot] = Vec3{};
        }
        slot += !local;
        c += touch;
      }
      for (int l = c0; l < c; ++l) {
        const std::uint32_t j = B.j[l], qq = B.q[l];
        B.i[l] = static_cast<std::uint32_t>(i);
        B.ri[l] = ri, B.mi[l] = mi, B.mj[l] = in.mass[j];
        const int k = B.img[l];
        const Vec3 vr = vi - (kPeriodic && k ? in.per.rot(k, in.v[j]) : in.v[j]);
        const Vec3 wj = kPeriodic && k ? in.per.rot(k, in.w[j]) : in.w[j];
        B.put_kinematics(l, vr, wi, wj);
        if constexpr (!kUniform) B.put_params(l, (*in.table)(ma, in.mat[j]));
        if constexpr (kState) B.put_state(l, in.pst[qq]);
      }
      B.m = c;
    }
  }

  // Pass 1 over the particles [i_lo, i_hi) in order: its wall contacts, then its row of pairs. The i-side
  // sums stay in registers; the j-side force goes straight to p.f[j] when j is in this range (it is summed
  // there in row order, so the result does not depend on timing), else to the pair's cross slot.
  void run(std::int64_t i_lo, std::int64_t i_hi) {
    hi = static_cast<std::uint32_t>(i_hi);
    if (in.tail) {
      for (std::int64_t i = i_lo, ie = std::min(i_hi, in.rows_end); i < ie; ++i)
        in.fo[i] = Vec3{}, in.to[i] = Vec3{};
      const std::uint32_t* t0 =
          std::lower_bound(in.tail, in.tail + in.ntail, static_cast<std::uint32_t>(i_lo));
      for (const std::uint32_t* t = t0; t < in.tail + in.ntail && *t < hi; ++t)
        in.fo[*t] = Vec3{}, in.to[*t] = Vec3{};
    } else {
      for (std::int64_t i = i_lo; i < i_hi; ++i) in.fo[i] = Vec3{}, in.to[i] = Vec3{};
    }
    for (std::int64_t i = i_lo, ie = std::min(i_hi, in.rows_end); i < ie; ++i) {
      const Vec3 xi = in.x[i], vi = in.v[i], wi = in.w[i];
      const double ri = in.rad[i], mi = in.mass[i];
      const MaterialId ma = in.mat[i];
      // A frozen particle does not move: its wall contacts are not evaluated and their history stays as
      // it is (a moving wall wakes it, active_set.cpp).
      if (in.nwalls && !(in.frozen && (in.frozen[i] & ParticleStore::kFrozen)))
        collect_walls(i, xi, vi, wi, ri, mi, ma);
      collect_row(i, xi, vi, wi, ri, mi, ma);
    }
    flush();
    flush_walls();
  }
};

// Pass 2 of the force evaluation, per particle: the cross slots where it is the second particle (in slot
// order), gravity, and the second half kick.
struct Pass2 {
  Vec3 g;
  double h;  // half the time step
  bool kick;
  const std::uint32_t* xcs;
  const std::uint32_t* xsl;
  Vec3* fo;
  Vec3* to;
  const Vec3* pf;
  const Vec3* ptj;
  const double* mass;
  Vec3* vo;
  Vec3* wo;
  const double* im;
  const double* ii;
};

// With the active set, what pass 2 also needs: a frozen particle gets no kick, and the force of its active
// partners (gravity left out) above the threshold marks it to wake (apply_wakes, after the pass). With a
// frozen tail only [0, rows_end) and the tail's touched particles are visited: k beyond rows_end indexes
// the touched list.
struct Pass2Active {
  const std::uint8_t* flags;
  std::uint8_t* mark;  // null: no marks kept
  double wake2;
  const std::uint32_t* tail;  // null: no frozen tail
  std::int64_t rows_end;
};

// Which particles of a range pass2_range does: all, those that receive no cross slot, those that do, or
// (kActive) all, with the active set's rules.
enum class Pass2Set { kAll, kNoCross, kCross, kActive };

// Pass 2 over the particles (kActive: the visits) [lo, hi); true when a frozen particle was marked to wake.
template <Pass2Set kSet>
bool pass2_range(const Pass2& P, std::int64_t lo, std::int64_t hi, bool gather,
                 const Pass2Active* A = nullptr) {
  const Vec3 g = P.g;
  const double h = P.h;
  const std::uint32_t* __restrict xcs = P.xcs;
  const std::uint32_t* __restrict xsl = P.xsl;
  Vec3* __restrict fo = P.fo;
  Vec3* __restrict to = P.to;
  const Vec3* __restrict pf = P.pf;
  const Vec3* __restrict ptj = P.ptj;
  const double* __restrict mass = P.mass;
  Vec3* __restrict vo = P.vo;
  Vec3* __restrict wo = P.wo;
  const double* __restrict im = P.im;
  const double* __restrict ii = P.ii;
  const bool kick = P.kick;
  constexpr bool kAct = kSet == Pass2Set::kActive;
  const std::uint8_t* __restrict fl = kAct ? A->flags : nullptr;
  std::uint8_t* __restrict mark = kAct ? A->mark : nullptr;
  const double wake2 = kAct ? A->wake2 : 0.0;
  const std::uint32_t* __restrict tt = kAct ? A->tail : nullptr;
  const std::int64_t re = kAct ? A->rows_end : 0;
  bool any_wake = false;
  for (std::int64_t k = lo; k < hi; ++k) {
    std::int64_t i = k;
    bool fz = false;
    if constexpr (kSet == Pass2Set::kNoCross) {
      if (xcs[i] != xcs[i + 1]) continue;
    } else if constexpr (kSet == Pass2Set::kCross) {
      if (xcs[i] == xcs[i + 1]) continue;
    } else if constexpr (kAct) {
      if (tt && k >= re) i = static_cast<std::int64_t>(tt[k - re]);
      fz = (fl[i] & ParticleStore::kFrozen) != 0;
    }
    Vec3 F = fz ? fo[i] : fo[i] + g * mass[i], T = to[i];
    if (kSet != Pass2Set::kNoCross && gather)
      for (std::uint32_t c = xcs[i]; c < xcs[i + 1]; ++c) {
        F -= pf[xsl[c]];
        T += ptj[xsl[c]];
      }
    if (kAct && fz) {
      if (mark && norm2(F) > wake2) {
        mark[i] = 1;
        any_wake = true;
      }
      fo[i] = F + g * mass[i];
      to[i] = T;
      continue;
    }
    fo[i] = F;
    to[i] = T;
    if (kick) {
      vo[i] += F * (h * im[i]);
      wo[i] += T * (h * ii[i]);
    }
  }
  return any_wake;
}

// Pass 2 of thread tid right after its pass 1 (force_kernel): it marks its pass 1 done, finishes the
// particles of [lo, hi) that receive no cross slot, then waits for the lower threads' pass 1 and finishes
// the others.
[[gnu::noinline]] void pass2_fused(const Pass2& P, std::atomic<std::uint8_t>* pass1_done, int tid,
                                   std::int64_t lo, std::int64_t hi) {
  pass1_done[tid].store(1, std::memory_order_release);
  pass2_range<Pass2Set::kNoCross>(P, lo, hi, true);
  if (P.xcs[hi] == P.xcs[lo]) return;
  for (int u = 0; u < tid; ++u)
    for (int spins = 0; !pass1_done[u].load(std::memory_order_acquire); ++spins)
      if (spins > 1000) std::this_thread::yield();
  pass2_range<Pass2Set::kCross>(P, lo, hi, true);
}

template <class Law, bool kPeriodic, bool kUniform>
void force_kernel(Simulation::Impl& s, LawData<Law>& L, double dt_hist, bool kick) {
  ParticleStore& p = s.p;
  const auto n = static_cast<std::int64_t>(p.size());
  PassInput<Law, kPeriodic> in{};
  in.lc = s.settings.law;
  in.table = &s.table;
  if constexpr (kUniform) in.uniform = s.table(p.material[0], p.material[0]);
  in.dt_hist = dt_hist;
  in.x = p.x.data(), in.v = p.v.data(), in.w = p.w.data();
  in.rad = p.radius.data(), in.mass = p.mass.data(), in.mat = p.material.data();
  in.rs = s.nl.row_start.data(), in.nb = s.nl.nbr.data(), in.act = s.nl.pair_active.data();
  in.xrs = s.part.xrow_start.data(), in.pf = s.part.pair_f.data(), in.ptj = s.part.pair_tj.data();
  in.fo = p.f.data(), in.to = p.t.data();
  if constexpr (Law::kHasState) {
    in.pst = L.pair_state.data();
    in.wkey = L.wall_key.data();
    in.wst = L.wall_state.data();
  }
  in.img = kPeriodic ? s.nl.pair_image.data() : nullptr;
  in.per = s.periodic;
  if (s.active.on) in.frozen = p.flags.data();
  in.rows_end = static_cast<std::int64_t>(s.pass_end());
  const bool tail = s.frozen_tail_valid();
  if (tail) in.tail = s.part.tail_touched.data(), in.ntail = s.part.tail_touched.size();
  in.nwalls = s.walls.size();
  in.walls = s.walls.data();

  const std::vector<std::int64_t>& ranges = s.part.ranges;
  const int team = static_cast<int>(ranges.size()) - 1 > 0 ? static_cast<int>(ranges.size()) - 1 : 1;
  const bool part_fits = static_cast<int>(ranges.size()) == team + 1 && ranges.back() == n &&
                         s.part.xrow_start.size() == static_cast<std::size_t>(n) + 1;
  // Set when the runtime gave the region fewer threads than the partition has ranges: one thread then does
  // every particle, with no cross pairs (and the gather below is skipped).
  bool serial = false;
  std::size_t contacts = 0, wall_contacts = 0;
  double max_ratio = 0.0, e_el = 0.0;

  // Pass 2 (pass2_range) on the particles' arrays.
  const Pass2 P2{s.settings.gravity,      0.5 * s.dt,          kick,       s.part.xcol_start.data(),
                 s.part.xcol_slot.data(), p.f.data(),          p.t.data(), s.part.pair_f.data(),
                 s.part.pair_tj.data(),   p.mass.data(),       p.v.data(), p.w.data(),
                 p.inv_mass.data(),       p.inv_inertia.data()};

  // Without the active set pass 2 runs in the same region, on pass 1's ranges, with no barrier between the
  // passes. A particle's forces are complete when its own thread has finished pass 1, except for its cross
  // slots, which only lower ranges write (rows list j > i). So each thread finishes at once the particles
  // of its range that receive no cross slot (no other thread reads them in pass 1: a partner in another
  // range is a receiver), then waits for the lower threads' pass 1 and does its receivers. Thread 0 never
  // waits. Every particle gets the same operations as in a separate pass, so the result is the same.
  const bool fuse = !s.active.on && part_fits && team > 1;
  std::vector<std::atomic<std::uint8_t>> pass1_done(fuse ? static_cast<std::size_t>(team) : 0);
  for (auto& d : pass1_done) d.store(0, std::memory_order_relaxed);
  bool fused = false;
#pragma omp parallel num_threads(team) reduction(+ : contacts, wall_contacts, e_el) reduction(max : max_ratio) if (n > kParallelMin)
  {
    const int nt = omp_get_num_threads(), tid = omp_get_thread_num();
    std::int64_t i_lo = 0, i_hi = 0;
    if (part_fits && nt == team) {
      i_lo = ranges[static_cast<std::size_t>(tid)];
      i_hi = ranges[static_cast<std::size_t>(tid) + 1];
    } else if (tid == 0) {
      i_lo = 0, i_hi = n;
      serial = true;
    }
    ThreadPass<Law, kPeriodic, kUniform> t(in);
    t.serial = serial && tid == 0;
    t.run(i_lo, i_hi);
    contacts += t.contacts;
    wall_contacts += t.wall_contacts;
    e_el += t.e_el;
    max_ratio = std::max(max_ratio, t.max_ratio);
    if (fuse && nt == team) {
      if (tid == 0) fused = true;
      pass2_fused(P2, pass1_done.data(), tid, i_lo, i_hi);
    }
  }

  // The range of thread tid of nt in pass 2 without the active set: its partition range (the particles of
  // its pass 1, whose data is in its core's cache: 6-8 % off the 2-thread pour), or everything on thread 0
  // when the runtime gave fewer threads than the partition has ranges.
  auto range_of = [&](int tid, int nt) -> std::pair<std::int64_t, std::int64_t> {
    if (part_fits && nt == team)
      return {ranges[static_cast<std::size_t>(tid)], ranges[static_cast<std::size_t>(tid) + 1]};
    return tid == 0 ? std::pair<std::int64_t, std::int64_t>{0, n}
                    : std::pair<std::int64_t, std::int64_t>{0, 0};
  };
  const bool gather = !serial && part_fits;
  if (s.active.on) {
    // Static chunks here, not the partition's ranges: the partition gives the frozen tail (its touched
    // particles and the drift's nothing) to the last thread, which made 2 threads 5 % slower on the quarter.
    // Every particle is done on its own, so the split does not matter.
    const bool marks = s.active.wake_mark.size() == static_cast<std::size_t>(n);
    const Pass2Active A{p.flags.data(), marks ? s.active.wake_mark.data() : nullptr, s.active.wake_force2,
                        tail ? in.tail : nullptr, in.rows_end};
    const std::int64_t ne = tail ? in.rows_end + static_cast<std::int64_t>(in.ntail) : n;
    bool any_wake = false;
#pragma omp parallel num_threads(team) reduction(|| : any_wake) if (n > kParallelMin)
    {
      const std::int64_t nt = omp_get_num_threads(), tid = omp_get_thread_num();
      const std::int64_t q = ne / nt, r = ne % nt;
      const std::int64_t lo = tid * q + std::min(tid, r), hi = lo + q + (tid < r ? 1 : 0);
      any_wake = pass2_range<Pass2Set::kActive>(P2, lo, hi, gather, &A);
    }
    s.active.wake_pending = any_wake;
  } else if (!fused) {
#pragma omp parallel num_threads(team) if (n > kParallelMin)
    {
      const auto [lo, hi] = range_of(omp_get_thread_num(), omp_get_num_threads());
      pass2_range<Pass2Set::kAll>(P2, lo, hi, gather);
    }
  }
  s.last.contacts = contacts;
  s.last.wall_contacts = wall_contacts;
  s.last.max_overlap = max_ratio;
  s.last.elastic_energy = e_el;
}

}  // namespace

void Simulation::Impl::evaluate_forces(double dt_hist, bool kick) {
  // One material for all particles: found at the rebuild, or here when the particles changed since (a scan
  // of 2 bytes per particle; at every step it was 7 % of a mostly frozen 60 000-particle bed's step).
  const bool uniform = part.uniform_size == p.size() ? part.uniform : all_one_material();
  std::visit(
      [&](auto& L) {
        using Law = typename std::decay_t<decltype(L)>::LawType;
        if (periodic.on) {
          if (uniform)
            force_kernel<Law, true, true>(*this, L, dt_hist, kick);
          else
            force_kernel<Law, true, false>(*this, L, dt_hist, kick);
        } else {
          if (uniform)
            force_kernel<Law, false, true>(*this, L, dt_hist, kick);
          else
            force_kernel<Law, false, false>(*this, L, dt_hist, kick);
        }
      },
      law);
  if (active.wake_pending) apply_wakes();
  if (active.on && last.max_overlap > settings.active_set.wake_overlap_ratio) wake_overlapped();
}

// Work partition for the particle loops: one contiguous range per thread, with equal shares of work rather
// than equal counts: in cell order a dense heap and a falling stream would otherwise land on different
// threads. Contiguous ranges keep a particle's partners mostly on its own core (interleaved chunks of 128
// made 2 threads no faster than 1: measured). Then the cross pairs of that partition.
void Simulation::Impl::partition_work() {
  const std::size_t n = p.size();
  const auto ni = static_cast<std::int64_t>(n);
  const std::vector<std::uint32_t>& row_start = nl.row_start;
  const std::vector<std::uint32_t>& nbr = nl.nbr;
  std::vector<std::int64_t>& ranges = part.ranges;
  {
    const int T = ni > kParallelMin ? omp_get_max_threads() : 1;
    ranges.assign(static_cast<std::size_t>(T) + 1, ni);
    ranges[0] = 0;
    // The work of a particle in a step is its row (the partner's share is scattered by the row's owner),
    // its wall contacts, and its own share of both passes and of the drift, which run on these ranges too;
    // a particle with wall history (in contact at the last step) counts kWallWeight pairs more. On a heap
    // the particles on the floor come first in cell order: left out, they all fell to thread 0. The weights
    // were set from the wall time of 2 threads on the early pour and the settled heap together
    // (docs/benchmarks-dem.md, "Session 10").
    const std::uint64_t* wkey = nullptr;
    detail::with_history(law, [&](auto& L) {
      if (L.wall_key.size() == n * kWallSlots) wkey = L.wall_key.data();
    });
    // The active set's frozen tail (beyond pass_end: empty rows, no walls) costs next to nothing in this
    // pass: weighted as a particle, a large frozen bed took most of the second thread's share.
    const std::size_t tail = active.on && n == active.end_of_size ? pass_end() : n;
    auto weight = [&](std::size_t i) {
      if (i >= tail) return 0.0;
      return kParticleWeight + (row_start[i + 1] - row_start[i]) +
             (wkey && wkey[i * kWallSlots] != 0 ? kWallWeight : 0.0);
    };
    double total = 0.0;
    if (T > 1)
      for (std::size_t i = 0; i < n; ++i) total += weight(i);
    double acc = 0.0;
    int t = 1;
    for (std::size_t i = 0; i < n && t < T; ++i) {
      acc += weight(i);
      while (t < T && acc >= total * t / T)
        ranges[static_cast<std::size_t>(t++)] = static_cast<std::int64_t>(i) + 1;
    }
  }
  // Cross pairs of that partition (rows sorted by j > i: those with j at or beyond the end of i's range),
  // numbered in pair order, and for each particle the slots where it is the second particle.
  part.xrow_start.assign(n + 1, 0);
  std::vector<std::uint32_t> partner;  // second particle of each slot
  std::size_t t = 0;
  // One range: no cross pairs (every partner is local).
  for (std::size_t i = 0; i < n && ranges.size() > 2; ++i) {
    while (static_cast<std::int64_t>(i) >= ranges[t + 1]) ++t;
    const auto hi = static_cast<std::uint32_t>(ranges[t + 1]);
    part.xrow_start[i] = static_cast<std::uint32_t>(partner.size());
    for (std::uint32_t q = row_start[i]; q < row_start[i + 1]; ++q)
      if (nbr[q] >= hi) partner.push_back(nbr[q]);
  }
  part.xrow_start[n] = static_cast<std::uint32_t>(partner.size());
  detail::transpose(partner, n, part.xcol_start, part.xcol_slot);
  part.pair_f.resize(partner.size());
  part.pair_tj.resize(partner.size());
  set_frozen_tail();
  part.uniform = all_one_material();
  part.uniform_size = n;
}

bool Simulation::Impl::all_one_material() const {
  const MaterialId* mat = p.material.data();
  const std::size_t n = p.size();
  bool uniform = n > 0;
  for (std::size_t i = 1; i < n; ++i) uniform &= mat[i] == mat[0];
  return uniform;
}

// The frozen tail of the force pass (ThreadPartition::tail_touched): the particles from pass_end() on that
// are some row's partner. The others get now what the pass would give them at every step, their weight
// and no torque (0 + g m, the same arithmetic), and are skipped until the next rebuild.
void Simulation::Impl::set_frozen_tail() {
  const std::size_t n = p.size();
  part.tail_from = static_cast<std::size_t>(-1);
  part.tail_touched.clear();
  if (!active.on || n != active.end_of_size) return;
  const std::size_t pe = pass_end();
  if (pe >= n) return;
  std::vector<std::uint8_t> listed(n - pe, 0);
  const std::size_t np = nl.row_start.size() == n + 1 ? nl.row_start[n] : 0;
  for (std::size_t q = 0; q < np; ++q)
    if (const std::uint32_t j = nl.nbr[q]; j >= pe && j < n) listed[j - pe] = 1;
  const Vec3 g = settings.gravity;
  for (std::size_t i = pe; i < n; ++i) {
    if (listed[i - pe]) {
      part.tail_touched.push_back(static_cast<std::uint32_t>(i));
    } else {
      p.f[i] = Vec3{} + g * p.mass[i];
      p.t[i] = Vec3{};
    }
  }
  part.tail_from = pe;
  part.tail_size = n;
}

}  // namespace stockline::dem
