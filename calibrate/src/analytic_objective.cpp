#include "stockline/calibrate/analytic_objective.hpp"

#include <chrono>
#include <cmath>
#include <cstring>
#include <random>
#include <sstream>
#include <thread>

#include "stockline/core/format.hpp"
#include "stockline/core/random.hpp"

namespace stockline::calibrate {

namespace {
// The noise of a point is drawn from the stream keyed by a hash of the seed and the bits of x
// (core/random.hpp), so a replay or a rerun gives the same number. The deviate comes from <random>'s
// normal_distribution: the same on one standard library (this is a test stand-in; see core/random.hpp).
using core::splitmix64;
double standard_normal(std::uint64_t key) {
  std::mt19937_64 g(splitmix64(key));
  std::normal_distribution<double> n(0.0, 1.0);
  return n(g);
}
std::string num(double v) { return core::format_g(v, 17); }
}  // namespace

AnalyticObjective::AnalyticObjective(AnalyticConfig cfg) : cfg_(std::move(cfg)) {
  for (const auto& t : cfg_.terms) specs_.push_back(t.spec);
}

AnalyticConfig AnalyticObjective::parse(core::Section& t) {
  AnalyticConfig c;
  c.base_deg = t.number_or("base_deg", 30.0, core::Range::closed(0.0, 90.0),
                           "angle at the centre of every term (deg)");
  c.noise_deg = t.number_or("noise_deg", 0.5, core::Range::non_negative(),
                            "sd of the noise drawn per (seed, point), not shared between points (deg)");
  c.common_noise_deg = t.number_or("common_noise_deg", 0.5, core::Range::non_negative(),
                                   "sd of the noise drawn per seed, shared by all points (deg)");
  c.delay_s = t.number_or("delay_s", 0.0, core::Range::closed(0.0, 60.0),
                          "sleep per replicate, imitating a slow run (s)");
  auto terms = t.tables("parameter", 1, "parameters of the analytic angle model");
  for (auto& p : terms) {
    AnalyticTerm a;
    a.spec.name = p.string("name", "parameter name");
    a.spec.description = "analytic parameter " + a.spec.name;
    a.spec.allowed_min =
        p.number_or("allowed_min", 0.0, core::Range::any(), "smallest value a bound may take");
    a.spec.allowed_max =
        p.number_or("allowed_max", 1.0, core::Range::any(), "largest value a bound may take");
    if (!(a.spec.allowed_min < a.spec.allowed_max))
      p.fail("allowed_max", "allowed_max must be above allowed_min");
    const core::Range in = core::Range::closed(a.spec.allowed_min, a.spec.allowed_max);
    a.spec.nominal = p.number("nominal", in, "value when not calibrated");
    a.spec.default_lower = p.number_or("lower", a.spec.allowed_min, in, "default lower search bound");
    a.spec.default_upper = p.number_or("upper", a.spec.allowed_max, in, "default upper search bound");
    if (!(a.spec.default_lower < a.spec.default_upper)) p.fail("upper", "upper must be above lower");
    a.gain_deg = p.number("gain_deg", core::Range::any(), "half the angle change across the tanh (deg)");
    a.center = p.number("center", core::Range::any(), "centre of the tanh");
    a.width = p.number("width", core::Range::positive(), "width of the tanh");
    const auto fail = p.numbers_or("fail_interval", {}, core::Range::any(), 0, 2,
                                   "[a, b]: replicates at x in [a, b] fail (to test the penalty)");
    if (fail.size() == 2) {
      if (!(fail[0] <= fail[1])) p.fail("fail_interval", "expected [a, b] with a <= b");
      a.fail_interval = std::make_pair(fail[0], fail[1]);
    } else if (fail.size() == 1) {
      p.fail("fail_interval", "expected two numbers [a, b]");
    }
    for (const auto& prev : c.terms)
      if (prev.spec.name == a.spec.name) p.fail("name", "parameter '" + a.spec.name + "' is defined twice");
    p.finish();
    c.terms.push_back(std::move(a));
  }
  t.finish();
  const std::string pre = t.path() + ".";
  for (const auto& e : t.config().resolved())
    if (e.path.compare(0, pre.size(), pre) == 0) c.resolved.emplace_back(e.path, e.value);
  return c;
}

double AnalyticObjective::mean_angle(std::span<const double> values) const {
  double a = cfg_.base_deg;
  for (std::size_t i = 0; i < cfg_.terms.size(); ++i) {
    const auto& t = cfg_.terms[i];
    a += t.gain_deg * std::tanh((values[i] - t.center) / t.width);
  }
  return a;
}

ReplicateResult AnalyticObjective::run(std::span<const double> values, std::uint64_t seed) const {
  if (values.size() != cfg_.terms.size())
    throw std::invalid_argument("AnalyticObjective: wrong parameter count");
  if (cfg_.delay_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(cfg_.delay_s));
  ReplicateResult r;
  for (std::size_t i = 0; i < cfg_.terms.size(); ++i) {
    const auto& f = cfg_.terms[i].fail_interval;
    if (f && values[i] >= f->first && values[i] <= f->second) {
      r.ok = false;
      r.message = "analytic run failed: " + cfg_.terms[i].spec.name + " = " + num(values[i]) +
                  " is in the failure interval";
      return r;
    }
  }
  std::uint64_t key = splitmix64(seed ^ 0xA5A5A5A5ull);
  for (double v : values) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    key = splitmix64(key ^ bits);
  }
  r.ok = true;
  r.angle_deg = mean_angle(values) + cfg_.common_noise_deg * standard_normal(seed) +
                cfg_.noise_deg * standard_normal(key);
  return r;
}

std::vector<std::pair<std::string, std::string>> AnalyticObjective::signature() const {
  if (!cfg_.resolved.empty()) return cfg_.resolved;
  std::vector<std::pair<std::string, std::string>> s = {
      {"analytic.base_deg", num(cfg_.base_deg)},
      {"analytic.noise_deg", num(cfg_.noise_deg)},
      {"analytic.common_noise_deg", num(cfg_.common_noise_deg)}};
  for (const auto& t : cfg_.terms) {
    const std::string k = "analytic.parameter." + t.spec.name + ".";
    s.emplace_back(k + "gain_deg", num(t.gain_deg));
    s.emplace_back(k + "center", num(t.center));
    s.emplace_back(k + "width", num(t.width));
    s.emplace_back(k + "nominal", num(t.spec.nominal));
    if (t.fail_interval)
      s.emplace_back(k + "fail_interval", num(t.fail_interval->first) + "," + num(t.fail_interval->second));
  }
  return s;
}

}  // namespace stockline::calibrate
