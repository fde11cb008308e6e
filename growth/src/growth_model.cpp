#include "stockline/growth/growth_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "stockline/core/errors.hpp"
#include "stockline/core/roots.hpp"
#include "stockline/core/units.hpp"

namespace stockline::growth {

namespace {

const char* const kLineNames[3] = {"lower", "centroid", "upper"};

class SelfAdaption final : public StackingModel {
 public:
  std::string name() const override { return "self-adaption"; }
  HeapShape heap(double s, const CircleState& c) const override {
    HeapShape h;
    for (int j = 0; j < 3; ++j) h.top.push_back(c.moved(j, s));
    std::sort(h.top.begin(), h.top.end(), [](const Point& a, const Point& b) { return a.r < b.r; });
    h.packing_height = c.packing_height_of(h.top, c.moved(1, s));
    const double hl = c.law_height(h.packing_height);
    h.phi_in_deg = std::isfinite(c.prescribed_in_deg)
                       ? c.prescribed_in_deg
                       : std::max(0.0, c.laws->inner.angle_deg(hl, c.ceiling_deg));
    h.phi_out_deg = std::isfinite(c.prescribed_out_deg)
                        ? c.prescribed_out_deg
                        : std::max(0.0, c.laws->outer.angle_deg(hl, c.ceiling_deg));
    h.tan_in = std::tan(core::deg_to_rad(h.phi_in_deg));
    h.tan_out = std::tan(core::deg_to_rad(h.phi_out_deg));
    return h;
  }
  void check(double s, const CircleState& c) const override {
    const double hl = c.law_height(heap(s, c).packing_height);
    if (!(hl > 0.0)) return;
    const struct {
      const char* side;
      const QuadraticLaw* law;
      bool prescribed;
    } laws[2] = {{"inner", &c.laws->inner, std::isfinite(c.prescribed_in_deg)},
                 {"outer", &c.laws->outer, std::isfinite(c.prescribed_out_deg)}};
    for (const auto& l : laws) {
      if (l.prescribed) continue;
      const double raw = l.law->raw_deg(std::min(hl, l.law->vertex_height()));
      if (!(raw > 0.0)) {
        std::ostringstream m;
        m << "the " << l.side << " angle law phi = " << l.law->a << " h^2 + " << l.law->b
          << " h gives a non-positive repose angle (" << raw
          << " deg) at the packing height reached, h = " << hl
          << " m (law scale): check the coefficients (a, b) and the length scale";
        throw core::InputError(m.str());
      }
    }
  }
};

class OneLine final : public StackingModel {
 public:
  std::string name() const override { return "one-line"; }
  HeapShape heap(double s, const CircleState& c) const override {
    HeapShape h;
    const Point apex = c.moved(1, s);
    h.top = {apex};
    h.packing_height = c.packing_height_of(h.top, apex);
    h.phi_in_deg = h.phi_out_deg = c.phi0_deg;
    h.tan_in = h.tan_out = std::tan(core::deg_to_rad(c.phi0_deg));
    return h;
  }
};

class TwoLine final : public StackingModel {
 public:
  std::string name() const override { return "two-line"; }
  // The apex: on the centroid line, where the outer flank at phi0 rising inwards from the outer toe P_U
  // (the upper line's landing point) meets it; P_C itself when the previous line is already that steep.
  static Point apex(const CircleState& c) {
    const double t0 = std::tan(core::deg_to_rad(c.phi0_deg));
    const Point pu = c.landing[2], pc = c.landing[1];
    auto f = [&](double z) { return z - pu.z - (pu.r - c.lines[1]->radius_at_height(z)) * t0; };
    if (f(pc.z) >= 0.0) return pc;
    const double top = c.lines[1]->release_z();
    if (f(top) < 0.0) return {c.lines[1]->radius_at_height(top), top};
    const double hi = core::bisect([&](double z) { return f(z) < 0.0; }, pc.z, top, 60).hi;
    return {c.lines[1]->radius_at_height(hi), hi};
  }
  // The solved parameter s sets the inner angle: tan(phi_in) = tan(phi0) exp(-s / 1 cm), so that the heap
  // volume grows with s like the other models' rise.
  HeapShape heap(double s, const CircleState& c) const override {
    HeapShape h;
    const Point a = apex(c);
    h.top = {a};
    h.packing_height = c.packing_height_of(h.top, a);
    h.phi_out_deg = c.phi0_deg;
    h.tan_out = std::tan(core::deg_to_rad(c.phi0_deg));
    h.tan_in = std::min(std::tan(core::deg_to_rad(c.phi0_deg)) * std::exp(-s / 0.01), 1e6);
    h.phi_in_deg = core::rad_to_deg(std::atan(h.tan_in));
    return h;
  }
  const StackingModel* fallback() const override { return &one_line_; }

