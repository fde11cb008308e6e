#pragma once
// The `charging` result file (docs/hdf5-layout.md): the contract between the DEM charging scene (its only
// writer), the angle-law refit and the growth model (its readers). One struct holds what the file holds;
// write_charging() writes it, read_charging() reads and checks it.
//
// The reader is lenient about what is absent (a hand-made file may hold only what one reader needs): an
// absent number reads as an empty optional, an absent array as empty, and each reader checks what it needs
// with its own message. What is present is checked strictly: the kind, units, array lengths and a stock
// line's radii.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "stockline/core/store.hpp"

namespace stockline::core {

struct ChargingCircle {
  std::string name;                               // group name: "001", "002", ...
  std::vector<double> stock_line_r;               // m, strictly increasing
  std::vector<double> stock_line_z;               // m, above the initial bed
  std::vector<double> mass_fraction;              // 1, on ChargingResultFile::radial_bins_r
  std::optional<double> phi_in_deg, phi_out_deg;  // least-squares flank fits (NaN: not measurable)
  std::optional<double> packing_height_m;         // apex of the stock line above the initial bed
  std::optional<double> r_apex_m;
  std::optional<double> mass_charged_kg;  // into the simulated sector
  std::optional<double> landing_r_lower_m, landing_r_centroid_m, landing_r_upper_m;
  std::optional<double> apparent_volume_m3;  // stock-line increment of this circle, over the sector
  std::optional<double> wall_time_s, simulated_time_s;
  std::optional<double> particles;        // particles in the bed after the circle
  std::optional<double> chute_angle_deg;  // multi-ring programs: this circle's chute angle
  bool has_stock_line() const { return !stock_line_r.empty() && !stock_line_z.empty(); }
};

struct ChargingResultFile {
  std::filesystem::path file;  // where it was read from (empty when built in memory)
  // Root attributes.
  std::string case_name, fidelity, side, feed_mode, contact_from, status, status_message;
  std::optional<double> phi0_deg, theta_ch_deg, stock_line_depth_m, throat_radius_m;
  std::optional<double> bulk_density_kg_per_m3, length_scale, sector_deg;
  std::optional<std::int64_t> circles_done;
  // Written only by a run that charged fewer circles than asked for: the circles asked for; and, when the
  // heap reached the chute's release region (stop_reason = "heap_at_chute"), the circle that could not be
  // charged, the heap under the region (height above the initial bed, at which radius), the region's z
  // range and centre radius and the chute tip's height, all in mm.
  std::optional<std::int64_t> circles_requested, stop_circle;
  std::string stop_reason;
  std::optional<double> stop_heap_top_mm, stop_heap_r_mm, stop_release_z_min_mm, stop_release_z_max_mm;
  std::optional<double> stop_release_r_mm, stop_chute_tip_z_mm;
  std::optional<std::int64_t> rings;  // multi-ring programs: the number of rings (theta_ch_deg: the first's)
  // How the monitors measured (absent in older files).
  std::optional<std::int64_t> monitor_radial, monitor_circumferential;
  std::string monitor_cell_height;  // "surface" or "top"
  std::string landing_method;       // "walk" or "cumulative"
  std::optional<double> landing_edge_fraction;
  // Datasets.
  std::vector<double> contact_particle_particle, contact_particle_wall;  // e, mu_s, mu_r, eta_r
  std::vector<double> initial_r, initial_z;                              // m
  std::vector<double> radial_bins_r;                                     // m
  std::optional<double> chute_v_c, chute_rho_t, chute_z_t, wall_time_s, dt_s;
  std::vector<ChargingCircle> circles;

  // 360 / sector_deg (1 without a sector): the factor from the simulated sector to the full ring.
  double ring_factor() const;
  // Empty when the file holds every circle asked for (or does not say); else one sentence for a reader's
  // warning, e.g. "charged 10 of 15 circles: circle 11 could not be charged (the heap reached the chute's
  // release region: 40.4 mm against its bottom at 40.1 mm)".
  std::string short_of_request() const;
};

// Writes every member that is set (empty optionals, empty strings of the optional attributes and empty
// arrays are left out). Provenance is the caller's.
void write_charging(H5Writer& w, const ChargingResultFile& r);

// Reads a `charging` file: InputError naming the file and the item on a wrong kind, wrong units, arrays of
// different lengths, a stock line whose radii do not increase, a sector outside (0, 360], or no /circles.
ChargingResultFile read_charging(const std::filesystem::path& file);

}  // namespace stockline::core
