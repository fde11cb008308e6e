#pragma once
// A stock line: the burden surface height z(r) of an axisymmetric bed, as a polyline over the radius.
// Convention (docs/hdf5-layout.md): r from the furnace axis [m], z up [m], z = 0 at the base level of the bed
// (the initial stock surface). Between nodes the line is linear; outside [r.front(), r.back()] it is held
// constant (the bed ends at the axis and at the throat wall).
#include <span>
#include <vector>

namespace stockline::growth {

struct StockLine {
  std::vector<double> r;  // strictly increasing [m]
  std::vector<double> z;  // same length [m]

  // n nodes evenly spaced on [0, radius], all at height z0.
  static StockLine flat(double radius, std::size_t n, double z0 = 0.0);
  // The polyline (r_in, z_in) sampled onto n nodes evenly spaced on [0, radius] (constant extension).
  static StockLine resampled(std::span<const double> r_in, std::span<const double> z_in, double radius,
                             std::size_t n);

  std::size_t size() const { return r.size(); }
  // Linear interpolation, constant outside the nodes. O(1) on an even grid, O(log n) otherwise.
  double height_at(double radius) const;
  bool even() const { return even_; }
  // Recompute the even-grid flag (call after editing r by hand).
  void refresh();

 private:
  bool even_ = false;
  double dr_ = 0.0;
};

// Volume between two stock lines on the same nodes, revolved about the axis: the exact integral of
// 2 pi r (upper - lower) dr for the piecewise-linear difference (signed: negative where upper < lower).
double revolved_volume(const StockLine& upper, const StockLine& lower);

}  // namespace stockline::growth