 private:
  OneLine one_line_;
};

}  // namespace

Point CircleState::moved(int j, double s) const {
  const double z = landing[j].z + s;
  return {lines[j]->radius_at_height(z), z};
}

double CircleState::height_of(const Point& p) const {
  return packing_height == PackingHeight::kAboveBaseLevel ? p.z : p.z - initial->height_at(p.r);
}

double CircleState::packing_height_of(const std::vector<Point>& top, const Point& centroid) const {
  if (packing_height != PackingHeight::kStockLineApex) return height_of(centroid);
  double h = previous_apex;
  for (const Point& p : top) h = std::max(h, height_of(p));
  return h;
}

double CircleState::law_height(double h_model) const {
  return std::max(length_scale * h_model, min_law_height);
}

double HeapShape::height_at(double r) const {
  const Point& f = top.front();
  const Point& b = top.back();
  if (r <= f.r) return f.z - (f.r - r) * tan_in;
  if (r >= b.r) return b.z - (r - b.r) * tan_out;
  for (std::size_t i = 0; i + 1 < top.size(); ++i) {
    if (r <= top[i + 1].r) {
      const double w = (top[i + 1].r - top[i].r) > 0.0 ? (r - top[i].r) / (top[i + 1].r - top[i].r) : 1.0;
      return top[i].z + w * (top[i + 1].z - top[i].z);
    }
  }
  return b.z;
}

std::unique_ptr<StackingModel> make_self_adaption() { return std::make_unique<SelfAdaption>(); }
std::unique_ptr<StackingModel> make_one_line() { return std::make_unique<OneLine>(); }
std::unique_ptr<StackingModel> make_two_line() { return std::make_unique<TwoLine>(); }

const std::vector<std::string>& model_names() {
  static const std::vector<std::string> n = {"self-adaption", "one-line", "two-line"};
  return n;
}

std::unique_ptr<StackingModel> make_model(const std::string& name) {
  if (name == "self-adaption") return make_self_adaption();
  if (name == "one-line") return make_one_line();
  if (name == "two-line") return make_two_line();
  throw core::InputError("unknown growth model \"" + name + "\" (known: self-adaption, one-line, two-line)");
}

LandingRadii landing_from_mass_fraction(const std::vector<double>& r, const std::vector<double>& f,
                                        double threshold, core::LandingMethod method) {
  const core::LandingEdges e = core::landing_edges(r, f, threshold, method);
  if (!e.valid) {
    const double mx = f.empty() ? 0.0 : *std::max_element(f.begin(), f.end());
    throw core::InputError("radial mass fraction: the maximum (" + std::to_string(mx) +
                           ") is not above the edge threshold (" + std::to_string(threshold) + ")");
  }
  return {e.lower, e.centroid, e.upper};
}

namespace {

Chute circle_chute(const GrowthSetup& g, const ProgramCircle& pc) {
  Chute c = g.chute;
  c.inclination_rad = core::deg_to_rad(pc.chute_angle_deg);
  c.pivot_z_m = g.stock_line_depth_m + g.pivot_height_m;
  if (g.feed_drop_m)
    c.entry_speed_m_per_s = std::cos(c.inclination_rad) * std::sqrt(2.0 * c.gravity * *g.feed_drop_m);
  return c;
}

// Landing radius on `s` of the line released with speed factor f (past the wall: R + height above the stock
// there, so the function stays monotone for the bracketing).
double landing_radius(const Chute& c, double v_c, double offset, double f, const GrowthSetup& g,
                      const StockLine& s, double z_low, double shift = 0.0) {
  FlowLine l(release_at_tip(c, v_c, offset, f), g.drag, c.gravity, z_low);
  l.set_radial_shift(shift);
  const auto h = l.intersect(s, g.throat_radius_m);
  return h.outside ? g.throat_radius_m + (h.z - s.height_at(g.throat_radius_m)) : h.r;
}

struct EdgeFit {
  double factor = 1.0, shift = 0.0;
};

// Release-speed factor f in [kMinF, kMaxF] that makes the line land at `target` on the previous line; beyond
// that range (a DEM edge wider than any speed change can reach: the fastest line is nearly the straight
// continuation of the chute) the line at the bound is shifted radially to land there.
EdgeFit speed_factor_for(const Chute& c, double v_c, double offset, double target, const GrowthSetup& g,
                         const StockLine& s, double z_low) {
  constexpr double kMinF = 0.05, kMaxF = 4.0;
  auto land = [&](double f, double shift) { return landing_radius(c, v_c, offset, f, g, s, z_low, shift); };
  auto shift_to = [&](double f) {
    double sh = target - land(f, 0.0);
    for (int i = 0; i < 30; ++i) {  // the landing radius moves with the shift but not one to one on a slope
      const double e = target - land(f, sh);
      if (std::abs(e) < 1e-10) break;
      sh += e;
    }
    return EdgeFit{f, sh};
  };
  if (land(kMinF, 0.0) > target) return shift_to(kMinF);
  if (land(kMaxF, 0.0) < target) return shift_to(kMaxF);
  return {core::bisect([&](double f) { return land(f, 0.0) < target; }, kMinF, kMaxF, 60).mid(), 0.0};
}

}  // namespace

CircleLines make_circle_lines(const GrowthSetup& g, std::size_t circle, const StockLine& previous) {
  const ProgramCircle& pc = g.program.at(circle);
  const Chute c = circle_chute(g, pc);
  const double v_c = chute_exit_speed(c);
  const double period = c.rotation_period_s();
  const double flow = pc.mass_kg / period;
  const double d = flow / (g.bulk_density * v_c * g.stream.width_m);
  const double z_low = *std::min_element(previous.z.begin(), previous.z.end()) - 0.5;
  double offsets[3], factors[3], shifts[3] = {0.0, 0.0, 0.0};
  if (g.edges == EdgeSource::kStream) {
    offsets[0] = 0.0, offsets[1] = 0.5 * d, offsets[2] = d;
    factors[0] = 1.0 - g.stream.speed_spread, factors[1] = 1.0, factors[2] = 1.0 + g.stream.speed_spread;
  } else {
    if (g.dem_landing.empty()) throw core::InputError("edges from the DEM: no DEM landing radii given");
    const LandingRadii& t = g.dem_landing[std::min(circle, g.dem_landing.size() - 1)];
    offsets[0] = offsets[1] = offsets[2] = 0.5 * d;
    const double targets[3] = {t.lower, t.centroid, t.upper};
    for (int j = 0; j < 3; ++j) {
      if (j == 1 && !g.dem_centroid) {
        factors[1] = 1.0;
        continue;
      }
      const EdgeFit e = speed_factor_for(c, v_c, offsets[j], targets[j], g, previous, z_low);
      factors[j] = e.factor, shifts[j] = e.shift;
    }
  }
  CircleLines out{{FlowLine(release_at_tip(c, v_c, offsets[0], factors[0]), g.drag, c.gravity, z_low),
                   FlowLine(release_at_tip(c, v_c, offsets[1], factors[1]), g.drag, c.gravity, z_low),
                   FlowLine(release_at_tip(c, v_c, offsets[2], factors[2]), g.drag, c.gravity, z_low)},
                  v_c};
  for (int j = 0; j < 3; ++j) out.lines[j].set_radial_shift(shifts[j]);
  (void)circle;
  return out;
}

namespace {
// Entry k of a per-circle input, `otherwise` past its end or where it is NaN.
double prescribed_at(const std::vector<double>& v, std::size_t k, double otherwise) {
  return k < v.size() && std::isfinite(v[k]) ? v[k] : otherwise;
}

CircleResult solve_circle_with(const GrowthSetup& g, const StackingModel& model, std::size_t circle,
                               const StockLine& previous, const StockLine& initial) {
  const ProgramCircle& pc = g.program.at(circle);
  CircleLines cl = make_circle_lines(g, circle, previous);
  CircleResult res;
  res.ring = pc.ring;
  res.chute_angle_deg = pc.chute_angle_deg;
  res.mass_kg = pc.mass_kg;
  res.set_volume = pc.mass_kg / g.bulk_density * prescribed_at(g.volume_factor, circle, 1.0);
  res.exit_speed = cl.exit_speed;

  CircleState st;
  st.previous = &previous;
  st.initial = &initial;
  st.laws = &g.ring_laws.at(static_cast<std::size_t>(pc.ring));
  st.length_scale = g.length_scale;
  st.ceiling_deg = g.ceiling_deg;
  st.phi0_deg = g.phi0_deg;
  st.packing_height = g.packing_height;
  st.min_law_height = g.min_law_height;
  st.prescribed_in_deg = prescribed_at(g.prescribed_phi_in_deg, circle, st.prescribed_in_deg);
  st.prescribed_out_deg = prescribed_at(g.prescribed_phi_out_deg, circle, st.prescribed_out_deg);
  st.previous_apex = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < previous.size(); ++i)
    st.previous_apex = std::max(st.previous_apex, previous.z[i] - initial.height_at(previous.r[i]));
  const double R = g.throat_radius_m;
  for (int j = 0; j < 3; ++j) {
    st.lines[j] = &cl.lines[j];
    const auto hit = cl.lines[j].intersect(previous, R);
    if (hit.outside) {
      if (g.landing_outside == LandingOutside::kError) {
        std::ostringstream m;
        m << "circle " << circle + 1 << " (chute " << pc.chute_angle_deg << " deg): the " << kLineNames[j]
          << " flow line reaches the throat wall (r = " << R << " m) at z = " << hit.z
          << " m, above the stock line there (z = " << previous.height_at(R)
          << " m); lower the chute angle or set stock_line.landing_outside = \"clip\"";
        throw core::PhysicsFailure(m.str());
      }
      cl.lines[j].set_clip_radius(R);
      st.landing[j] = {R, previous.height_at(R)};
      res.clipped[j] = true;
    } else {
      st.landing[j] = {hit.r, hit.z};
    }
    res.landing[j] = st.landing[j];
  }

