#include "stockline/calibrate/driver.hpp"

#include <omp.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <iomanip>
#include <mutex>
#include <nlopt.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"

namespace stockline::calibrate {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// CPU time of the process, all threads (s): the replicates of an evaluation are all that runs meanwhile.
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string fmt(double v, int prec = 3) { return core::format_g(v, prec); }
std::string fixed(double v, int digits) { return core::format_fixed(v, digits); }

std::string result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "SUCCESS";
    case nlopt::STOPVAL_REACHED:
      return "STOPVAL_REACHED";
    case nlopt::FTOL_REACHED:
      return "FTOL_REACHED";
    case nlopt::XTOL_REACHED:
      return "XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED:
      return "MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED:
      return "MAXTIME_REACHED";
    case nlopt::FAILURE:
      return "FAILURE";
    case nlopt::INVALID_ARGS:
      return "INVALID_ARGS";
    case nlopt::OUT_OF_MEMORY:
      return "OUT_OF_MEMORY";
    case nlopt::ROUNDOFF_LIMITED:
      return "ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP:
      return "FORCED_STOP";
    default:
      return "UNKNOWN";
  }
}

// Pooled within-evaluation standard deviation of the replicates (deg): sqrt(sum of squared deviations /
// sum of degrees of freedom) over the ok evaluations. With R = 4 one evaluation's own sd has 3 degrees of
// freedom and scatters by +-40 %; pooling the scan gives a usable noise estimate.
double pooled_sd(const std::vector<const Evaluation*>& evals) {
  double ss = 0.0;
  std::size_t dof = 0;
  for (const auto* e : evals) {
    if (!e->ok() || e->angle_deg.size() < 2) continue;
    const double m = e->mean_deg();
    for (double a : e->angle_deg) ss += (a - m) * (a - m);
    dof += e->angle_deg.size() - 1;
  }
  return dof ? std::sqrt(ss / static_cast<double>(dof)) : 0.0;
}

struct LineFit {
  double slope = 0.0;
  bool ok = false;
};
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  LineFit f;
  const std::size_t n = x.size();
  if (n < 2) return f;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) mx += x[i], my += y[i];
  mx /= static_cast<double>(n), my /= static_cast<double>(n);
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
  if (!(sxx > 0)) return f;
  f.slope = sxy / sxx;
  f.ok = true;
  return f;
}
}  // namespace

const std::vector<std::string>& supported_algorithms() {
  static const std::vector<std::string> a = {"LN_BOBYQA", "LN_COBYLA", "LN_SBPLX", "GN_DIRECT_L"};
  return a;
}

Driver::Driver(const Objective& objective, Settings settings, std::filesystem::path history_path,
               core::Provenance prov)
    : objective_(objective), s_(std::move(settings)), path_(std::move(history_path)), prov_(std::move(prov)) {
  History::Header h;
  h.objective = objective_.name();
  h.signature = objective_.signature();
  for (const auto& p : objective_.parameters())
    h.parameter_names.push_back(p.name), h.parameter_units.push_back(p.unit);
  if (std::filesystem::exists(path_)) {
    History old = History::load(path_);
    if (old.header().signature_source != h.signature_source)
      throw core::InputError(
          path_.string() +
          ": this history was written by an older stockline, whose set-up signature was a "
          "hand-made list of scene keys (it has no signature_source attribute); it cannot be "
          "matched to this config's resolved keys, so it is not resumed. Its evaluations "
          "stay readable (stockline plot); move it away or choose another --out to start afresh");
    const History::Header& was = old.header();
    const std::string diff =
        was.objective != h.objective ? "objective '" + was.objective + "' vs '" + h.objective + "'"
        : was.parameter_names != h.parameter_names
            ? "the objective's parameter list differs"
            : core::signature_difference(was.signature, h.signature, objective_.signature_defaults());
    if (!diff.empty())
      throw core::InputError(path_.string() + ": this history belongs to another calibration set-up (" +
                             diff + "); remove it or choose another --out to start afresh");
    history_ = std::move(old);
  } else {
    history_ = History(h);
  }
}

