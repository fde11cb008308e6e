#pragma once
// Landing radii of a falling stream (Wu et al. 2024, Section 4.1 and Table 6): particles crossing a
// horizontal capture plane are recorded at their crossing radius and binned into `bins` equal radial bins;
// the radii come from core::landing_edges (stockline/core/landing.hpp, shared with the growth model):
// method "bin" is the seed's walk (maximum and the 3 % points), "cumulative" the edge_fraction,
// 1 - edge_fraction quantiles and the median of the recorded samples.
#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

#include "stockline/dem/monitors/particle_view.hpp"

namespace stockline::dem::monitors {

struct LandingOptions {
  double r_min = 0.0;     // m
  double r_max = 0.2765;  // m
  int bins = 64;
  double edge_fraction = 0.03;  // 1
  std::string method = "bin";   // "bin" (the seed's walk) | "cumulative"
};

struct LandingStats {
  std::vector<double> bin_r;          // bin centres, m
  std::vector<double> mass_fraction;  // 1, sums to 1 over the bins (mass outside [r_min, r_max] excluded)
  double r_lower = 0.0, r_centroid = 0.0, r_upper = 0.0;  // m (NaN with no mass)
  double total_mass = 0.0;                                // kg inside the range
  std::int64_t count = 0;                                 // particles inside the range
};

LandingStats landing_statistics(const std::vector<double>& r, const std::vector<double>& mass,
                                const LandingOptions& options);

// Records particles crossing a horizontal plane z = plane_z downwards. Call observe() every few steps with
// the current state; a particle seen below the plane for the first time is recorded at the radius where its
// straight path (current velocity) crossed the plane. Returns the indices (into this call's arrays) of
// the particles recorded in this call, so the scene can remove them.
class CapturePlane {
 public:
  CapturePlane(double plane_z, double cx = 0.0, double cy = 0.0) : z_(plane_z), cx_(cx), cy_(cy) {}
  std::vector<std::size_t> observe(std::span<const std::uint64_t> ids, const ParticleView& p,
                                   std::span<const double> vx, std::span<const double> vy,
                                   std::span<const double> vz, double time_s);
  const std::vector<double>& radii() const { return r_; }
  const std::vector<double>& masses() const { return m_; }
  const std::vector<double>& times() const { return t_; }
  const std::vector<double>& angles() const { return th_; }  // azimuth of the crossing point, rad
  double plane_z() const { return z_; }

 private:
  double z_, cx_, cy_;
  std::unordered_set<std::uint64_t> seen_;
  std::vector<double> r_, m_, t_, th_;
};

}  // namespace stockline::dem::monitors
