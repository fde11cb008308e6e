#pragma once
// Particle insertion: sizes drawn from a mass-fraction size distribution (the seed's Table 2), placed at
// random inside a region without overlapping existing particles, at a mass rate. Deterministic: each
// source has its own std::mt19937_64 seeded from the simulation seed and the source's index, and uses
// its own uniform-from-bits conversion (not std::uniform_real_distribution, whose output is
// implementation-defined).
#include <cstdint>
#include <random>
#include <variant>
#include <vector>

#include "stockline/core/random.hpp"
#include "stockline/dem/material.hpp"
#include "stockline/dem/vec3.hpp"

namespace stockline::dem {

// Size classes by mass fraction. sample() draws by number: P(class k) ~ w_k / r_k^3.
struct SizeDistribution {
  std::vector<double> radii_m;         // class radii, m
  std::vector<double> mass_fractions;  // w_k, 1 (normalised internally)
  // The seed's coke (Table 2): 0.6, 1.125, 1.7, 2.325, 2.65 mm at 4, 21, 46, 24, 5 wt%.
  static SizeDistribution coke_table2(double radius_scale = 1.0);
  static SizeDistribution mono(double radius_m);
  double min_radius() const;
  double max_radius() const;
  std::vector<double> number_fractions() const;
  // Mean particle mass by number for a density, kg.
  double mean_mass(double density_kg_per_m3) const;
  void validate() const;  // throws core::InputError
};

// Axis-aligned box.
struct BoxRegion {
  Vec3 lo, hi;  // m
};
// Vertical cylinder (axis z) from base.z to base.z + height; a disk when the height is ~0 (particles
// are then placed with their centres on that plane).
struct CylinderRegion {
  Vec3 base;            // centre of the bottom face, m
  double radius = 0.0;  // m
  double height = 0.0;  // m
};
using Region = std::variant<BoxRegion, CylinderRegion>;

struct SourceSpec {
  Region region;
  SizeDistribution sizes;
  MaterialId material = 0;
  double mass_rate_kg_per_s = 0.1;       // insertion rate, kg/s (<= 0: everything at start_s)
  double total_mass_kg = 0.0;            // stop after this mass, kg (the last particle may overshoot by < 1)
  double start_s = 0.0;                  // s
  Vec3 velocity;                         // initial velocity of inserted particles, m/s
  double velocity_jitter_m_per_s = 0.0;  // uniform random component added to each velocity axis, m/s
  // When not empty: each inserted particle takes one of these velocities (drawn uniformly with the source's
  // RNG) instead of velocity + jitter, e.g. a stream recorded at the chute tip by a trajectory test, m/s.
  std::vector<Vec3> velocity_samples;
  double interval_s = 1e-3;        // insertion attempts every interval_s of simulated time, s
  int attempts_per_particle = 50;  // positions tried per particle before deferring it to the next attempt
};

// Run-time state of a source (part of a checkpoint).
struct SourceState {
  double inserted_mass_kg = 0.0;
  std::int64_t inserted_count = 0;
  std::int64_t deferred = 0;  // particles that could not be placed (room) and were retried later
  double next_attempt_s = 0.0;
  // Radii drawn but not placed yet (no room at the last attempt), retried first at the next attempt; a
  // drawn particle is never dropped, so the inserted sizes follow the distribution.
  std::vector<double> pending_radii;
  std::int64_t stalled_attempts = 0;       // attempts in a row that placed nothing while particles waited
  std::vector<std::int64_t> class_counts;  // particles inserted per size class (SizeDistribution order)
  std::mt19937_64 rng;
  bool done = false;
};

// Uniform double in [0, 1) from 53 random bits (core's random-stream policy: portable).
inline double uniform01(std::mt19937_64& rng) { return core::uniform_from_bits(rng()); }

}  // namespace stockline::dem