void Driver::validate() const {
  const auto& specs = objective_.parameters();
  auto bad = [](const std::string& m) { throw core::InputError("calibration settings: " + m); };
  if (!(s_.target_deg > 0.0 && s_.target_deg < 90.0))
    bad("target angle " + fmt(s_.target_deg) + " deg is outside (0, 90) deg");
  if (s_.free.empty()) bad("no parameter to calibrate");
  if (s_.fixed_values.size() != specs.size()) bad("fixed_values has the wrong size");
  std::set<std::size_t> seen;
  for (const auto& f : s_.free) {
    if (f.index >= specs.size()) bad("parameter index out of range");
    const auto& sp = specs[f.index];
    if (!seen.insert(f.index).second) bad("parameter '" + sp.name + "' is listed twice");
    if (!(f.lower < f.upper))
      bad("bounds of '" + sp.name + "' are reversed or empty: lower " + fmt(f.lower) + " >= upper " +
          fmt(f.upper));
    if (f.lower < sp.allowed_min || f.upper > sp.allowed_max)
      bad("bounds of '" + sp.name + "' must lie within [" + fmt(sp.allowed_min) + ", " + fmt(sp.allowed_max) +
          "]");
    if (!(f.start >= f.lower && f.start <= f.upper))
      bad("start " + fmt(f.start) + " of '" + sp.name + "' is outside its bounds [" + fmt(f.lower) + ", " +
          fmt(f.upper) + "]");
    if (!(f.tolerance > 0.0 && f.tolerance < f.upper - f.lower))
      bad("tolerance of '" + sp.name + "' must be > 0 and smaller than the range");
  }
  const auto& algs = supported_algorithms();
  if (std::find(algs.begin(), algs.end(), s_.algorithm) == algs.end())
    bad("unknown algorithm '" + s_.algorithm + "' (supported: LN_BOBYQA, LN_COBYLA, LN_SBPLX, GN_DIRECT_L)");
  if (s_.max_evaluations < 1)
    bad("max_evaluations must be at least 1 (got " + std::to_string(s_.max_evaluations) + ")");
  if (s_.max_time_s < 0.0) bad("max_time_s must be >= 0");
  if (s_.seeds.size() < 2) bad("at least 2 replicates are needed to estimate the noise");
  if (s_.recheck_seeds.empty()) bad("no re-check seeds");
  for (auto a : s_.recheck_seeds)
    if (std::find(s_.seeds.begin(), s_.seeds.end(), a) != s_.seeds.end())
      bad("re-check seed " + std::to_string(a) + " is also a common seed; the re-check needs fresh seeds");
  if (s_.scan_points < 2) bad("scan points must be at least 2 (both bounds)");
  if (!(s_.initial_step > 0.0 && s_.initial_step <= 0.5))
    bad("initial_step must be in (0, 0.5] of the range");
  for (auto c : s_.candidates)
    if (c >= specs.size()) bad("candidate index out of range");
  // Every point the scan may ask for must be runnable: the start and each bound of each free parameter
  // (the objective refuses, naming the key, what its own parser would refuse mid-run).
  std::vector<double> x0;
  for (const auto& f : s_.free) x0.push_back(f.start);
  const std::vector<double> base = full(x0);
  objective_.check(base);
  for (const auto& f : s_.free)
    for (double b : {f.lower, f.upper}) {
      std::vector<double> v = base;
      v[f.index] = b;
      objective_.check(v);
    }
}

std::vector<double> Driver::full(const std::vector<double>& x) const {
  std::vector<double> v = s_.fixed_values;
  for (std::size_t i = 0; i < s_.free.size(); ++i) v[s_.free[i].index] = x[i];
  return v;
}

double Driver::objective_value(const Evaluation& e) const {
  if (!e.ok()) return kFailurePenalty;
  const double d = e.mean_deg() - s_.target_deg;
  return d * d;
}

Evaluation Driver::evaluate(const std::vector<double>& values, const std::vector<std::uint64_t>& seeds,
                            const std::string& phase, bool& replayed) {
  if (const Evaluation* e = history_.find(values, seeds)) {
    replayed = true;
    return *e;
  }
  replayed = false;
  Evaluation e;
  e.phase = phase;
  e.values = values;
  e.seeds = seeds;
  const std::size_t R = seeds.size();
  e.angle_deg.assign(R, std::numeric_limits<double>::quiet_NaN());
  e.time_s.assign(R, 0.0);
  e.status.assign(R, 1);
  e.messages.assign(R, "");
  int threads =
      s_.threads > 0 ? s_.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int workers = std::max(1, std::min(threads, static_cast<int>(R)));
  const int inner = std::max(1, threads / workers);
  std::atomic<std::size_t> next{0};
  std::exception_ptr interrupt;
  std::mutex mu;
  const auto t0 = Clock::now();
  const double cpu0 = process_cpu_s();
  auto work = [&] {
    omp_set_num_threads(inner);  // the DEM's own OpenMP loops share the cores with the other replicates
    for (std::size_t r; (r = next.fetch_add(1)) < R;) {
      const auto t1 = Clock::now();
      try {
        ReplicateResult res = objective_.run(values, seeds[r]);
        const bool finite = std::isfinite(res.angle_deg);
        e.status[r] = (res.ok && finite) ? 0 : 1;
        e.angle_deg[r] = e.status[r] == 0 ? res.angle_deg : std::numeric_limits<double>::quiet_NaN();
        e.messages[r] = res.ok && !finite ? "angle is not finite" : (e.status[r] == 0 ? "" : res.message);
        if (e.status[r] != 0 && e.messages[r].empty()) e.messages[r] = "run failed";
        e.time_s[r] = res.time_s > 0 ? res.time_s : seconds_since(t1);
      } catch (const Interrupted&) {
        std::lock_guard<std::mutex> lk(mu);
        interrupt = std::current_exception();
        next.store(R);
      } catch (const std::exception& ex) {
        e.messages[r] = std::string("exception: ") + ex.what();
        e.time_s[r] = seconds_since(t1);
      } catch (...) {
        e.messages[r] = "unknown exception";
        e.time_s[r] = seconds_since(t1);
      }
    }
  };
  if (workers == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(work);
    for (auto& t : pool) t.join();
  }
  if (interrupt) std::rethrow_exception(interrupt);
  e.wall_s = seconds_since(t0);
  e.cpu_s = process_cpu_s() - cpu0;
  history_.append(e);
  ++run_count_;
  save(nullptr);
  return e;
}

