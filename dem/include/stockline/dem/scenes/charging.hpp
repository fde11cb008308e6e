#pragma once
// Charging the 1/15 scaled furnace (Wu et al. 2024, Section 2.2, Table 1, Fig. 3, 5, 6): the chute sweeps the
// bed circle after circle; after each circle (and settling until the kinetic energy per mass is below the
// threshold instead of simulating idle rotation) the cuboid monitors (64 radial x 15 circumferential,
// monitors/columns.hpp) give the stock line and the radial mass fraction of the circle's material, and the
// flank fits give phi_in, phi_out and the packing height. Config: `kind = "charging"`; output: the
// `charging` layout of docs/hdf5-layout.md.
//
// Geometry: furnace axis = z axis; the initial bed surface is a flat floor at z = 0 (particle-wall contact);
// the throat wall is a vertical cylinder of radius throat_radius; the chute pivot sits on the axis at
// height D_st / length_scale (the seed states D_st at full scale). The bed is a sector
// 0 <= theta < sector_deg: "periodic" side boundaries (thin sector, the quick default) or "particle_walls"
// (the seed's quarter model: side walls with the particles' own contact properties).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "stockline/core/charging_result.hpp"
#include "stockline/core/config.hpp"
#include "stockline/core/store.hpp"
#include "stockline/dem/monitors/columns.hpp"
#include "stockline/dem/scenes/trajectory.hpp"

namespace stockline::dem::scenes {

// One ring of a multi-ring program ([[charge.rings]], e.g. written by `stockline design`): circles at one
// chute angle with one mass per circle.
struct ChargeRing {
  double inclination_rad = 0.6109;  // chute angle from the vertical
  int circles = 1;
  double mass_per_circle_kg = 0.5;  // full furnace, 360 deg
};

struct ChargingConfig {
  MaterialConfig material;
  std::string case_name = "charging";  // case_name
  std::uint64_t seed = 1;              // seed: random seed of the insertion (top-level key)
  std::string fidelity = "quick";      // fidelity: "quick" | "paper" (a label; the keys say what it means)
  double throat_radius_m = 0.2765;     // furnace.throat_diameter_mm / 2
  double length_scale = 15.0;          // furnace.length_scale: model-to-law length factor (seed: 1/15 model)
  double stock_line_depth_m = 1.8;     // furnace.stock_line_depth_m: D_st as the seed states it (full scale)
  double sector_deg = 90.0;  // furnace.sector_deg: angular extent of the simulated bed (seed: quarter)
  std::string side = "particle_walls";  // furnace.side: side walls with the particles' properties
  double inner_radius_m = 0.0;          // furnace.inner_radius_mm: inner cylinder wall (0: none)
  ChuteGeometry chute;                  // [chute] (pivot_z from D_st / length_scale)
  FeedConfig feed;                      // [feed]
  int circles = 15;                     // charge.circles
  double mass_per_circle_kg = 0.5;      // charge.mass_per_circle_kg (full furnace, 360 deg)
  // [[charge.rings]]: the program ring by ring (circles and mass_per_circle_kg then hold the total and the
  // first ring's, chute.inclination_rad the first ring's angle). Empty: one ring of the values above.
  std::vector<ChargeRing> rings;
  // charge.when_full: what a run does when the heap reaches the chute's release region (the circle cannot
  // be charged): "stop" ends it with the circles charged so far (exit 0, a warning), "fail" too but with
  // the status heap_at_chute (exit 3). Either way the result of the charged circles is written.
  std::string when_full = "stop";
  monitors::ColumnGrid columns;   // [monitors] radial, circumferential, r_min_mm
  monitors::FlankOptions flanks;  // [monitors] flank_from, flank_to
  RunControl run;
  double sector_mass_kg() const { return mass_per_circle_kg * sector_deg / 360.0; }
};

// The release regions of a charging config against its walls, checked when the config is read (so that
// check-config finds what would otherwise only show as a diverged run): the chute gives an exit speed, and
// every release region (one per sub-arc of each ring) lies inside the throat wall, outside the inner wall,
// above the bed floor and, with side walls, clear of both of them. Empty when all hold; otherwise the ring
// (-1: a single-ring program), the key to blame (table and key) and what is wrong, with the numbers.
struct ReleaseProblem {
  int ring = -1;
  std::string table, key, message;
};
std::optional<ReleaseProblem> release_problem(const ChargingConfig& config);

struct CircleResult {
  monitors::ColumnSample columns;  // stock line (r, height) and mass fractions of this circle
  monitors::FlankFit flanks;       // phi_in, phi_out, packing height
  monitors::LandingStats landing;  // landing radii of this circle's stream on the surface
  double mass_charged_kg = 0.0;    // mass charged into the simulated sector
  double wall_time_s = 0.0;
  double simulated_time_s = 0.0;
  std::int64_t particles = 0;  // particles in the bed after the circle
};

// Why a run charged fewer circles than it was asked for: the heap reached the release region of the circle
// after the last one charged (see monitors/release_clearance.hpp).
struct ChargingStop {
  int circle = 0;              // the circle that could not be charged (1-based)
  int circles_requested = 0;   // charge.circles (or the rings' total)
  bool during_circle = false;  // found when a source had no room in that circle (discarded), not before it
  double heap_top_m = 0.0;     // the heap under the release region, above the initial bed
  double heap_r_m = 0.0;       // at this radius from the axis
  double region_z_lo_m = 0.0, region_z_hi_m = 0.0;  // the release region's z range
  double region_r_m = 0.0;  // the release region's centre radius (the chute tip's radius)
  double tip_z_m = 0.0;     // the chute tip's height above the initial bed
  std::string message;      // the whole story with the fixes (the warning or the failure message)
};

struct ChargingResult {
  RunStatus status = RunStatus::kOk;
  std::string status_message;
  std::vector<double> initial_r, initial_z;
  std::vector<CircleResult> circles;
  ChuteExit exit;
  double bulk_density_kg_per_m3 =
      0.0;  // measured: mass in the monitored region / volume under the stock line
  double wall_time_s = 0.0, dt_s = 0.0;
  InsertionCheck insertion;  // inserted size classes (every circle charged) against the configured ones
  std::optional<ChargingStop> stop;  // set when the heap ended the run before the last circle
  bool fail_when_full = false;       // charge.when_full = "fail": a stop is a failed run (heap_at_chute)
  bool ok() const { return status == RunStatus::kOk && !(stop && fail_when_full); }
  // "ok", the engine's failure status, or "heap_at_chute" (a stop with charge.when_full = "fail").
  std::string status_name() const {
    if (status != RunStatus::kOk) return to_string(status);
    return stop && fail_when_full ? "heap_at_chute" : "ok";
  }
};

ChargingConfig parse_charging_config(core::Section& root);
ChargingResult run_charging(const ChargingConfig& config, std::uint64_t seed);
// The `charging` file's contents (core/charging_result.hpp) of a run, and writing them.
core::ChargingResultFile charging_record(const ChargingConfig& config, const ChargingResult& result);
void write_charging_result(core::H5Writer& w, const ChargingConfig& config, const ChargingResult& result);

}  // namespace stockline::dem::scenes
