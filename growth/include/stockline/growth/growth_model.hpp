#pragma once
// Stock-line growth per charging circle (spec growth-model.md sections 2-3; Wu et al. 2024, Section 4.1,
// Fig. 12b): the self-adaption model with height-dependent repose angles, and the one-line and two-line
// baselines, behind one interface (StackingModel) so that further published angle laws can be added.
//
// For circle k with set volume V_k = m_k / rho_bulk:
//  1. the three flow lines (lower = inner edge, centroid, upper = outer edge) meet the previous stock line at
//     P_L, P_C, P_U;
//  2. each point moves along its own flow line by a common rise s (new height = old height + s);
//  3. the model turns the moved points into a heap (top polyline + inner and outer flank angles);
//  4. new stock line = max(previous, heap) on the nodes, bounded by the axis (r = 0) and the throat wall
//     (r = R): flanks are cut there, so the surface at the wall is the outer flank's height at R and at the
//     axis the inner flank's height at 0 (the ring heap meets its mirror image);
//  5. s is solved with a bracketing root finder (bracket by doubling, then Brent) until
//     |V(s) - V_k| / V_k < tolerance (default 1e-3, the seed's), V = revolved volume between the lines.
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stockline/core/landing.hpp"
#include "stockline/growth/angle_laws.hpp"
#include "stockline/growth/stock_line.hpp"
#include "stockline/growth/trajectory.hpp"

namespace stockline::growth {

struct Point {
  double r = 0.0, z = 0.0;
};

// Where the edges of the falling stream come from.
enum class EdgeSource {
  kStream,  // stream-thickness model at the chute tip (no DEM needed)
  kDem,     // landing radii from a DEM `charging` file's radial mass fractions
};

// The stream-thickness model: the burden layer on the chute has thickness d = W / (rho_bulk * v_c * width)
// (W = mass flow, width = channel width); the lower line leaves from the chute floor, the centroid from d/2
// and the upper line from d above it. An optional relative speed spread gives the lower line v_c (1 - f)
// and the upper v_c (1 + f) (the shear profile of a layer sliding on the floor); 0 by default.
struct StreamEdges {
  double width_m = 0.042;  // channel width; default = the seed's feeding-pipe diameter (Table 1)
  double speed_spread = 0.0;
};

// Landing radii of the three lines in one circle (e.g. from a DEM run).
struct LandingRadii {
  double lower = 0.0, centroid = 0.0, upper = 0.0;  // [m]
};

// From a radial mass-fraction distribution, by core::landing_edges (the walk: maximum and the points where
// the fraction falls to `threshold`; or the cumulative quantiles). InputError where the edges are undefined.
LandingRadii landing_from_mass_fraction(const std::vector<double>& bins_r,
                                        const std::vector<double>& fraction, double threshold,
                                        core::LandingMethod method = core::LandingMethod::kWalk);

// What happens when a flow line reaches the throat wall above the stock line.
enum class LandingOutside {
  kError,  // PhysicsFailure naming the circle and the line (default)
  kClip,   // the point is put at the wall on the stock line; above it the line follows the wall (r = R)
};

// How the packing height h (the angle laws' argument) is measured.
enum class PackingHeight {
  kStockLineApex,     // h = max over r of z_new(r) - z_initial(r): the apex of the stock line after the
                      // circle above the initial line, as the DEM monitors measure it (default)
  kAboveInitialLine,  // h = z_C - z_initial(r_C) of the moved centroid point
  kAboveBaseLevel,    // h = z_C - 0
};

// Everything a StackingModel sees in one circle.
struct CircleState {
  const StockLine* previous = nullptr;
  const StockLine* initial = nullptr;
  const FlowLine* lines[3] = {nullptr, nullptr, nullptr};  // lower, centroid, upper
  Point landing[3];                                        // on the previous stock line
  const InOutLaws* laws = nullptr;                         // the angle laws of this circle's ring
  double length_scale = 1.0;                               // h_law = length_scale * h_model
  double ceiling_deg = 90.0;
  double phi0_deg = 34.5;  // natural repose angle
  PackingHeight packing_height = PackingHeight::kStockLineApex;
  double min_law_height = 0.0;  // law scale: below it the angle laws are held at phi(min_law_height)
  double previous_apex = 0.0;   // max over r of previous(r) - initial(r) (model scale)
  // Angles given for this circle instead of the laws' (NaN: from the law); see GrowthSetup.
  double prescribed_in_deg = std::numeric_limits<double>::quiet_NaN();
  double prescribed_out_deg = std::numeric_limits<double>::quiet_NaN();

