#include "stockline/design/problem.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "stockline/core/chute.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/units.hpp"
#include "stockline/growth/volume_error.hpp"

namespace stockline::design {

namespace {
const char* const kLineNames[3] = {"lower", "centroid", "upper"};
}  // namespace

growth::StockLine initial_line(const DesignConfig& cfg) {
  const auto& g = cfg.growth.setup;
  return g.initial.size() ? g.initial : growth::StockLine::flat(g.throat_radius_m, g.nodes);
}

TargetGrid target_grid(const DesignConfig& cfg) {
  const auto& t = cfg.target;
  const growth::StockLine init = initial_line(cfg);
  TargetGrid out;
  out.x.push_back(t.r_min_m);
  for (double r : init.r)
    if (r > t.r_min_m + 1e-12 && r < t.r_max_m - 1e-12) out.x.push_back(r);
  out.x.push_back(t.r_max_m);
  out.target = growth::interpolate(t.r, t.value, out.x);
  out.initial.resize(out.x.size());
  for (std::size_t i = 0; i < out.x.size(); ++i) out.initial[i] = init.height_at(out.x[i]);
  const std::size_t n = out.x.size();
  out.weight.assign(n, 0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double h = out.x[i + 1] - out.x[i];
    out.weight[i] += std::numbers::pi * out.x[i] * h;
    out.weight[i + 1] += std::numbers::pi * out.x[i + 1] * h;
  }
  // The target's own volume over the design's initial line: exact for the piecewise-linear thickness.
  std::vector<double> zero(n, 0.0), thick(n);
  for (std::size_t i = 0; i < n; ++i)
    thick[i] = t.profile == Profile::kThickness ? out.target[i] : out.target[i] - out.initial[i];
  double v = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double r0 = out.x[i], r1 = out.x[i + 1], f0 = thick[i], f1 = thick[i + 1];
    // integral of 2 pi r f(r) dr with f and r linear on the interval
    v += 2.0 * std::numbers::pi * (r1 - r0) * (r0 * (2.0 * f0 + f1) + r1 * (f0 + 2.0 * f1)) / 6.0;
  }
  out.volume_m3 = v;
  double s = 0.0, w = 0.0;
  for (std::size_t i = 0; i < n; ++i) s += out.weight[i] * thick[i] * thick[i], w += out.weight[i];
  out.mean_square_m2 = s / w;
  if (!(v > 0.0))
    throw core::InputError(t.file.string() +
                           ": the target holds no volume above the initial stock line within r = [" +
                           std::to_string(t.r_min_m * 1e3) + ", " + std::to_string(t.r_max_m * 1e3) +
                           "] mm (revolved volume " + std::to_string(v) + " m^3)");
  return out;
}

ProfileError profile_error(const DesignConfig& cfg, const TargetGrid& t, const growth::StockLine& fin) {
  const std::size_t n = t.x.size();
  std::vector<double> pred(n);
  const bool thick = cfg.target.profile == Profile::kThickness;
  for (std::size_t i = 0; i < n; ++i) pred[i] = fin.height_at(t.x[i]) - (thick ? t.initial[i] : 0.0);
  ProfileError e;
  e.volume_ratio = growth::enclosed_volume(t.x, t.target, pred) / t.volume_m3;
  double s = 0.0, w = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = pred[i] - t.target[i];
    s += t.weight[i] * d * d;
    w += t.weight[i];
  }
  e.rms_m = std::sqrt(s / w);
  e.mean_square = (s / w) / t.mean_square_m2;
  return e;
}

std::vector<growth::ProgramCircle> expand(const Program& p) {
  std::vector<growth::ProgramCircle> out;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double n = p[k].circles;
    const double whole = std::floor(n + 1e-9);
    const double frac = n - whole;
    for (int c = 0; c < static_cast<int>(whole); ++c)
      out.push_back({static_cast<int>(k), p[k].chute_angle_deg, p[k].mass_per_circle_kg});
    if (frac > 1e-6)
      out.push_back({static_cast<int>(k), p[k].chute_angle_deg, frac * p[k].mass_per_circle_kg});
  }
  return out;
}