const Evaluation& Driver::evaluate_logged(const std::vector<double>& values,
                                          const std::vector<std::uint64_t>& seeds, const std::string& phase) {
  bool replayed = false;
  Evaluation e = evaluate(values, seeds, phase, replayed);
  if (replayed) ++replay_count_;
  e.phase = phase;  // the session's own account: what was asked for (the history keeps the first phase)
  session_.push_back(std::move(e));
  if (hooks_.on_evaluation)
    hooks_.on_evaluation(session_.back(), replayed, static_cast<int>(session_.size()));
  return session_.back();
}

void Driver::save(const Summary* summary) const {
  const auto& specs = objective_.parameters();
  history_.save(path_, prov_, [&](core::H5Writer& w) {
    w.attr("/", "target_angle_deg", s_.target_deg);
    w.attr("/", "algorithm", s_.algorithm);
    std::vector<std::string> names;
    std::vector<double> lo, hi, st, tol;
    for (const auto& f : s_.free) {
      names.push_back(specs[f.index].name);
      lo.push_back(f.lower), hi.push_back(f.upper), st.push_back(f.start), tol.push_back(f.tolerance);
    }
    w.write_strings("/settings/free_names", names, "calibrated parameters");
    w.write("/settings/lower", lo, "see /parameters/units", "lower bounds");
    w.write("/settings/upper", hi, "see /parameters/units", "upper bounds");
    w.write("/settings/start", st, "see /parameters/units", "start values");
    w.write("/settings/tolerance", tol, "see /parameters/units", "parameter tolerances");
    std::vector<std::int64_t> seeds(s_.seeds.begin(), s_.seeds.end()),
        fresh(s_.recheck_seeds.begin(), s_.recheck_seeds.end());
    w.write("/settings/seeds", seeds, "1", "common random numbers: one seed per replicate");
    w.write("/settings/recheck_seeds", fresh, "1", "fresh seeds of the re-check");
    w.write_scalar("/settings/target_angle_deg", s_.target_deg, "deg", "target angle of repose");
    w.write_scalar("/settings/max_evaluations", s_.max_evaluations, "1", "NLopt evaluation budget");
    if (!summary) return;
    const Summary& m = *summary;
    w.attr("/summary", "status", m.status);
    w.attr("/summary", "nlopt_result", m.nlopt_result);
    w.write_string("/summary/message", m.message, "plain-language account of the calibration");
    w.write_scalar("/summary/noise_floor_deg", m.noise_floor_deg, "deg",
                   "2 x pooled standard error of one evaluation (scan)");
    w.write_scalar("/summary/pooled_sd_deg", m.pooled_sd_deg, "deg",
                   "pooled replicate standard deviation (scan)");
    if (!m.value.empty()) {
      w.write("/summary/value", m.value, "see /parameters/units", "calibrated value per free parameter");
      w.write("/summary/uncertainty", m.uncertainty, "see /parameters/units", "noise / |local slope|");
      w.write("/summary/slope", m.slope_deg_per_unit, "deg per parameter unit",
              "local slope d angle / d parameter");
    }
    if (!m.best_values.empty()) {
      w.write("/summary/best_values", m.best_values, "see /parameters/units",
              "best point (full parameter vector)");
      w.write_scalar("/summary/best_mean_angle_deg", m.best_mean_deg, "deg",
                     "mean angle at the best point (common seeds)");
      w.write_scalar("/summary/best_stderr_deg", m.best_stderr_deg, "deg", "its standard error");
    }
    if (m.rechecked) {
      w.write_scalar("/summary/recheck_mean_angle_deg", m.recheck_mean_deg, "deg",
                     "mean angle at the best point, fresh seeds");
      w.write_scalar("/summary/recheck_stderr_deg", m.recheck_stderr_deg, "deg", "its standard error");
    }
    w.write_scalar("/summary/evaluations_to_target", m.evaluations_to_target, "1",
                   "evaluations until one was within the noise floor of the target (0: never)");
    for (const auto& l : m.scan) {
      const std::string g = "/scan/" + l.name;
      if (!l.x.empty()) {
        w.write(g + "/x", l.x, specs[l.index].unit, "scan points (ok ones)");
        w.write(g + "/angle_deg", l.angle_deg, "deg", "mean angle at each point");
        w.write(g + "/stderr_deg", l.stderr_deg, "deg", "its standard error");
      }
      w.write_scalar(g + "/effect_deg", l.effect_deg, "deg", "max - min angle across the bounds");
      w.write_scalar(g + "/noise_deg", l.noise_deg, "deg", "largest standard error on the line");
      w.attr(g, "identifiable", static_cast<std::int64_t>(l.identifiable ? 1 : 0));
      w.attr(g, "calibrated", static_cast<std::int64_t>(l.calibrated ? 1 : 0));
    }
  });
}

