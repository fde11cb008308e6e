#pragma once
// Spherical particles as a structure of arrays. The array index of a particle changes when the store is
// re-sorted for memory locality (cell order) or compacted after removals; the stable `id` never changes
// and is what contact history, checkpoints and user code should hold on to.
#include <cstdint>
#include <utility>
#include <vector>

#include "stockline/dem/material.hpp"
#include "stockline/dem/vec3.hpp"

namespace stockline::dem {

using ParticleId = std::uint64_t;

// A particle to add. Mass and inertia follow from radius and the material density.
struct ParticleInit {
  Vec3 x;               // position, m
  Vec3 v;               // velocity, m/s
  Vec3 w;               // angular velocity, rad/s
  double radius = 0.0;  // m (> 0)
  MaterialId material = 0;
  bool fixed = false;  // fixed particles never move (e.g. a rough floor of frozen spheres)
};

class ParticleStore {
 public:
  // kFrozen: held by the active set (not integrated; SimulationSettings::active_set).
  enum Flag : std::uint8_t { kFixed = 1, kRemove = 2, kFrozen = 4 };

  std::size_t size() const { return id.size(); }
  bool empty() const { return id.empty(); }
  void reserve(std::size_t n);
  // Append a particle; returns its stable id. density in kg/m3.
  ParticleId add(const ParticleInit& p, double density_kg_per_m3);
  // Reorder every array: new index k holds old index order[k]. `order` is a permutation of 0..size-1, or an
  // increasing list of the indices to keep (a removal). In place: a permutation is applied along its
  // cycles, so no second copy of the arrays is held (a gather into kept buffers cost 70 bytes per particle
  // here and as much again in every other per-particle array re-sorted with it).
  void permute(const std::vector<std::uint32_t>& order);
  // The reordering of the last permute() applied to another per-particle array with `stride` elements per
  // particle (a.size() == stride * the size before that permute()), in place.
  template <class T>
  void permute_like(std::vector<T>& a, std::size_t stride = 1) const;
  // Remove every particle flagged kRemove, keeping the order of the others. Returns the number removed.
  std::size_t compact();
  // Array index of a stable id (linear search, O(n): for tests and occasional use), or -1.
  std::int64_t index_of(ParticleId pid) const;

  double kinetic_energy() const;  // translational + rotational, J
  double total_mass() const;      // kg

  // The arrays (SI units). Forces/torques hold the values of the last force evaluation.
  std::vector<Vec3> x;              // position, m
  std::vector<Vec3> v;              // velocity, m/s
  std::vector<Vec3> w;              // angular velocity, rad/s
  std::vector<Vec3> f;              // total force, N
  std::vector<Vec3> t;              // total torque, N m
  std::vector<double> radius;       // m
  std::vector<double> mass;         // kg
  std::vector<double> inv_mass;     // 1/kg (0 for fixed particles)
  std::vector<double> inv_inertia;  // 1/(kg m2) of a solid sphere, I = 2/5 m r^2 (0 for fixed)
  std::vector<MaterialId> material;
  std::vector<std::uint8_t> flags;    // Flag bits
  std::vector<ParticleId> id;         // stable ids
  ParticleId next_id = 0;             // id of the next particle added
  std::size_t scratch_bytes() const;  // memory held by the re-sort's cycle list, bytes

 private:
  // The last permute(): for a permutation, its cycles of length >= 2 one after another, each as the indices
  // s, order[s], order[order[s]], ... with kCycleStart set on the first (fixed points are left out and never
  // touched); for a removal, `order` itself (kept_ = true). Kept between calls.
  static constexpr std::uint32_t kCycleStart = 0x80000000u;
  std::vector<std::uint32_t> cycles_;
  bool kept_ = false;
};

template <class T>
void ParticleStore::permute_like(std::vector<T>& a, std::size_t stride) const {
  const std::size_t m = cycles_.size();
  if (kept_) {
    // order[k] >= k, increasing: a forward copy never reads an element it has overwritten.
    for (std::size_t k = 0; k < m; ++k)
      for (std::size_t s = 0; s < stride; ++s) a[k * stride + s] = a[cycles_[k] * stride + s];
    a.resize(m * stride);
    return;
  }
  // Along each cycle s, o(s), o(o(s)), ..., e: a[s] = a[o(s)], ..., a[e] = the old a[s].
  for (std::size_t c = 0; c < m;) {
    const std::size_t first = cycles_[c] & ~kCycleStart;
    std::size_t e = c + 1;
    while (e < m && !(cycles_[e] & kCycleStart)) ++e;
    for (std::size_t s = 0; s < stride; ++s) {
      T tmp = std::move(a[first * stride + s]);
      for (std::size_t k = c; k + 1 < e; ++k)
        a[(cycles_[k] & ~kCycleStart) * stride + s] = std::move(a[cycles_[k + 1] * stride + s]);
      a[(cycles_[e - 1] & ~kCycleStart) * stride + s] = std::move(tmp);
    }
    c = e;
  }
}

}  // namespace stockline::dem