  StockLine work = previous;
  auto volume_at = [&](double s) {
    const HeapShape h = model.heap(s, st);
    for (std::size_t i = 0; i < work.size(); ++i) work.z[i] = std::max(previous.z[i], h.height_at(work.r[i]));
    return revolved_volume(work, previous);
  };
  const double target = res.set_volume;
  auto gfun = [&](double s) { return volume_at(s) - target; };
  const double ftol = g.volume_tolerance * target;

  // Bracket: s_hi by doubling upwards (the heap may not climb past the chute tip), s_lo by doubling down.
  const double top_room = [&] {
    double room = std::numeric_limits<double>::infinity();
    for (int j = 0; j < 3; ++j) room = std::min(room, cl.lines[j].release_z() - st.landing[j].z);
    return room;
  }();
  double s_lo = 0.0, g_lo = gfun(0.0);
  double s_hi = 0.0, g_hi = g_lo;
  double step = 1e-3 * R;
  int evals = 1;
  if (g_lo < 0.0) {
    s_hi = std::min(step, 0.999 * top_room);
    while ((g_hi = gfun(s_hi)) < 0.0) {
      ++evals;
      if (s_hi >= 0.999 * top_room) {
        std::ostringstream m;
        m << "circle " << circle + 1 << " (" << model.name() << "): the set volume " << target
          << " m^3 does not fit below the chute tip (heap top reaches z = " << st.landing[1].z + s_hi
          << " m): the bed has reached the chute";
        throw core::PhysicsFailure(m.str());
      }
      s_lo = s_hi, g_lo = g_hi;
      s_hi = std::min(2.0 * s_hi, 0.999 * top_room);
    }
  } else {
    s_lo = -step;
    while ((g_lo = gfun(s_lo)) > 0.0) {
      ++evals;
      s_hi = s_lo, g_hi = g_lo;
      s_lo *= 2.0;
      if (s_lo < -10.0 * R)
        throw core::PhysicsFailure("circle " + std::to_string(circle + 1) + " (" + model.name() +
                                   "): no rise gives a heap as small as the set volume");
    }
  }
  const core::Root root = core::brent(gfun, s_lo, s_hi, g_lo, g_hi, ftol, g.max_iterations);
  const double s = root.x;
  if (!root.converged) {
    std::ostringstream m;
    m << "circle " << circle + 1 << " (" << model.name() << "): the mass balance did not converge to "
      << g.volume_tolerance << " in " << g.max_iterations
      << " iterations (|V - V_k| / V_k = " << std::abs(gfun(s)) / target << ")";
    throw core::PhysicsFailure(m.str());
  }
  model.check(s, st);
  res.volume = volume_at(s);
  res.line = work;
  res.iterations = evals + root.iterations;
  res.rise = s;
  const HeapShape h = model.heap(s, st);
  res.phi_in_deg = h.phi_in_deg;
  res.phi_out_deg = h.phi_out_deg;
  res.packing_height = h.packing_height;
  res.packing_height_law = g.length_scale * h.packing_height;
  res.negative_rise = s < 0.0;
  res.reaches_wall =
      res.line.z.back() > previous.z.back() + 1e-12 * R || res.clipped[0] || res.clipped[1] || res.clipped[2];
  for (int j = 0; j < 3; ++j) {
    res.moved[j] = st.moved(j, s);
    cl.lines[j].sample(48, std::min(res.moved[j].z, res.landing[j].z), res.flow_r[j], res.flow_z[j]);
  }
  return res;
}
}  // namespace

