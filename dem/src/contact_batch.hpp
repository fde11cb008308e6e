#pragma once
// Internal to force_kernel.cpp (built with its compile flags): the batches of contacts the force kernel
// collects and the vectorised loops that run the contact law over them.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "stockline/dem/contact_law.hpp"

namespace stockline::dem::detail {

// Particle-particle contacts of a thread's rows, collected so that the law runs over many contacts in one
// vectorisable loop (structure of arrays), then scattered in collection order. A particle's force is summed
// in the order of the flushes of this batch and of the wall batch below, which the batch size fixes: the sums
// do not depend on timing (but a different kBatch changes them at round-off). Measured on the settled 20
// 000-particle heap (docs/benchmarks-dem.md): the per-contact law is a chain of square roots and divisions,
// which one contact at a time leaves mostly idle.
inline constexpr int kBatch = 64;

// What the pair and the wall batches share: the kinematics a lane feeds the law, the parameters and the
// history of the law (one row of lanes per PairParams member in Law::kParams and per double of its
// history, as its policies declare them), and the results both scatter.
template <class Law>
struct alignas(64) BatchLanes {
  using State = typename Law::State;
  static constexpr int kParamRows = static_cast<int>(Law::kParams.size());
  static constexpr int kStateRows = Law::kStateDoubles > 0 ? Law::kStateDoubles : 1;
  int m = 0;
  alignas(64) double vx[kBatch], vy[kBatch], vz[kBatch];
  alignas(64) double wix[kBatch], wiy[kBatch], wiz[kBatch], wjx[kBatch], wjy[kBatch], wjz[kBatch];
  alignas(64) double par[kParamRows][kBatch];
  alignas(64) double hist[kStateRows][kBatch];
  alignas(64) double fx[kBatch], fy[kBatch], fz[kBatch], tix[kBatch], tiy[kBatch], tiz[kBatch], e_el[kBatch];

  // Filling a lane (collection) and reading its history back (scatter).
  void put_kinematics(int c, const Vec3& v_rel, const Vec3& w_i, const Vec3& w_j) {
    vx[c] = v_rel.x, vy[c] = v_rel.y, vz[c] = v_rel.z;
    wix[c] = w_i.x, wiy[c] = w_i.y, wiz[c] = w_i.z;
    wjx[c] = w_j.x, wjy[c] = w_j.y, wjz[c] = w_j.z;
  }
  void put_params(int c, const PairParams& pp) { put_params(c, pp, std::make_index_sequence<kParamRows>{}); }
  [[gnu::always_inline]] void get_params(int c, PairParams& pp) const {
    get_params(c, pp, std::make_index_sequence<kParamRows>{});
  }
  [[gnu::always_inline]] void put_state(int c, const State& st) {
    if constexpr (Law::kStateDoubles > 0) {
      double b[Law::kStateDoubles];
      Law::pack(st, b);
      for (int k = 0; k < Law::kStateDoubles; ++k) hist[k][c] = b[k];
    }
  }
  [[gnu::always_inline]] void get_state(int c, State& st) const {
    if constexpr (Law::kStateDoubles > 0) {
      double b[Law::kStateDoubles];
      for (int k = 0; k < Law::kStateDoubles; ++k) b[k] = hist[k][c];
      Law::unpack(b, st);
    }
  }

 private:
  template <std::size_t... K>
  [[gnu::always_inline]] void put_params(int c, const PairParams& pp, std::index_sequence<K...>) {
    ((par[K][c] = pp.*(Law::kParams[K])), ...);
  }
  template <std::size_t... K>
  [[gnu::always_inline]] void get_params(int c, PairParams& pp, std::index_sequence<K...>) const {
    ((pp.*(Law::kParams[K]) = par[K][c]), ...);
  }
};

// One lane through the law (inside the vectorised loops below): the shared inputs are read from the lane,
// the geometry (n, overlap, effective radius and mass, arms, rolling inertia) is already in `in`.
// kUniform: every lane has the parameters `u` (one particle material), which are then not copied into lanes.
template <class Law, bool kUniform = false>
[[gnu::always_inline]] inline void evaluate_lane(BatchLanes<Law>& b, int k, ContactInput& in,
                                                 const LawConstants& lc, double dt, ContactOutput& out,
                                                 const PairParams& u) {
  in.v_rel = {b.vx[k], b.vy[k], b.vz[k]};
  in.w_i = {b.wix[k], b.wiy[k], b.wiz[k]};
  in.w_j = {b.wjx[k], b.wjy[k], b.wjz[k]};
  PairParams pp;
  if constexpr (kUniform)
    pp = u;
  else
    b.get_params(k, pp);
  typename Law::State st{};
  b.get_state(k, st);
  Law::evaluate(pp, lc, in, dt, st, out);
  b.fx[k] = out.force.x, b.fy[k] = out.force.y, b.fz[k] = out.force.z;
  b.tix[k] = out.torque_i.x, b.tiy[k] = out.torque_i.y, b.tiz[k] = out.torque_i.z;
  b.e_el[k] = out.elastic_energy;
  b.put_state(k, st);
}

template <class Law>
struct alignas(64) ContactBatch : BatchLanes<Law> {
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
template <class Law>
struct alignas(64) WallBatch : BatchLanes<Law> {
  std::uint32_t i[kBatch];
  std::int32_t slot[kBatch];  // index into the wall-history arrays, -1: not kept (all slots taken)
  alignas(64) double nx[kBatch], ny[kBatch], nz[kBatch], overlap[kBatch], ri[kBatch], mi[kBatch];
};

template <class Law>
[[gnu::noinline]] void evaluate_wall_batch(WallBatch<Law>& b, const LawConstants& lc, double dt) {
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
    if constexpr (Law::kRollingInertia) in.inertia_r = 1.4 * mi * ri * ri;
    ContactOutput out;
    evaluate_lane<Law>(b, k, in, lc, dt, out, PairParams{});
  }
}

// The law over a batch: the same arithmetic as one contact at a time (Law::evaluate, branch-free), lane by
// lane. Kept out of line: inlined into the force kernel, GCC 12 no longer vectorises the loop. kUniform: the
// lanes have no parameter rows filled, every contact has `u`.
template <class Law, bool kUniform = false>
[[gnu::noinline]] void evaluate_batch(ContactBatch<Law>& b, const LawConstants& lc, double dt,
                                      const PairParams& u) {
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
    if constexpr (Law::kRollingInertia) {
      const double a = 1.4 * mi * ri * ri, c = 1.4 * mj * rj * rj;
      in.inertia_r = a * c / (a + c);
    }
    ContactOutput out;
    evaluate_lane<Law, kUniform>(b, k, in, lc, dt, out, u);
    b.tjx[k] = out.torque_j.x, b.tjy[k] = out.torque_j.y, b.tjz[k] = out.torque_j.z;
    b.ratio[k] = in.overlap / std::min(ri, rj);
  }
}

}  // namespace stockline::dem::detail
