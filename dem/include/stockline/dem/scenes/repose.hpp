#pragma once
// The natural repose test (the seed's "natural stacking experiment", Wu et al. 2024 Fig. 4): material is
// poured through a funnel (or released by lifting a hollow cylinder) onto a flat circular base whose edge
// lets particles fall off; particles below a kill plane are removed. When the heap has settled (kinetic
// energy below a threshold), the free surface is extracted (top particle per radial x angular bin) and the
// angle of repose is the mean over sectors of least-squares line fits on the flank
// (monitors/surface.hpp). Config: `kind = "repose"`, docs/scenes.md.
//
// This is also the objective the calibration (calibrate/) evaluates: run_repose_test() never throws for a
// physically failed run; it returns the status instead (a penalty for the optimiser).
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"
#include "stockline/core/store.hpp"
#include "stockline/dem/scenes/material.hpp"
#include "stockline/dem/scenes/scene_common.hpp"

namespace stockline::dem::scenes {

struct ReposeConfig {
  MaterialConfig material;
  std::string name = "repose";
  std::uint64_t seed = 1;  // seed: random seed of the insertion (top-level key)

  // Base: a horizontal disk at z = 0 with a free edge.
  double base_diameter_m = 0.20;  // base.diameter_mm, default 200 mm
  double kill_depth_m = 0.05;     // base.kill_depth_mm: particles below z = -kill_depth are removed

  // Pour: "funnel" (a cone frustum, outlet down) or "cylinder" (a hollow cylinder standing on the base,
  // filled, then lifted at a set speed).
  std::string pour = "funnel";
  double pour_height_m = 0.10;  // pour.height_mm: funnel outlet (or cylinder bottom once lifted) above base
  double funnel_outlet_diameter_m = 0.03;     // funnel.outlet_diameter_mm
  double funnel_top_diameter_m = 0.10;        // funnel.top_diameter_mm
  double funnel_height_m = 0.06;              // funnel.height_mm (cone height)
  double cylinder_diameter_m = 0.06;          // cylinder.diameter_mm
  double cylinder_height_m = 0.12;            // cylinder.height_mm
  double cylinder_lift_speed_m_per_s = 0.05;  // cylinder.lift_speed_mm_per_s
  double mass_kg = 0.10;                      // pour.mass_kg: total mass inserted
  double mass_rate_kg_per_s = 0.2;            // pour.mass_rate_kg_per_s (funnel insertion rate)

  // Measurement (monitors/surface.hpp).
  int radial_bins = 20;      // measure.radial_bins
  int sectors = 8;           // measure.sectors
  double flank_from = 0.25;  // measure.flank_from: inner end of the fitted flank, fraction of heap radius
  double flank_to = 0.80;    // measure.flank_to: outer end, fraction of heap radius

  RunControl run;  // [run]: time step, settling threshold, time limits, snapshots
};

struct ReposeResult {
  RunStatus status = RunStatus::kOk;  // the engine's RunSummary status (kOk, kDiverged, kEscaped, kTimeout)
  std::string status_message;         // the engine's message when not kOk
  double angle_deg = 0.0;             // mean over sectors of the flank-fit angle, deg
  std::vector<double> sector_angles_deg;  // one per sector (NaN where a sector had too few points), deg
  double residual_m = 0.0;      // rms distance of the surface points from their sector's fitted line, m
  double spread_deg = 0.0;      // standard deviation of the sector angles, deg
  double heap_radius_m = 0.0;   // radius of the heap foot used to place the flank window, m
  double heap_height_m = 0.0;   // apex height above the base, m
  double cone_angle_deg = 0.0;  // atan(heap_height / heap_radius): the angle of the cone through apex and
                                // foot, a measure that needs no flank window, deg
  std::vector<double> surface_r_m, surface_z_m;  // fitted surface points (r, z), m
  std::vector<std::int64_t> surface_sector;      // sector of each surface point
  std::int64_t particles_inserted = 0;
  std::int64_t particles_on_base = 0;
  double mass_on_base_kg = 0.0;
  double mass_held_kg = 0.0;  // funnel pour: mass left at or above the funnel outlet (in or on the
                              // funnel); above 5 % of pour.mass_kg the run is kUnmeasurable (blocked)
  double simulated_time_s = 0.0;
  double wall_time_s = 0.0;
  double dt_s = 0.0;
  ContactPair particle_particle, particle_wall;  // the coefficients used (config + overrides)
  InsertionCheck insertion;                      // inserted size classes against the configured ones
  bool ok() const { return status == RunStatus::kOk; }
};

// Parse a `kind = "repose"` config from its root section (reads every key and calls finish()).
ReposeConfig parse_repose_config(core::Section& root);
// Convenience: load and parse a file (ConfigError on bad input).
ReposeConfig load_repose_config(const std::string& path);

// Run the repose test. Deterministic for a given (config, seed, OpenMP thread count). A calibration
// varies the config itself (calibrate/repose_objective.hpp sets keys and parses the scene again).
// Never throws for a failed physical run (status says it); throws core::InputError for an inconsistent
// config.
ReposeResult run_repose_test(const ReposeConfig& config, std::uint64_t seed);

// Write a result into an open file per docs/hdf5-layout.md, section `repose` (sets root attribute kind).
void write_repose_result(core::H5Writer& w, const ReposeConfig& config, const ReposeResult& result);

}  // namespace stockline::dem::scenes