Summary Driver::run(const Hooks& hooks) {
  validate();
  hooks_ = hooks;
  auto log = [&](const std::string& m) {
    if (hooks_.log) hooks_.log(m);
  };
  const auto t_start = Clock::now();
  const auto& specs = objective_.parameters();
  Summary out;
  const std::size_t n = s_.free.size();
  std::vector<double> x0(n);
  for (std::size_t i = 0; i < n; ++i) x0[i] = s_.free[i].start;
  const std::vector<double> base = full(x0);

  // ---- 1. sensitivity scan -------------------------------------------------------------------------
  const Evaluation& e0 = evaluate_logged(base, s_.seeds, s_.scan ? kPhaseScan : kPhaseOptimise);
  std::vector<const Evaluation*> noise_evals{&e0};
  auto scan_line = [&](std::size_t idx, double lo, double hi, int points, const char* phase,
                       bool calibrated) {
    ScanLine l;
    l.index = idx;
    l.name = specs[idx].name;
    l.calibrated = calibrated;
    l.lower = lo, l.upper = hi;
    std::vector<std::tuple<double, double, double>> pts;
    if (e0.ok()) pts.emplace_back(base[idx], e0.mean_deg(), e0.stderr_deg());
    for (int k = 0; k < points; ++k) {
      std::vector<double> v = base;
      v[idx] = points == 1 ? lo : lo + (hi - lo) * k / (points - 1);
      if (v[idx] == base[idx]) continue;
      const Evaluation& e = evaluate_logged(v, s_.seeds, phase);
      if (e.ok()) {
        pts.emplace_back(v[idx], e.mean_deg(), e.stderr_deg());
        if (calibrated) noise_evals.push_back(&e);
      } else {
        ++l.failed_points;
      }
    }
    std::sort(pts.begin(), pts.end());
    double amin = 1e300, amax = -1e300;
    for (auto& [x, a, se] : pts) {
      l.x.push_back(x), l.angle_deg.push_back(a), l.stderr_deg.push_back(se);
      amin = std::min(amin, a), amax = std::max(amax, a), l.noise_deg = std::max(l.noise_deg, se);
    }
    l.assessed = pts.size() >= 2;
    if (l.assessed) l.effect_deg = amax - amin;
    l.identifiable = l.assessed && l.effect_deg >= s_.identifiable_factor * l.noise_deg && l.effect_deg > 0.0;
    return l;
  };
  std::ostringstream report;
  auto describe = [&](const ScanLine& l) {
    std::ostringstream o;
    o << l.name << " over [" << fmt(l.lower) << ", " << fmt(l.upper) << "]: ";
    if (!l.assessed) {
      o << "could not be assessed (" << l.failed_points << " failed scan points)";
      return o.str();
    }
    o << "angle changes by " << fixed(l.effect_deg, 2) << " deg, noise (largest standard error) "
      << fixed(l.noise_deg, 2) << " deg -> " << (l.identifiable ? "identifiable" : "NOT identifiable");
    return o.str();
  };
  bool all_identifiable = true;
  if (s_.scan) {
    for (const auto& f : s_.free) {
      out.scan.push_back(scan_line(f.index, f.lower, f.upper, s_.scan_points, kPhaseScan, true));
      log("scan: " + describe(out.scan.back()));
      all_identifiable = all_identifiable && out.scan.back().identifiable;
    }
  }
  const double R = static_cast<double>(s_.seeds.size());
  out.pooled_sd_deg = pooled_sd(noise_evals);
  out.noise_floor_deg = 2.0 * out.pooled_sd_deg / std::sqrt(R);
  // Identifiable but out of reach: the whole scanned range misses the target by more than the noise floor
  // (one calibrated parameter; with several, the one-at-a-time lines do not bound what combinations reach;
  // a scan point that failed leaves part of the range unmeasured, so nothing is concluded then).
  double reach_lo = 0.0, reach_hi = 0.0, reach_gap = 0.0;
  if (s_.scan && all_identifiable && n == 1 && !out.scan.empty() && out.scan[0].assessed &&
      out.scan[0].failed_points == 0) {
    const auto& l = out.scan[0];
    reach_lo = *std::min_element(l.angle_deg.begin(), l.angle_deg.end());
    reach_hi = *std::max_element(l.angle_deg.begin(), l.angle_deg.end());
    reach_gap = s_.target_deg < reach_lo ? reach_lo - s_.target_deg : std::max(0.0, s_.target_deg - reach_hi);
  }
  const bool out_of_reach = reach_gap > out.noise_floor_deg;
  // Whether a scan line's angles straddle the target (also used for the not_reached message below).
  auto brackets = [&](const ScanLine& l) {
    return !l.angle_deg.empty() &&
           *std::min_element(l.angle_deg.begin(), l.angle_deg.end()) <= s_.target_deg &&
           *std::max_element(l.angle_deg.begin(), l.angle_deg.end()) >= s_.target_deg;
  };
  if (!all_identifiable || out_of_reach) {
    std::set<std::size_t> free_idx;
    for (const auto& f : s_.free) free_idx.insert(f.index);
    double best_ratio = 0.0;
    for (auto c : s_.candidates) {
      if (free_idx.count(c)) continue;
      out.scan.push_back(
          scan_line(c, specs[c].default_lower, specs[c].default_upper, 2, kPhaseCandidates, false));
      const auto& l = out.scan.back();
      log("candidate scan: " + describe(l));
      double ratio = l.noise_deg > 0 ? l.effect_deg / l.noise_deg : (l.effect_deg > 0 ? 1e300 : 0.0);
      // Out of reach: a candidate only helps if its own line reaches the target; those that do rank first.
      if (out_of_reach && brackets(l)) ratio += 1e301;
      if (l.identifiable && ratio > best_ratio) best_ratio = ratio, out.suggestion = l.name;
    }
    if (out_of_reach) {
      const auto& l = out.scan.front();
      report << l.name << " is identifiable (the angle changes by " << fixed(l.effect_deg, 2)
             << " deg across [" << fmt(l.lower) << ", " << fmt(l.upper) << "], noise "
             << fixed(l.noise_deg, 2) << " deg), but the target " << fmt(s_.target_deg)
             << " deg is out of its reach: the scan spans " << fixed(reach_lo, 2) << "-" << fixed(reach_hi, 2)
             << " deg, " << fixed(reach_gap, 2) << " deg short, more than the noise floor of "
             << fixed(out.noise_floor_deg, 2) << " deg. Optimising it would end on a bound. ";
    }
    for (const auto& l : out.scan) {
      if (!l.calibrated || l.identifiable) continue;
      report << l.name << " is not identifiable from this test: ";
      if (l.assessed)
        report << "across its bounds [" << fmt(l.lower) << ", " << fmt(l.upper)
               << "] the angle of repose changes by only " << fixed(l.effect_deg, 2) << " deg, less than "
               << fmt(s_.identifiable_factor) << " x the noise (" << fixed(l.noise_deg, 2)
               << " deg standard error with " << s_.seeds.size() << " replicates). ";
      else
        report << "the scan runs failed, so its effect could not be measured. ";
    }
    if (!out.suggestion.empty()) {
      for (const auto& l : out.scan)
        if (l.name == out.suggestion) {
          report << (out_of_reach ? "The candidate that moves the angle most towards the target is "
                                  : "The parameter this test does identify is ")
                 << l.name << ": across [" << fmt(l.lower) << ", " << fmt(l.upper)
                 << "] it changes the angle by " << fixed(l.effect_deg, 2) << " deg (noise "
                 << fixed(l.noise_deg, 2) << " deg)";
          if (out_of_reach)
            report << (brackets(l) ? " and its line reaches the target"
                                   : ", though its line does not reach the target either");
          report << "; calibrate it instead (calibrate = [\"" << l.name << "\"]). ";
        }
    } else if (!s_.candidates.empty()) {
      report << "None of the other candidate parameters scanned is identifiable"
             << (out_of_reach ? "" : " either") << ". ";
    }
    if (!s_.force) {
      report << "Stopped before optimising; rerun with --force to optimise anyway.";
      out.status = out_of_reach && all_identifiable ? "out_of_reach" : "not_identifiable";
      out.message = report.str();
    } else {
      report << "--force given: optimising anyway; expect the result to be set by the noise.";
      log(report.str());
    }
  }

  if (out.status != "not_identifiable" && out.status != "out_of_reach") {
    // ---- 2. start point ----------------------------------------------------------------------------
    std::vector<double> xs = x0;
    if (s_.scan && s_.start_from_scan && n == 1 && !out.scan.empty() && out.scan[0].assessed) {
      const auto& l = out.scan[0];
      double best_d = 1e300;
      for (std::size_t i = 0; i + 1 < l.x.size(); ++i) {
        const double a = l.angle_deg[i] - s_.target_deg, b = l.angle_deg[i + 1] - s_.target_deg;
        if (a * b > 0 || a == b) continue;
        const double xc = l.x[i] + (l.x[i + 1] - l.x[i]) * a / (a - b);
        if (std::abs(xc - x0[0]) < best_d) best_d = std::abs(xc - x0[0]), xs[0] = xc;
      }
      if (best_d == 1e300) {  // the target is not bracketed: start from the closest scan point
        double dmin = 1e300;
        for (std::size_t i = 0; i < l.x.size(); ++i)
          if (std::abs(l.angle_deg[i] - s_.target_deg) < dmin)
            dmin = std::abs(l.angle_deg[i] - s_.target_deg), xs[0] = l.x[i];
        log("scan: the target " + fmt(s_.target_deg) +
            " deg lies outside the scanned angles; the optimum may sit on a bound");
      } else {
        log("scan: the scan line crosses the target at " + specs[s_.free[0].index].name + " = " +
            fmt(xs[0], 4) + "; starting there");
      }
      xs[0] = std::clamp(xs[0], s_.free[0].lower, s_.free[0].upper);
    }

    // ---- 3. NLopt ---------------------------------------------------------------------------------
    nlopt::srand(20240601);  // the algorithms offered are deterministic; fixed anyway, for replay
    nlopt::opt opt(s_.algorithm.c_str(), static_cast<unsigned>(n));
    std::vector<double> lb(n), ub(n), tol(n), step(n);
    for (std::size_t i = 0; i < n; ++i) {
      lb[i] = s_.free[i].lower, ub[i] = s_.free[i].upper, tol[i] = s_.free[i].tolerance;
      step[i] = s_.initial_step * (ub[i] - lb[i]);
    }
    opt.set_lower_bounds(lb);
    opt.set_upper_bounds(ub);
    opt.set_xtol_abs(tol);
    opt.set_maxeval(s_.max_evaluations);
    if (s_.max_time_s > 0) opt.set_maxtime(s_.max_time_s);
    if (s_.stop_within_noise > 0 && out.noise_floor_deg > 0) {
      const double d = s_.stop_within_noise * out.noise_floor_deg;
      opt.set_stopval(d * d);
    }
    if (s_.algorithm.rfind("LN_", 0) == 0) opt.set_initial_step(step);
    struct Ctx {
      Driver* self;
      std::exception_ptr error;
      nlopt::opt* opt;
    } ctx{this, nullptr, &opt};
    auto fn = [](unsigned dim, const double* x, double* grad, void* data) -> double {
      auto* c = static_cast<Ctx*>(data);
      (void)grad;  // derivative-free algorithms only
      try {
        const Evaluation& e = c->self->evaluate_logged(c->self->full(std::vector<double>(x, x + dim)),
                                                       c->self->s_.seeds, kPhaseOptimise);
        return c->self->objective_value(e);
      } catch (...) {
        // NLopt must never see an exception: a DEM failure is already a penalty inside evaluate(); what
        // arrives here is an interruption or a failure to write the history, re-thrown after optimize().
        c->error = std::current_exception();
        c->opt->force_stop();
        return kFailurePenalty;
      }
    };
    opt.set_min_objective(fn, &ctx);
    std::vector<double> x = xs;
    double fx = 0.0;
    nlopt::result res = nlopt::FAILURE;
    try {
      res = opt.optimize(x, fx);
    } catch (const nlopt::forced_stop&) {
      res = nlopt::FORCED_STOP;
    } catch (const nlopt::roundoff_limited&) {
      res = nlopt::ROUNDOFF_LIMITED;
    } catch (const std::invalid_argument& ex) {
      throw core::InputError(std::string("NLopt refused the problem: ") + ex.what());
    } catch (const std::runtime_error&) {
      res = nlopt::FAILURE;
    }
    if (ctx.error) std::rethrow_exception(ctx.error);
    out.nlopt_result = result_name(res);

    // ---- 4. best point, re-check, uncertainty --------------------------------------------------------
    auto on_plane = [&](const Evaluation& e) {
      if (e.seeds != s_.seeds || !e.ok()) return false;
      if (e.phase != kPhaseScan && e.phase != kPhaseOptimise) return false;
      for (std::size_t k = 0; k < specs.size(); ++k) {
        bool is_free = false;
        for (const auto& f : s_.free) is_free = is_free || f.index == k;
        if (!is_free && e.values[k] != s_.fixed_values[k]) return false;
      }
      return true;
    };
    const Evaluation* best = nullptr;
    for (const auto& e : history_.evaluations())
      if (on_plane(e) && (!best || objective_value(e) < objective_value(*best))) best = &e;
    if (!best) {
      out.status = "failed";
      out.message = "every evaluation failed; no calibrated value (see the messages in the history)";
    } else {
      const Evaluation best_copy = *best;
      out.best_values = best_copy.values;
      out.best_mean_deg = best_copy.mean_deg();
      out.best_stderr_deg = best_copy.stderr_deg();
      out.best_objective = objective_value(best_copy);
      const Evaluation& rc = evaluate_logged(best_copy.values, s_.recheck_seeds, kPhaseRecheck);
      const double miss = std::abs(out.best_mean_deg - s_.target_deg);
      const double R2 = static_cast<double>(s_.recheck_seeds.size());
      double se_fresh = out.pooled_sd_deg / std::sqrt(R2);
      if (rc.ok()) {
        out.rechecked = true;
        out.recheck_mean_deg = rc.mean_deg();
        out.recheck_stderr_deg = rc.stderr_deg();
        se_fresh = std::max(se_fresh, out.recheck_stderr_deg);
        // The fresh mean differs from the common-seed mean by the noise of both seed sets.
        // Does the fresh-seed angle confirm the common-seed one? Three sigma: with R = 4 the standard
        // errors themselves are rough (3 degrees of freedom).
        out.recheck_agrees =
            std::abs(out.recheck_mean_deg - out.best_mean_deg) <=
            3.0 * std::hypot(se_fresh, std::max(out.best_stderr_deg, out.pooled_sd_deg / std::sqrt(R)));
      }
      // Uncertainty of the calibrated value: the noise of a fresh measurement at the best point and what
      // the best point still misses the target by, over the local slope of angle against parameter.
      const double noise = std::hypot(se_fresh, miss);
      for (std::size_t i = 0; i < n; ++i) {
        const auto& f = s_.free[i];
        const std::size_t k = f.index;
        const double range = f.upper - f.lower, xb = best_copy.values[k];
        std::vector<double> xl, yl, xa, ya;
        for (const auto& e : history_.evaluations()) {
          if (!on_plane(e)) continue;
          bool same_others = true;
          for (const auto& g : s_.free)
            if (g.index != k && e.values[g.index] != best_copy.values[g.index]) same_others = false;
          if (!same_others) continue;
          xa.push_back(e.values[k]), ya.push_back(e.mean_deg());
          if (std::abs(e.values[k] - xb) <= 0.25 * range)
            xl.push_back(e.values[k]), yl.push_back(e.mean_deg());
        }
        LineFit fit;
        std::string source;
        if (xl.size() >= 2 &&
            *std::max_element(xl.begin(), xl.end()) - *std::min_element(xl.begin(), xl.end()) >=
                0.05 * range) {
          fit = fit_line(xl, yl);
          source = "least-squares line through " + std::to_string(xl.size()) +
                   " evaluations within 25 % of the range";
        }
        if (!fit.ok) {
          fit = fit_line(xa, ya);
          source =
              "least-squares line through " + std::to_string(xa.size()) + " evaluations across the range";
        }
        out.value.push_back(xb);
        out.slope_deg_per_unit.push_back(fit.ok ? fit.slope : 0.0);
        out.uncertainty.push_back(fit.ok && fit.slope != 0.0 ? noise / std::abs(fit.slope)
                                                             : std::numeric_limits<double>::infinity());
        out.slope_source.push_back(fit.ok ? source : "no slope: fewer than two distinct points");
      }
    }
  }

  // ---- 5. counts and the account -------------------------------------------------------------------
  const auto& all = history_.evaluations();
  out.evaluations_total = static_cast<int>(all.size());
  out.evaluations_run = run_count_;
  out.evaluations_replayed = replay_count_;
  for (std::size_t i = 0; i < all.size(); ++i) {
    out.replicate_runs_total += static_cast<int>(all[i].seeds.size());
    if (!all[i].ok()) ++out.failed_evaluations;
    if (out.evaluations_to_target == 0 && all[i].ok() && all[i].seeds == s_.seeds &&
        std::abs(all[i].mean_deg() - s_.target_deg) <= out.noise_floor_deg)
      out.evaluations_to_target = static_cast<int>(i) + 1;
  }
  if (out.status.empty()) {
    const std::string r = out.nlopt_result;
    const bool reached = std::abs(out.best_mean_deg - s_.target_deg) <= out.noise_floor_deg;
    out.status = reached ? "converged" : "not_reached";
    if (r == "FAILURE" || r == "FORCED_STOP") out.status = "failed";
    std::ostringstream m;
    m << report.str();
    if (!report.str().empty()) m << " ";
    for (std::size_t i = 0; i < n; ++i) {
      m << specs[s_.free[i].index].name << " = " << fmt(out.value[i], 4) << " +- "
        << fmt(out.uncertainty[i], 2) << " (noise / local slope of " << fmt(out.slope_deg_per_unit[i], 3)
        << " deg per unit). ";
    }
    m << "Mean angle there " << fixed(out.best_mean_deg, 2) << " +- " << fixed(out.best_stderr_deg, 2)
      << " deg with the common seeds";
    if (out.rechecked)
      m << ", " << fixed(out.recheck_mean_deg, 2) << " +- " << fixed(out.recheck_stderr_deg, 2)
        << " deg with fresh seeds (" << (out.recheck_agrees ? "confirms" : "DOES NOT confirm")
        << " the common-seed value)";
    m << ". NLopt " << s_.algorithm << ": " << r << ". ";
    if (!reached) {
      m << "The target " << fmt(s_.target_deg) << " deg was NOT reached within the noise floor";
      bool bracketed = false;
      for (const auto& l : out.scan) bracketed = bracketed || (l.calibrated && brackets(l));
      if (s_.scan && !bracketed)
        m << ": the scan never straddled it, so it is likely out of reach within the bounds of this test";
      else
        m << " (budget or tolerance ran out first; a larger max_evaluations or more replicates may help)";
      m << ". ";
    }
    if (out.evaluations_to_target > 0)
      m << "Within the noise floor (" << fixed(out.noise_floor_deg, 2) << " deg) of the target after "
        << out.evaluations_to_target << " evaluations; " << out.evaluations_total << " in all (each "
        << s_.seeds.size() << " replicates).";
    else
      m << "No evaluation came within the noise floor (" << fixed(out.noise_floor_deg, 2)
        << " deg) of the target; " << out.evaluations_total << " evaluations in all.";
    if (n > 1)
      m << " Note: one angle cannot fix " << n
        << " parameters; the calibrated point is one of many that match it.";
    out.message = m.str();
  }
  out.wall_s = seconds_since(t_start);
  save(&out);
  return out;
}

