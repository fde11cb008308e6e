#pragma once
// Spherical particles as a structure of arrays. The array index of a particle changes when the store is
// re-sorted for memory locality (cell order) or compacted after removals; the stable `id` never changes
// and is what contact history, checkpoints and user code should hold on to.
#include <cstdint>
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
  // Reorder every array: new index k holds old index order[k] (a permutation of 0..size-1).
  void permute(const std::vector<std::uint32_t>& order);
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
  std::size_t scratch_bytes() const;  // memory held by the re-sort buffers, bytes

 private:
  // Buffers permute() gathers into and swaps with, kept between calls: allocated afresh, their pages were
  // faulted in at every re-sort (about 2.7 ms per rebuild of a 20 000-particle pour, measured).
  struct Scratch {
    std::vector<Vec3> v3;
    std::vector<double> d;
    std::vector<MaterialId> m;
    std::vector<std::uint8_t> f;
    std::vector<ParticleId> id;
  } scratch_;
};

}  // namespace stockline::dem
