#pragma once
// Volume-ratio error between a DEM stock line and a model stock line (Wu et al. 2024, Eq. 14-18):
//   h_i = (|y_D,i+1 - y_M,i+1| + |y_D,i - y_M,i|) / 2           (14)
//   a_i = h_i (x_i+1 - x_i);  r_i = (x_i+1 + x_i) / 2           (15)
//   V_i = 2 pi r_i a_i                                          (16)
//   V_n = sum_{i=1}^{N-1} V_i                                   (17)
//   Er  = V_n / V   (V = volume charged in that circle)         (18)
// Both lines are first resampled (linear interpolation) onto common nodes: evenly spaced over the radial
// range both lines cover, with as many nodes as the finer of the two (or a given count).
#include <cstddef>
#include <span>
#include <vector>

namespace stockline::growth {

// Eq. 14-17 on nodes x shared by both lines.
double enclosed_volume(std::span<const double> x, std::span<const double> y_dem,
                       std::span<const double> y_model);

// Common nodes over [max(front), min(back)] of the two radius arrays; n = 0: max of the two sizes.
// InputError when the ranges do not overlap.
std::vector<double> common_nodes(std::span<const double> r_a, std::span<const double> r_b, std::size_t n = 0);

// Linear interpolation of the polyline (r, z) at x (constant outside).
std::vector<double> interpolate(std::span<const double> r, std::span<const double> z,
                                std::span<const double> x);

struct VolumeRatio {
  double enclosed_volume = 0.0;               // V_n [m^3]
  double er = 0.0;                            // V_n / V
  std::vector<double> nodes, y_dem, y_model;  // the resampled lines
};
// Resample, Eq. 14-18. charged_volume must be > 0.
VolumeRatio volume_ratio_error(std::span<const double> r_dem, std::span<const double> z_dem,
                               std::span<const double> r_model, std::span<const double> z_model,
                               double charged_volume, std::size_t nodes = 0);

}  // namespace stockline::growth
