#pragma once
// A read-only view of particle data as parallel arrays (structure of arrays), the input of every monitor.
// Monitors need no engine: a scene passes spans of the engine's arrays, a test passes synthetic data.
#include <cstddef>
#include <span>

namespace stockline::dem::monitors {

struct ParticleView {
  std::span<const double> x, y, z;  // centre positions, m (z up)
  std::span<const double> radius;   // m
  std::span<const double> mass;     // kg (may be empty where a monitor needs no mass)
  std::size_t size() const { return x.size(); }
};

}  // namespace stockline::dem::monitors