CircleResult solve_circle(const GrowthSetup& g, const StackingModel& model, std::size_t circle,
                          const StockLine& previous, const StockLine& initial) {
  try {
    return solve_circle_with(g, model, circle, previous, initial);
  } catch (const core::PhysicsFailure&) {
    const StackingModel* fb = model.fallback();
    if (!fb) throw;
    CircleResult r = solve_circle_with(g, *fb, circle, previous, initial);
    r.fallback = true;
    return r;
  }
}

ModelRun run_model(const GrowthSetup& g, const StackingModel& model,
                   const std::function<void(std::size_t)>& progress) {
  ModelRun run;
  run.model = model.name();
  const StockLine initial = g.initial.size() ? g.initial : StockLine::flat(g.throat_radius_m, g.nodes);
  const StockLine* prev = &initial;
  run.circles.reserve(g.program.size());
  for (std::size_t k = 0; k < g.program.size(); ++k) {
    run.circles.push_back(solve_circle(g, model, k, *prev, initial));
    prev = &run.circles.back().line;
    if (progress) progress(k + 1);
  }
  return run;
}

ModelRun run_model_one_step(const GrowthSetup& g, const StackingModel& model,
                            const std::vector<StockLine>& previous, const StockLine& initial) {
  ModelRun run;
  run.model = model.name();
  const std::size_t n = std::min(g.program.size(), previous.size());
  for (std::size_t k = 0; k < n; ++k) {
    try {
      run.circles.push_back(solve_circle(g, model, k, previous[k], initial));
    } catch (const std::runtime_error& e) {  // InputError or PhysicsFailure of this circle
      CircleResult failed;
      failed.solved = false;
      failed.failure = e.what();
      failed.line = previous[k];
      failed.mass_kg = g.program[k].mass_kg;
      failed.set_volume = g.program[k].mass_kg / g.bulk_density * prescribed_at(g.volume_factor, k, 1.0);
      run.circles.push_back(std::move(failed));
    }
  }
  return run;
}

GrowthResult run_growth(const GrowthSetup& g,
                        const std::function<void(const std::string&, std::size_t)>& progress) {
  GrowthResult out;
  out.initial = g.initial.size() ? g.initial : StockLine::flat(g.throat_radius_m, g.nodes);
  for (const auto& name : g.models) {
    auto m = make_model(name);
    out.runs.push_back(run_model(g, *m, [&](std::size_t k) {
      if (progress) progress(name, k);
    }));
  }
  return out;
}

}  // namespace stockline::growth
