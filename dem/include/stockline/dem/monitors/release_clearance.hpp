#pragma once
// The bed under the chute's release regions (the charging scene's sources at the chute tip, vertical
// cylinders): how high the heap stands in each region's footprint against the region's bottom. When the heap
// reaches a region's bottom, the stream has no room to leave the tip and the chute would plough into the
// burden, so that circle cannot be charged (docs/scenes.md, "When the heap reaches the chute tip").
//
// The heap in a footprint is the top (z + radius) of the highest particle whose centre lies within the
// footprint's radius of the region's axis (horizontal distance) and whose speed is below `max_speed` (the
// stream leaving the tip at the chute's exit speed is not the heap; a settled bed is entirely below it). In
// a periodic sector of span `periodic_span_rad` about the z axis the particles' images one span either side
// count too (a region at a side sees the particles beyond it).
#include <cstddef>
#include <span>
#include <vector>

#include "stockline/dem/monitors/particle_view.hpp"

namespace stockline::dem::monitors {

struct ReleaseRegion {
  double cx = 0.0, cy = 0.0;  // axis of the vertical cylinder, m
  double radius = 0.0;        // footprint radius, m
  double z_bottom = 0.0, z_top = 0.0;
};

struct ReleaseClearance {
  std::size_t region = 0;    // the region whose heap comes closest to its bottom
  double heap_top_z = 0.0;   // the heap there (base_z where no particle counts), m
  double heap_r = 0.0;       // radius from the z axis of that highest particle (the region's when none), m
  double clearance_m = 0.0;  // region bottom - heap top
  bool found = false;        // a particle counts in that footprint (else the heap is base_z)
  // The heap has reached the region: a particle's top at or above its bottom (the bare base never is).
  bool reached() const { return found && clearance_m <= 0.0; }
};

// `speed` (optional, same length as the particles): |v| per particle, m/s; empty: every particle counts.
// `regions` must not be empty.
ReleaseClearance release_clearance(const ParticleView& particles, std::span<const double> speed,
                                   std::span<const ReleaseRegion> regions, double max_speed, double base_z,
                                   double periodic_span_rad = 0.0);

}  // namespace stockline::dem::monitors