Settings fallback_settings(const Settings& s, const Objective& objective) {
  const auto& specs = objective.parameters();
  Settings f = s;
  f.free.clear();
  for (std::size_t i = 0; i < specs.size(); ++i) f.fixed_values[i] = specs[i].nominal;
  for (auto idx : s.fallback) {
    const auto& sp = specs[idx];
    FreeParameter p;
    p.index = idx;
    p.lower = sp.default_lower;
    p.upper = sp.default_upper;
    p.start = std::clamp(sp.nominal, p.lower, p.upper);
    p.tolerance = 0.01 * (p.upper - p.lower);
    f.fixed_values[idx] = p.start;
    f.free.push_back(p);
  }
  f.fallback.clear();
  return f;
}

nlohmann::json to_json(const Summary& s, const Objective& objective, const Settings& settings) {
  const auto& specs = objective.parameters();
  nlohmann::json j;
  j["status"] = s.status;
  j["message"] = s.message;
  j["nlopt_result"] = s.nlopt_result;
  j["algorithm"] = settings.algorithm;
  j["target_angle_deg"] = settings.target_deg;
  j["replicates"] = settings.seeds.size();
  j["noise_floor_deg"] = s.noise_floor_deg;
  j["pooled_replicate_sd_deg"] = s.pooled_sd_deg;
  for (std::size_t i = 0; i < s.value.size(); ++i) {
    const auto& f = settings.free[i];
    j["parameters"].push_back(
        {{"name", specs[f.index].name},
         {"alias", specs[f.index].alias},
         {"value", s.value[i]},
         {"uncertainty",
          std::isfinite(s.uncertainty[i]) ? nlohmann::json(s.uncertainty[i]) : nlohmann::json()},
         {"slope_deg_per_unit", s.slope_deg_per_unit[i]},
         {"slope_source", s.slope_source[i]},
         {"lower", f.lower},
         {"upper", f.upper}});
  }
  if (!s.best_values.empty())
    j["best"] = {{"mean_angle_deg", s.best_mean_deg},
                 {"stderr_deg", s.best_stderr_deg},
                 {"objective_deg2", s.best_objective}};
  if (s.rechecked)
    j["recheck"] = {{"mean_angle_deg", s.recheck_mean_deg},
                    {"stderr_deg", s.recheck_stderr_deg},
                    {"agrees", s.recheck_agrees}};
  for (const auto& l : s.scan)
    j["scan"].push_back({{"name", l.name},
                         {"alias", specs[l.index].alias},
                         {"calibrated", l.calibrated},
                         {"lower", l.lower},
                         {"upper", l.upper},
                         {"x", l.x},
                         {"angle_deg", l.angle_deg},
                         {"stderr_deg", l.stderr_deg},
                         {"effect_deg", l.effect_deg},
                         {"noise_deg", l.noise_deg},
                         {"assessed", l.assessed},
                         {"identifiable", l.identifiable}});
  if (!s.suggestion.empty()) j["identifiable_instead"] = s.suggestion;
  j["evaluations"] = {{"total", s.evaluations_total},       {"run_now", s.evaluations_run},
                      {"replayed", s.evaluations_replayed}, {"to_target", s.evaluations_to_target},
                      {"failed", s.failed_evaluations},     {"replicate_runs", s.replicate_runs_total}};
  j["wall_s"] = s.wall_s;
  return j;
}

std::string to_text(const Summary& s, const Objective& objective, const Settings& settings) {
  (void)objective;
  std::ostringstream o;
  o << "calibration " << s.status << " (target " << settings.target_deg << " deg, " << settings.algorithm
    << ", " << settings.seeds.size() << " replicates per evaluation)\n";
  o << s.message << "\n";
  o << "evaluations: " << s.evaluations_total << " in the history (" << s.evaluations_run << " run now, "
    << s.evaluations_replayed << " answered from the history), " << s.failed_evaluations
    << " failed; wall time " << fixed(s.wall_s, 1) << " s\n";
  return o.str();
}

}  // namespace stockline::calibrate
