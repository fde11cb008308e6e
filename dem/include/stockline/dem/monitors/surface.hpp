#pragma once
// Free surface of a heap and its angle of repose (the natural repose test, Wu et al. 2024 Fig. 4).
//
// extract_free_surface: the horizontal plane around an axis (cx, cy) is cut into `radial_bins` rings out to
// r_max and `sectors` equal angular sectors over [theta0, theta0 + span); in each (ring, sector) bin the
// particle whose top (z + radius) is highest is the surface point of that bin, at its own radius.
//
// measure_repose: per sector, a least-squares line z = a + b r through the surface points with
// r_from <= r <= r_to (the flank, away from the apex and the foot); the sector angle is atan(-b) in degrees
// (positive for a heap that falls outwards). The result is the mean over sectors that have at least
// `min_points` points, the sample standard deviation between sectors ("spread") and the pooled rms
// vertical residual of the fits.
#include <cstdint>
#include <vector>

#include "stockline/dem/monitors/particle_view.hpp"

namespace stockline::dem::monitors {

struct SurfaceGrid {
  double cx = 0.0, cy = 0.0;            // axis position, m
  double r_max = 0.1;                   // outer radius of the binned region, m
  int radial_bins = 20;                 // rings of equal width r_max / radial_bins
  int sectors = 8;                      // equal angular sectors
  double theta0_rad = 0.0;              // start angle of the first sector, rad (from +x, counter-clockwise)
  double span_rad = 6.283185307179586;  // angular extent covered by the sectors, rad
};

struct SurfacePoint {
  double r = 0.0;  // radial distance of the top particle's centre from the axis, m
  double z = 0.0;  // top of that particle (z + radius), m
  int ring = 0;
  int sector = 0;
};

struct FreeSurface {
  SurfaceGrid grid;
  std::vector<SurfacePoint> points;  // one per occupied bin, ordered by (sector, ring)
};

FreeSurface extract_free_surface(const ParticleView& particles, const SurfaceGrid& grid);

// Ordinary least squares z = intercept + slope * r.
struct LineFit {
  double slope = 0.0;      // dz/dr, 1
  double intercept = 0.0;  // m
  double rms = 0.0;        // rms vertical residual, m
  int n = 0;               // points used
  bool valid = false;      // n >= 2 and the r values are not all equal
};
LineFit fit_line(const std::vector<double>& r, const std::vector<double>& z);

struct ReposeMeasurement {
  double angle_deg = 0.0;                 // mean of the valid sector angles, deg (NaN when none is valid)
  double spread_deg = 0.0;                // sample standard deviation of the valid sector angles, deg
  double residual_m = 0.0;                // pooled rms vertical residual of all sector fits, m
  std::vector<double> sector_angles_deg;  // one per sector, NaN where fewer than min_points
  int valid_sectors = 0;
};

ReposeMeasurement measure_repose(const FreeSurface& surface, double r_from, double r_to, int min_points = 3);

// Radius of the heap foot: the largest radius of a surface point that stands more than `min_height` above
// base_z (m). 0 when there is none.
double heap_foot_radius(const FreeSurface& surface, double base_z, double min_height);

}  // namespace stockline::dem::monitors