std::string describe(const Program& p) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (k) o << ", ";
    o.precision(2);
    o << p[k].chute_angle_deg << " deg x ";
    const double n = p[k].circles;
    if (std::abs(n - std::round(n)) < 1e-9) {
      o << static_cast<long>(std::round(n));
    } else {
      o.precision(2);
      o << n;
    }
    o.precision(3);
    o << " @ " << p[k].mass_per_circle_kg << " kg";
  }
  return o.str();
}

Problem::Problem(const DesignConfig& cfg, int rings, std::vector<int> circles)
    : cfg_(cfg), K_(rings), fixed_(std::move(circles)), model_(growth::make_model(cfg.model)) {
  const ProgramSpace& s = cfg.program;
  if (K_ < 1 || K_ > static_cast<int>(s.angle_bounds.size()))
    throw core::InputError("design: " + std::to_string(K_) + " rings outside the configured range");
  if (!fixed_.empty() && static_cast<int>(fixed_.size()) != K_)
    throw core::InputError("design: fixed circles must give one count per ring");
  circles_var_ = fixed_.empty() && s.circles_max > s.circles_min;
  mass_var_ = s.mass == MassMode::kPerRing;
  dim_ = static_cast<std::size_t>(K_) * (1 + (circles_var_ ? 1 : 0) + (mass_var_ ? 1 : 0));
  // With per-ring bounds given for rings_max rings, a design with fewer rings uses the first K.
  bounds_.assign(s.angle_bounds.begin(), s.angle_bounds.begin() + K_);
  if (s.order == RingOrder::kAscending) std::reverse(bounds_.begin(), bounds_.end());
  lower_.assign(static_cast<std::size_t>(K_), 0.0);
  for (int k = K_ - 1; k >= 0; --k) {
    const auto u = static_cast<std::size_t>(k);
    lower_[u] = (k == K_ - 1 || s.order == RingOrder::kFree)
                    ? bounds_[u].lo_deg
                    : std::max(bounds_[u].lo_deg, lower_[u + 1] + s.min_angle_step_deg);
  }
  grid_ = target_grid(cfg);
  tip_z_pivot_ = cfg.growth.setup.stock_line_depth_m + cfg.growth.setup.pivot_height_m;
}

Program Problem::program(const std::vector<double>& x) const {
  const ProgramSpace& s = cfg_.program;
  const auto K = static_cast<std::size_t>(K_);
  Program p(K);
  // Angles in the walk order of the map (descending in the walk), then back to charging order.
  std::vector<double> a(K);
  for (std::size_t j = 0; j < K; ++j) {
    const double t = std::clamp(x[j], 0.0, 1.0);
    double hi = bounds_[j].hi_deg;
    if (s.order != RingOrder::kFree && j > 0) hi = std::min(hi, a[j - 1] - s.min_angle_step_deg);
    a[j] = lower_[j] + t * std::max(0.0, hi - lower_[j]);
  }
  if (s.order == RingOrder::kAscending) std::reverse(a.begin(), a.end());
  double total = 0.0;
  for (std::size_t k = 0; k < K; ++k) {
    p[k].chute_angle_deg = a[k];
    if (circles_var_)
      p[k].circles = s.circles_min + std::clamp(x[K + k], 0.0, 1.0) * (s.circles_max - s.circles_min);
    else
      p[k].circles = fixed_.empty() ? s.circles_min : fixed_[k];
    total += p[k].circles;
    if (s.mass == MassMode::kFixed) p[k].mass_per_circle_kg = s.mass_per_circle_kg;
    if (s.mass == MassMode::kPerRing) {
      const std::size_t off = K * (circles_var_ ? 2 : 1);
      p[k].mass_per_circle_kg =
          s.mass_lo_kg + std::clamp(x[off + k], 0.0, 1.0) * (s.mass_hi_kg - s.mass_lo_kg);
    }
  }
  if (s.mass == MassMode::kBatch)
    for (auto& r : p) r.mass_per_circle_kg = s.batch_mass_kg / total;
  return p;
}

