#pragma once
// The seed's cuboid monitors (Wu et al. 2024, Section 2.2.3, Fig. 5): 64 radial x 15 circumferential
// monitors over the modelled arc of the bed. Column C_i (radial index i) is the set of monitors
// C_iR_1..C_iR_15 at the same radius; its packing height is the mean over those monitors of each monitor's
// height, and its mass is the mean monitor mass (particles counted by their centre). Dividing the column
// masses by their sum gives the radial mass-fraction distribution; the column heights at the column centres
// give the stock line.
//
// A monitor's height (CellHeight):
//  - kSurface (default): the free surface above the monitor's centre: the highest point of any particle
//    surface on the vertical through it, max z_k + sqrt(R_k^2 - d_k^2) over the particles at horizontal
//    distance d_k < R_k (their periodic images included in a periodic sector). Monitors narrower than a
//    particle (15 over a thin sector) hold no particle centre yet lie under the surface; they get its height
//    instead of base_z. Only a vertical that meets no particle at all (the bare floor between the first
//    particles) gives base_z.
//  - kTop: the top (z + radius) of the highest particle whose centre lies in the monitor, base_z where none
//    does (right for monitors much wider than a particle).
//
// Each "cuboid" here is the cell r_min + i dr <= r < r_min + (i+1) dr, theta0 + j dth <= theta < ... of a
// vertical prism over the sector (an annular-sector prism; for the seed's fine grid the difference from a
// true cuboid is below a particle diameter). Counts are configurable.
//
// fit_flanks: the inner and outer repose angles (Fig. 6b) by least-squares lines on the two flanks of the
// stock line around its apex, and the packing height h = z_apex - base_z.
#include <cstdint>
#include <span>
#include <vector>

#include "stockline/dem/monitors/particle_view.hpp"
#include "stockline/dem/monitors/surface.hpp"

namespace stockline::dem::monitors {

enum class CellHeight { kSurface, kTop };

struct ColumnGrid {
  double cx = 0.0, cy = 0.0;             // furnace axis, m
  double r_min = 0.0;                    // inner radius of the first column, m
  double r_max = 0.2765;                 // outer radius of the last column (throat radius), m
  int radial = 64;                       // columns along the radius (seed: 64)
  int circumferential = 15;              // monitors per column around the sector (seed: 15)
  double theta0_rad = 0.0;               // start of the monitored sector, rad
  double span_rad = 1.5707963267948966;  // angular extent of the monitored sector, rad (quarter: pi/2)
  double base_z = 0.0;                   // height of a monitor no particle covers (initial surface), m
  CellHeight cell_height = CellHeight::kSurface;
  bool periodic = false;  // the sector [theta0, theta0 + span) is periodic: particles cover across its sides
  std::vector<double> centres() const;  // column centre radii, m
};

struct ColumnSample {
  std::vector<double> r;              // column centre radii, m
  std::vector<double> height;         // packing height of each column (mean monitor top), m
  std::vector<double> mass;           // mean mass per monitor in each column (masked particles only), kg
  std::vector<double> mass_fraction;  // mass / sum(mass), 1 (all zero when no masked mass)
  double total_mass = 0.0;            // masked mass inside the monitored region, kg
};

// `mask` (optional, same length as particles): only particles with mask != 0 count for the masses;
// every particle counts for the heights.
ColumnSample sample_columns(const ParticleView& particles, const ColumnGrid& grid,
                            std::span<const std::uint8_t> mask = {});

struct FlankOptions {
  double from = 0.15;  // lower end of the fitted window, fraction of the flank's drop below the apex
  double to = 0.85;    // upper end, fraction of the drop
  int min_points = 3;  // fewer points in the window: that angle is NaN
};

struct FlankFit {
  double phi_in_deg = 0.0;        // inner repose angle (flank towards the axis), deg; NaN when not fitted
  double phi_out_deg = 0.0;       // outer repose angle (flank towards the wall), deg; NaN when not fitted
  double packing_height_m = 0.0;  // z_apex - base_z, m
  double r_apex_m = 0.0;          // radius of the apex, m
  LineFit inner, outer;
};

// Stock line (r ascending, z) around one heap: the apex is the highest point; the inner flank runs from the
// apex towards smaller r down to the lowest point inside it, the outer flank towards larger r down to the
// lowest point outside it. In each flank the points whose height lies between `from` and `to` of that
// flank's drop (measured down from the apex) are fitted; phi = atan(|slope|).
FlankFit fit_flanks(const std::vector<double>& r, const std::vector<double>& z, double base_z,
                    const FlankOptions& options = {});

}  // namespace stockline::dem::monitors
