#pragma once
// Landing radii of a falling stream from its radial mass distribution (Wu et al. 2024, Section 4.1): the one
// implementation used by the DEM monitors (trajectory capture plane, charging columns) and by the growth
// model's DEM edges.
//  - walk (the seed's reading): the centroid is the radius of the maximum mass fraction (bin centre,
//    refined by a parabola through the maximum bin and its neighbours); the lower / upper edge is where the
//    fraction falls to `edge_fraction` (seed: 3 %) walking from the maximum towards smaller / larger radius
//    (the first bin at or below it), linearly interpolated between bin centres; where it never falls that
//    low, the outer edge of the last bin. A maximum at or below edge_fraction leaves the edges undefined.
//  - cumulative: the edge_fraction and 1 - edge_fraction quantiles of the cumulative mass and its median as
//    the centroid. On bins the mass is spread evenly over each bin (edges halfway between centres), so the
//    quantiles are continuous; on samples they are the first sample radius whose cumulative mass reaches
//    the quantile. Less sensitive to noise and bin width than the walk, and the edges enclose a known share
//    of the mass (1 - 2 edge_fraction); not the seed's definition.
#include <span>
#include <string>
#include <string_view>

namespace stockline::core {

enum class LandingMethod { kWalk, kCumulative };
// "walk" (also "bin", the name in older configs) or "cumulative"; InputError otherwise.
LandingMethod landing_method(std::string_view name);
const char* to_string(LandingMethod m);

struct LandingEdges {
  double lower = 0.0, centroid = 0.0, upper = 0.0;  // m (NaN where undefined)
  bool valid = false;  // false: no mass, or (walk) the maximum fraction is not above edge_fraction
};

// From a binned distribution: bin centres (strictly increasing, at least 3) and the mass (or mass fraction)
// in each bin (not negative; normalised here). InputError on bad arrays.
LandingEdges landing_edges(std::span<const double> bin_r, std::span<const double> mass, double edge_fraction,
                           LandingMethod method);

// Cumulative method on samples (radius, mass) in any order.
LandingEdges landing_edges_of_samples(std::span<const double> r, std::span<const double> mass,
                                      double edge_fraction);

}  // namespace stockline::core