  // Landing point j moved up its flow line by s.
  Point moved(int j, double s) const;
  // Height (model scale) of a point above the initial line (or above z = 0 with kAboveBaseLevel).
  double height_of(const Point& p) const;
  // Packing height (model scale) of a heap with these top points and this centroid point.
  double packing_height_of(const std::vector<Point>& top, const Point& centroid) const;
  // The law-scale height at which the angle laws are evaluated: length_scale h, at least min_law_height.
  double law_height(double h_model) const;
};

// A heap: top polyline (sorted by r) and the flank angles; the inner flank descends from top.front()
// towards the axis, the outer from top.back() towards the wall.
struct HeapShape {
  std::vector<Point> top;
  double phi_in_deg = 0.0, phi_out_deg = 0.0;
  double tan_in = 0.0, tan_out = 0.0;
  double packing_height = 0.0;  // model scale [m]
  double height_at(double r) const;
};

// One way of building a heap from the common rise s. Implementations must be continuous in s.
class StackingModel {
 public:
  virtual ~StackingModel() = default;
  virtual std::string name() const = 0;
  virtual HeapShape heap(double s, const CircleState& c) const = 0;
  // Called once on the solved heap; may refuse it (InputError) e.g. for negative predicted angles.
  virtual void check(double /*s*/, const CircleState& /*c*/) const {}
  // A model to use for a circle where this one has no solution (nullptr: none, the failure stands).
  virtual const StackingModel* fallback() const { return nullptr; }
};

// Self-adaption (Section 4.1): top P_L'-P_C'-P_U', angles from the quadratic laws at the packing height of
// P_C' (law scale), vertex clamp and ceiling. A law giving a negative angle at a height reached is refused.
std::unique_ptr<StackingModel> make_self_adaption();
// One-line baseline: triangular heap with apex P_C', phi_in = phi_out = phi0.
std::unique_ptr<StackingModel> make_one_line();
// Two-line baseline: phi_out = phi0 with its toe at the upper line's landing point P_U, apex on the centroid
// line where that outer flank meets it; phi_in iterated until the heap volume matches V_k (the solved
// parameter s maps to tan(phi_in) = tan(phi0) exp(-s / 0.01 m); `rise` in the results is that parameter).
// Where no inner angle holds V_k under that apex (a thin stream: P_U close to P_C), the circle falls back to
// the one-line heap and CircleResult::fallback says so.
std::unique_ptr<StackingModel> make_two_line();
// By name: "self-adaption", "one-line", "two-line".
std::unique_ptr<StackingModel> make_model(const std::string& name);
const std::vector<std::string>& model_names();

// One circle of the charging program.
struct ProgramCircle {
  int ring = 0;                   // index of the ring (0-based)
  double chute_angle_deg = 35.0;  // inclination from the vertical
  double mass_kg = 0.0;           // mass charged in this circle
};

struct GrowthSetup {
  double throat_radius_m = 0.2765;
  double stock_line_depth_m = 0.12;  // initial stock surface below the zero stock line (model scale)
  double pivot_height_m = 0.2593;    // chute pivot above the zero stock line
  double bulk_density = 600.0;       // kg/m^3
  double phi0_deg = 34.5;
  Chute chute;                        // inclination and pivot_z are set per circle from the program
  std::optional<double> feed_drop_m;  // if set: v0 = cos(alpha) sqrt(2 g drop), overriding the entry speed
  Drag drag;
  EdgeSource edges = EdgeSource::kStream;
  StreamEdges stream;
  std::vector<LandingRadii> dem_landing;  // per DEM circle (used for circle k: min(k, n) - 1)
  bool dem_centroid = true;               // kDem: the centroid also from the DEM (else from the chute model)
  // Angle laws per ring, at the law's scale.
  std::vector<InOutLaws> ring_laws;
  double length_scale = 1.0;
  double ceiling_deg = 90.0;
  PackingHeight packing_height = PackingHeight::kStockLineApex;
  double min_law_height = 0.0;  // law scale [m]; see CircleState
  // Inputs prescribed per circle (index k for circle k + 1; circles past the end, and NaN entries, keep the
  // model's own): the self-adaption model's flank angles instead of the laws' [deg], and a factor on the set
  // volume m_k / rho. They replace one part of the model by a measured one, e.g. the DEM reference's own
  // angles or its apparent volume, so that a validation can tell which part of the error is which.
  std::vector<double> prescribed_phi_in_deg, prescribed_phi_out_deg;
  std::vector<double> volume_factor;
  std::size_t nodes = 500;
  StockLine initial;  // empty: flat at z = 0 on `nodes` nodes
  LandingOutside landing_outside = LandingOutside::kError;
  double volume_tolerance = 1e-3;
  int max_iterations = 200;
  std::vector<std::string> models = {"self-adaption", "one-line", "two-line"};
  std::vector<ProgramCircle> program;
};

struct CircleResult {
  int ring = 0;
  double chute_angle_deg = 0.0;
  double mass_kg = 0.0;
  double set_volume = 0.0;      // m^3
  double volume = 0.0;          // achieved, m^3
  double rise = 0.0;            // s [m]
  double packing_height = 0.0;  // model scale [m]
  double packing_height_law = 0.0;
  double phi_in_deg = 0.0, phi_out_deg = 0.0;
  double exit_speed = 0.0;  // v_c [m/s]
  Point landing[3];         // lower, centroid, upper on the previous line
  Point moved[3];           // after the rise
  bool clipped[3] = {false, false, false};
  int iterations = 0;
  bool fallback = false;       // solved by the model's fallback (see make_two_line)
  bool negative_rise = false;  // the solved rise s < 0: the heap sits below the landing points (a spill)
  bool reaches_wall = false;   // the new stock line rose at the throat wall (or a line was clipped there)
  bool solved = true;          // false: this circle failed (one-step runs go on; `failure` says why)
  std::string failure;
  StockLine line;
  std::vector<double> flow_r[3], flow_z[3];  // sampled flow lines (release to the landing point)
};

struct ModelRun {
  std::string model;
  std::vector<CircleResult> circles;
};

struct GrowthResult {
  StockLine initial;
  std::vector<ModelRun> runs;
};

// The three flow lines of one circle on the given previous stock line (for kDem the edge lines' speed factors
// are solved so that they land at the DEM radii). Exposed for tests.
struct CircleLines {
  FlowLine lines[3];
  double exit_speed = 0.0;
};
CircleLines make_circle_lines(const GrowthSetup& g, std::size_t circle, const StockLine& previous);

// Run one model over the whole program. `progress(circle_done)` is called after each circle.
ModelRun run_model(const GrowthSetup& g, const StackingModel& model,
                   const std::function<void(std::size_t)>& progress = {});
// Run every model in g.models.
GrowthResult run_growth(const GrowthSetup& g,
                        const std::function<void(const std::string&, std::size_t)>& progress = {});

// One-step run: circle k grown on previous[k] (a reference's stock line after circle k - 1, previous[0] its
// line before the first circle) instead of on the model's own line; the packing height stays measured above
// `initial`. A circle that fails is kept with solved = false and the run goes on.
ModelRun run_model_one_step(const GrowthSetup& g, const StackingModel& model,
                            const std::vector<StockLine>& previous, const StockLine& initial);

// Solve one circle: exposed for tests.
CircleResult solve_circle(const GrowthSetup& g, const StackingModel& model, std::size_t circle,
                          const StockLine& previous, const StockLine& initial);

}  // namespace stockline::growth