std::vector<double> Problem::relaxed_circles(const std::vector<double>& x) const {
  if (!circles_var_) return {};
  const Program p = program(x);
  std::vector<double> n;
  for (const auto& r : p) n.push_back(r.circles);
  return n;
}

std::vector<double> Problem::continuous_part(const std::vector<double>& x) const {
  const auto K = static_cast<std::size_t>(K_);
  std::vector<double> out(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(K));
  if (mass_var_) {
    const std::size_t off = K * (circles_var_ ? 2 : 1);
    out.insert(out.end(), x.begin() + static_cast<std::ptrdiff_t>(off),
               x.begin() + static_cast<std::ptrdiff_t>(off + K));
  }
  return out;
}

growth::GrowthSetup Problem::setup_for(const Program& p) const {
  growth::GrowthSetup g = cfg_.growth.setup;
  g.program = expand(p);
  g.ring_laws.clear();
  for (const auto& r : p) g.ring_laws.push_back(growth::laws_for(cfg_.growth, r.chute_angle_deg));
  g.models = {cfg_.model};
  return g;
}

Evaluation Problem::evaluate(const Program& p, bool keep_run) const {
  Evaluation e;
  try {
    const growth::GrowthSetup g = setup_for(p);
    growth::ModelRun run = growth::run_model(g, *model_);
    const growth::StockLine& fin = run.circles.back().line;
    const ProfileError pe = profile_error(cfg_, grid_, fin);
    e.measure = pe.measure(cfg_);
    const double search = cfg_.objective.search == Search::kMeanSquare ? pe.mean_square : e.measure;
    double violation = 0.0;
    std::ostringstream why;
    if (cfg_.constraints.inside_throat) {
      for (std::size_t c = 0; c < run.circles.size(); ++c)
        for (int j = 0; j < 3; ++j)
          if (run.circles[c].clipped[j]) {
            if (violation == 0.0)
              why << "circle " << c + 1 << ": the " << kLineNames[j]
                  << " flow line reaches the throat wall; ";
            violation += 1.0;
          }
    }
    // The bed stays below the lowest chute tip of the program (with the clearance).
    double tip = 1e300;
    core::Chute at = g.chute;
    at.pivot_z_m = tip_z_pivot_;
    for (const auto& r : p) {
      at.inclination_rad = core::deg_to_rad(r.chute_angle_deg);
      tip = std::min(tip, at.tip_z_m());
    }
    const double top = *std::max_element(fin.z.begin(), fin.z.end());
    const double excess = top - (tip - cfg_.constraints.chute_clearance_m);
    if (excess > 0.0) {
      why << "the bed (top z = " << top * 1e3 << " mm) is above the lowest chute tip less the clearance ("
          << (tip - cfg_.constraints.chute_clearance_m) * 1e3 << " mm); ";
      violation += excess * 1e3;
    }
    if (violation > 0.0) {
      e.status = EvalStatus::kViolated;
      e.error = kViolatedPenalty + violation;
      e.message = why.str();
    } else {
      e.error = search;
    }
    if (keep_run) e.run = std::move(run);
  } catch (const core::PhysicsFailure& f) {
    e.status = EvalStatus::kFailed;
    e.error = kFailedPenalty;
    e.measure = std::nan("");
    e.message = f.what();
  } catch (const core::InputError& f) {
    // e.g. an angle law that turns negative at a height this program reaches
    e.status = EvalStatus::kFailed;
    e.error = kFailedPenalty;
    e.measure = std::nan("");
    e.message = f.what();
  }
  return e;
}

}  // namespace stockline::design
