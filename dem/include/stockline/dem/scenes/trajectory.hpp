#pragma once
// Trajectory test (Wu et al. 2024, Section 2.2.2, Tables 1, 5, 6): burden falls from the rotating chute
// (length 259.3 mm, 8 rpm, inclination 0-52 deg from the vertical) through free space onto a horizontal
// capture plane; the crossing radii give the radial mass-fraction distribution and the lower (3 %),
// centroid (maximum) and upper (3 %) landing radii (monitors/landing.hpp). Config: `kind = "trajectory"`.
//
// feed = "source": a particle source at the chute tip releases the stream with the closed-form chute exit
// velocity (chute_model.hpp) over a stream cross-section of chute width x thickness, the thickness from the
// mass flow W = rho_bulk * A * v_c; feed = "chute": feeding pipe (42 mm) and rotating chute are simulated
// (needs the engine's rotating walls).
#include <cstdint>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"
#include "stockline/core/store.hpp"
#include "stockline/dem/monitors/landing.hpp"
#include "stockline/dem/scenes/chute_model.hpp"
#include "stockline/dem/scenes/material.hpp"
#include "stockline/dem/scenes/scene_common.hpp"

namespace stockline::dem::scenes {

// Chute and feed shared by the trajectory and charging scenes ([chute], [feed] tables).
struct FeedConfig {
  std::string mode = "source";         // feed.mode: "source" | "chute"
  double pipe_diameter_m = 0.042;      // feed.pipe_diameter_mm (seed Table 1)
  double pipe_distance_m = 0.650;      // feed.pipe_distance_mm (seed Table 1 "distance of feeding pipe")
  double mass_rate_kg_per_s = 0.5;     // feed.mass_rate_kg_per_s (through the chute, full furnace)
  double stream_width_m = 0.042;       // feed.stream_width_mm: width of the stream at the tip (source mode)
  double stream_bulk_density = 550.0;  // feed.stream_bulk_density_kg_per_m3: density of the stream at the tip
  double speed_spread = 0.05;          // feed.speed_spread: relative rms spread of the release speed (source)
  std::string exit_velocity = "chute_model";  // feed.exit_velocity: "chute_model" | "recorded" (source mode)
  std::string recorded_stream;  // feed.recorded_stream: trajectory result whose /stream is replayed
};

struct TrajectoryConfig {
  MaterialConfig material;
  std::string name = "trajectory";
  std::uint64_t seed = 1;            // seed: random seed of the insertion (top-level key)
  double throat_radius_m = 0.2765;   // furnace.throat_diameter_mm / 2 (seed Table 1: 553 mm)
  ChuteGeometry chute;               // [chute]
  FeedConfig feed;                   // [feed]
  double mass_kg = 0.2;              // feed.mass_kg: mass released in the test
  double capture_z_m = 0.0;          // capture.plane_z_mm: height of the capture plane (below the tip)
  monitors::LandingOptions landing;  // [capture] bins, edge_percent, method (r range: 0..throat radius)
  RunControl run;
};

struct TrajectoryResult {
  RunStatus status = RunStatus::kOk;
  std::string status_message;
  monitors::LandingStats landing;  // DEM landing statistics
  ChuteExit exit;                  // the closed-form chute exit used (source) or for comparison (chute)
  double model_centroid_m = 0.0;   // closed-form landing radius of the centroid line on the plane, m
  std::vector<double> crossing_r_m, crossing_mass_kg, crossing_t_s;
  // The stream where it passes the tip radius rho_t (first observation beyond it), per particle: velocity
  // in the local frame (radial, tangential, vertical), radius and height. A charging source can replay it.
  std::vector<double> stream_u_r, stream_u_t, stream_v_z, stream_radius, stream_z;
  std::int64_t particles_inserted = 0;
  double simulated_time_s = 0.0, wall_time_s = 0.0, dt_s = 0.0;
  bool ok() const { return status == RunStatus::kOk; }
};

FeedConfig parse_feed(core::Section& feed);
ChuteGeometry parse_chute(core::Section& chute, double default_friction);
TrajectoryConfig parse_trajectory_config(core::Section& root);
TrajectoryResult run_trajectory_test(const TrajectoryConfig& config, std::uint64_t seed);
void write_trajectory_result(core::H5Writer& w, const TrajectoryConfig& config,
                             const TrajectoryResult& result);

}  // namespace stockline::dem::scenes
