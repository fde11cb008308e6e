#include "stockline/design/designer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <nlopt.hpp>
#include <set>
#include <sstream>

#include "stockline/core/chute.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"
#include "stockline/core/random.hpp"
#include "stockline/core/units.hpp"

namespace stockline::design {

namespace {

std::string fmt(double v, int prec = 4) { return core::format_g(v, prec); }

struct StopRequested {};

nlopt::algorithm algorithm_by_name(const std::string& n) {
  if (n == "LN_BOBYQA") return nlopt::LN_BOBYQA;
  if (n == "LN_NELDERMEAD") return nlopt::LN_NELDERMEAD;
  if (n == "LN_SBPLX") return nlopt::LN_SBPLX;
  if (n == "LN_COBYLA") return nlopt::LN_COBYLA;
  if (n == "GN_DIRECT_L") return nlopt::GN_DIRECT_L;
  if (n == "GN_CRS2_LM") return nlopt::GN_CRS2_LM;
  if (n == "GN_ISRES") return nlopt::GN_ISRES;
  throw core::InputError("unknown NLopt algorithm " + n);
}

// Runs the stages, records every evaluation, replays a saved history.
class Runner {
 public:
  Runner(const DesignConfig& cfg, const DesignOptions& opt, History old, DesignResult& res)
      : cfg_(cfg), opt_(opt), old_(std::move(old)), res_(res), t0_(std::chrono::steady_clock::now()) {
    res_.history.signature = opt.signature;
  }

  // Start a stage: the record so far is saved first (a restart replays it).
  void stage(const std::string& name) {
    checkpoint();
    stage_ = static_cast<int>(res_.history.stages.size());
    res_.history.stages.push_back(name);
    stage_name_ = name;
  }

  void checkpoint() {
    if (opt_.history_file.empty() || res_.history.records.size() == saved_) return;
    if (res_.evaluations == 0) return;  // nothing new: the file on disk already holds it
    save_history(opt_.history_file, opt_.provenance, res_.history);
    saved_ = res_.history.records.size();
  }

  double eval(const Problem& p, const std::vector<double>& x) {
    Record r;
    r.stage = stage_;
    r.rings = p.rings();
    r.x = x;
    r.circles = p.fixed_circles();
    if (cursor_ < old_.records.size()) {
      const Record& h = old_.records[cursor_];
      if (h.stage == r.stage && h.rings == r.rings && h.x == r.x && h.circles == r.circles &&
          static_cast<std::size_t>(h.stage) < old_.stages.size() &&
          old_.stages[static_cast<std::size_t>(h.stage)] == stage_name_) {
        ++cursor_;
        ++res_.replayed;
        push(h);
        return h.error;
      }
      res_.warnings.push_back("the history file diverges from this run at evaluation " +
                              std::to_string(cursor_ + 1) + "; the rest of it is recomputed");
      cursor_ = old_.records.size();
    }
    if (cfg_.optimizer.max_time_s > 0.0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count() >
            cfg_.optimizer.max_time_s)
      throw StopRequested{};
    const Evaluation e = p.evaluate(x);
    r.error = e.error;
    r.measure = e.measure;
    r.status = static_cast<int>(e.status);
    push(r);
    ++res_.evaluations;
    if (opt_.on_evaluation) opt_.on_evaluation(res_.evaluations);
    return r.error;
  }

  struct Point {
    std::vector<double> x;
    double f = std::numeric_limits<double>::infinity();
  };

  // One NLopt run from x0; returns the best point it evaluated.
  Point nlopt_run(const Problem& p, const std::string& alg_name, std::vector<double> x0, int budget,
                  std::vector<Point>* log = nullptr) {
    const std::size_t n = p.dimension();
    Point best{x0, std::numeric_limits<double>::infinity()};
    if (n == 0) {
      best.f = eval(p, x0);
      return best;
    }
    nlopt::algorithm alg = algorithm_by_name(alg_name);
    if (n == 1 && alg == nlopt::LN_BOBYQA) alg = nlopt::LN_SBPLX;  // BOBYQA needs two variables
    nlopt::opt o(alg, static_cast<unsigned>(n));
    o.set_lower_bounds(std::vector<double>(n, 0.0));
    o.set_upper_bounds(std::vector<double>(n, 1.0));
    o.set_maxeval(budget);
    if (alg_name.rfind("LN_", 0) == 0) {
      o.set_xtol_abs(cfg_.optimizer.xtol);
      o.set_initial_step(0.1);
    }
    if (alg == nlopt::GN_CRS2_LM || alg == nlopt::GN_ISRES) o.set_population(0);
    struct Ctx {
      Runner* self;
      const Problem* p;
      Point* best;
      std::vector<Point>* log;
      std::exception_ptr err;
      nlopt::opt* o;
      bool stop = false;
    } ctx{this, &p, &best, log, nullptr, &o};
    o.set_min_objective(
        [](unsigned m, const double* xp, double*, void* d) -> double {
          auto* c = static_cast<Ctx*>(d);
          if (c->stop) return kFailedPenalty;
          std::vector<double> x(xp, xp + m);
          try {
            const double f = c->self->eval(*c->p, x);
            if (f < c->best->f) *c->best = {x, f};
            if (c->log) c->log->push_back({x, f});
            return f;
          } catch (...) {
            c->err = std::current_exception();
            c->stop = true;
            c->o->force_stop();
            return kFailedPenalty;
          }
        },
        &ctx);
    double f = 0.0;
    for (auto& v : x0) v = std::clamp(v, 0.0, 1.0);
    try {
      o.optimize(x0, f);
    } catch (const nlopt::roundoff_limited&) {
    } catch (const nlopt::forced_stop&) {
    } catch (const std::runtime_error&) {
      if (!ctx.err) throw;
    }
    if (ctx.err) std::rethrow_exception(ctx.err);
    if (!std::isfinite(best.f)) best = {x0, eval(p, x0)};
    return best;
  }

  const DesignConfig& cfg() const { return cfg_; }
  DesignResult& result() { return res_; }

 private:
  void push(const Record& r) {
    res_.history.records.push_back(r);
    if (r.status == 0) best_ = std::min(best_, r.measure);
    if (opt_.progress) opt_.progress(stage_name_, res_.history.records.size(), best_);
  }

  const DesignConfig& cfg_;
  const DesignOptions& opt_;
  History old_;
  DesignResult& res_;
  std::chrono::steady_clock::time_point t0_;
  std::size_t cursor_ = 0, saved_ = 0;
  int stage_ = 0;
  std::string stage_name_;
  double best_ = std::numeric_limits<double>::infinity();
};

bool same_program(const Program& a, const Program& b, const IdentifiabilitySpec& id) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (std::abs(a[k].circles - b[k].circles) > 1e-9) return false;
    if (std::abs(a[k].chute_angle_deg - b[k].chute_angle_deg) > id.angle_resolution_deg) return false;
    const double m = std::max(a[k].mass_per_circle_kg, b[k].mass_per_circle_kg);
    if (std::abs(a[k].mass_per_circle_kg - b[k].mass_per_circle_kg) > id.mass_resolution * m) return false;
  }
  return true;
}

// All floor/ceil combinations of the relaxed circles, within the bounds.
std::vector<std::vector<int>> roundings(const std::vector<double>& n, int lo, int hi) {
  std::vector<std::vector<int>> out{{}};
  for (double v : n) {
    std::vector<int> opts;
    const int f = static_cast<int>(std::floor(v + 1e-9));
    if (std::abs(v - std::round(v)) < 1e-6)
      opts.push_back(static_cast<int>(std::round(v)));
    else
      opts = {f, f + 1};
    std::vector<std::vector<int>> next;
    for (const auto& base : out)
      for (int o : opts) {
        auto b = base;
        b.push_back(std::clamp(o, lo, hi));
        next.push_back(b);
      }
    out = std::move(next);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Evaluate a one-circle program at `angle` for ring k's mass (feasibility of the angle range).
Evaluation one_circle(const DesignConfig& cfg, double angle, double mass) {
  DesignConfig c = cfg;
  c.program.rings_min = c.program.rings_max = 1;
  c.program.angle_bounds = {{angle, angle}};
  c.program.circles_min = c.program.circles_max = 1;
  c.program.mass = MassMode::kFixed;
  c.program.mass_per_circle_kg = mass;
  c.constraints.chute_clearance_m = -1e9;  // only the landing matters here
  Problem p(c, 1);
  return p.evaluate(Program{{angle, 1.0, mass}});
}

}  // namespace

std::vector<std::string> check_reachable(const DesignConfig& cfg) {
  std::vector<std::string> warnings;
  const ProgramSpace& s = cfg.program;
  const auto& g = cfg.growth.setup;
  const TargetGrid t = target_grid(cfg);
  const double R = g.throat_radius_m;
  // Masses the program can charge.
  double m_lo = 0.0, m_hi = 0.0, m_typ = 0.0;
  const double n_lo = static_cast<double>(s.rings_min) * s.circles_min;
  const double n_hi = static_cast<double>(s.rings_max) * s.circles_max;
  switch (s.mass) {
    case MassMode::kFixed:
      m_lo = n_lo * s.mass_per_circle_kg, m_hi = n_hi * s.mass_per_circle_kg, m_typ = s.mass_per_circle_kg;
      break;
    case MassMode::kPerRing:
      m_lo = n_lo * s.mass_lo_kg, m_hi = n_hi * s.mass_hi_kg, m_typ = 0.5 * (s.mass_lo_kg + s.mass_hi_kg);
      break;
    case MassMode::kBatch:
      m_lo = m_hi = s.batch_mass_kg, m_typ = s.batch_mass_kg / (0.5 * (n_lo + n_hi));
      break;
  }
  const double target_mass = t.volume_m3 * g.bulk_density;
  const double tol = cfg.objective.measure == Measure::kVolume ? cfg.objective.accept : 0.0;
  if (target_mass > m_hi * (1.0 + tol) * (1.0 + 1e-9))
    throw core::InputError("the target is unreachable: it holds " + fmt(target_mass) + " kg (" +
                           fmt(t.volume_m3 * 1e6) + " cm^3 at " + fmt(g.bulk_density) +
                           " kg/m^3) within the radius range, but the program space charges at most " +
                           fmt(m_hi) +
                           " kg (program.rings, circles, mass); widen the bounds or check the target");
  const bool whole = cfg.target.r_min_m <= 1e-9 && cfg.target.r_max_m >= R * (1.0 - 1e-9);
  if (whole && target_mass < m_lo * (1.0 - tol) * (1.0 - 1e-9))
    throw core::InputError("the target is unreachable: it holds " + fmt(target_mass) +
                           " kg over the whole throat, but every program in the space charges at least " +
                           fmt(m_lo) + " kg; narrow program.circles or the mass, or check the target");
  // Every ring needs an angle whose stream lands inside the throat; the first circle on the initial line
  // lands farthest out (a higher bed catches the stream earlier), and the landing radius grows with the
  // angle.
  const int K = s.rings_max;
  for (int k = 0; k < K; ++k) {
    const AngleBounds& b = s.angle_bounds[static_cast<std::size_t>(k)];
    const Evaluation lo = one_circle(cfg, b.lo_deg, m_typ);
    const bool lo_bad = lo.status == EvalStatus::kFailed ||
                        (lo.status == EvalStatus::kViolated && cfg.constraints.inside_throat);
    if (lo_bad)
      throw core::InputError("the bounds exclude every feasible program: at " + fmt(b.lo_deg) +
                             " deg, the lowest chute angle of ring " + std::to_string(k + 1) +
                             ", the stream already misses the bed inside the throat (" + lo.message +
                             "); lower program.chute_angle_deg");
    const Evaluation hi = one_circle(cfg, b.hi_deg, m_typ);
    if (hi.status != EvalStatus::kOk) {
      double a = b.lo_deg, c = b.hi_deg;
      for (int it = 0; it < 30 && c - a > 1e-3; ++it) {
        const double m = 0.5 * (a + c);
        (one_circle(cfg, m, m_typ).status == EvalStatus::kOk ? a : c) = m;
      }
      warnings.push_back(
          "ring " + std::to_string(k + 1) + ": above " + fmt(a) +
          " deg the stream reaches the throat wall above the initial bed; those angles are infeasible");
    }
  }
  // The target must stay below the chute tip at the largest angle (the highest tip).
  double tip_hi = -1e300;
  core::Chute at = g.chute;
  at.pivot_z_m = g.stock_line_depth_m + g.pivot_height_m;
  for (const auto& b : s.angle_bounds) {
    at.inclination_rad = core::deg_to_rad(b.hi_deg);
    tip_hi = std::max(tip_hi, at.tip_z_m());
  }
  double top = -1e300;
  for (std::size_t i = 0; i < t.x.size(); ++i)
    top = std::max(top, cfg.target.profile == Profile::kThickness ? t.initial[i] + t.target[i] : t.target[i]);
  if (top >= tip_hi - cfg.constraints.chute_clearance_m)
    throw core::InputError("the target is unreachable: it rises to z = " + fmt(top * 1e3) +
                           " mm, above the highest chute tip of the program space less the clearance (" +
                           fmt((tip_hi - cfg.constraints.chute_clearance_m) * 1e3) +
                           " mm): the bed would reach the chute");
  return warnings;
}

DesignResult run_design(const DesignConfig& cfg, const DesignOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  DesignResult res;
  res.warnings = check_reachable(cfg);

  History old;
  if (!opt.history_file.empty() && std::filesystem::exists(opt.history_file)) {
    old = History::load(opt.history_file);
    const std::string diff = core::signature_difference(old.signature, opt.signature);
    if (!diff.empty())
      throw core::InputError(opt.history_file.string() + ": a design history of another set-up (" + diff +
                             "); give another --out or remove the file");
  }
  Runner run(cfg, opt, std::move(old), res);
  const OptimizerSpec& o = cfg.optimizer;
  const ProgramSpace& s = cfg.program;
  std::vector<Candidate> cands;

  auto polish_fixed = [&](int K, const std::vector<int>& circles, std::vector<double> x0,
                          const std::string& name) {
    Problem pf(cfg, K, circles);
    run.stage(name);
    const auto best = run.nlopt_run(pf, o.local, std::move(x0), o.local_evaluations);
    const Evaluation e = pf.evaluate(best.x);
    cands.push_back({pf.program(best.x), e.status == EvalStatus::kOk ? e.measure : e.error, e.measure,
                     e.status, name, -1});
  };

  try {
    for (int K = s.rings_min; K <= s.rings_max; ++K) {
      const std::string tag = std::to_string(K) + " rings";
      if (o.integers == Integers::kEnumerate && s.circles_max > s.circles_min) {
        // Every integer combination, one local run each from the centre of the continuous cube.
        std::vector<int> c(static_cast<std::size_t>(K), s.circles_min);
        while (true) {
          Problem pf(cfg, K, c);
          std::string name = tag + ": circles";
          for (int v : c) name.append(" ").append(std::to_string(v));
          polish_fixed(K, c, std::vector<double>(pf.dimension(), 0.5), name);
          std::size_t i = 0;
          while (i < c.size() && ++c[i] > s.circles_max) c[i++] = s.circles_min;
          if (i == c.size()) break;
        }
        continue;
      }
      Problem p(cfg, K);
      const std::size_t n = p.dimension();
      // Start points: the centre, then seeded uniform points; or the best distinct points of a global run.
      std::vector<std::vector<double>> starts;
      if (o.global == "multistart" || o.global == "none") {
        // Seeded uniform points in [0, 1) from core's portable generator: the same on every platform.
        core::SplitMix64 rng(o.seed * 1000003ULL + static_cast<std::uint64_t>(K));
        const int ns = o.global == "none" ? 1 : o.starts;
        for (int i = 0; i < ns; ++i) {
          std::vector<double> x(n, 0.5);
          if (i > 0)
            for (auto& v : x) v = core::uniform_from_bits(rng.next_u64());
          starts.push_back(x);
        }
      } else {
        run.stage(tag + ": global " + o.global);
        nlopt::srand(o.seed);
        std::vector<Runner::Point> log;
        run.nlopt_run(p, o.global, std::vector<double>(n, 0.5), o.global_evaluations, &log);
        std::stable_sort(log.begin(), log.end(), [](const auto& a, const auto& b) { return a.f < b.f; });
        for (const auto& pt : log) {
          if (static_cast<int>(starts.size()) >= o.starts) break;
          bool far = true;
          for (const auto& q : starts) {
            double d = 0.0;
            for (std::size_t j = 0; j < n; ++j) d = std::max(d, std::abs(pt.x[j] - q[j]));
            far = far && d > 0.1;
          }
          if (far) starts.push_back(pt.x);
        }
      }
      std::vector<Runner::Point> optima;
      for (std::size_t i = 0; i < starts.size(); ++i) {
        run.stage(tag + ": local " + std::to_string(i + 1) + (p.circles_variable() ? " (relaxed)" : ""));
        optima.push_back(run.nlopt_run(p, o.local, starts[i], o.local_evaluations));
      }
      if (!p.circles_variable()) {
        for (std::size_t i = 0; i < optima.size(); ++i) {
          const Evaluation e = p.evaluate(optima[i].x);
          cands.push_back({p.program(optima[i].x), e.status == EvalStatus::kOk ? e.measure : e.error,
                           e.measure, e.status, tag + ": local " + std::to_string(i + 1), -1});
        }
        continue;
      }
      // Round each relaxed optimum to its floor/ceil neighbours, score them at the optimum's angles and
      // masses, and polish the best distinct ones.
      run.stage(tag + ": rounding");
      struct Rounded {
        std::vector<int> circles;
        std::vector<double> x;
        double f;
        Program prog;
      };
      std::vector<Rounded> rounded;
      for (const auto& opt_pt : optima) {
        const auto xc = p.continuous_part(opt_pt.x);
        for (const auto& c : roundings(p.relaxed_circles(opt_pt.x), s.circles_min, s.circles_max)) {
          Problem pf(cfg, K, c);
          const Program prog = pf.program(xc);
          bool dup = false;
          for (const auto& r : rounded) dup = dup || same_program(r.prog, prog, cfg.identifiability);
          if (dup) continue;
          rounded.push_back({c, xc, run.eval(pf, xc), prog});
        }
      }
      std::stable_sort(rounded.begin(), rounded.end(),
                       [](const auto& a, const auto& b) { return a.f < b.f; });
      for (std::size_t i = 0; i < rounded.size() && static_cast<int>(i) < o.polish; ++i) {
        std::string name = tag + ": polish circles";
        for (int v : rounded[i].circles) name.append(" ").append(std::to_string(v));
        polish_fixed(K, rounded[i].circles, rounded[i].x, name);
      }
    }
  } catch (const StopRequested&) {
    res.stopped_by_time = true;
    res.warnings.push_back("stopped at optimizer.max_time_s = " + fmt(o.max_time_s) +
                           " s; the result is the best program found so far and depends on the speed");
  }

  std::stable_sort(cands.begin(), cands.end(),
                   [](const auto& a, const auto& b) { return a.error < b.error; });
  if (cands.empty() || cands.front().status != EvalStatus::kOk) {
    // No feasible polished program: fall back to the best feasible record, if any.
    throw core::InputError(
        "the bounds exclude every feasible program: no program the design tried is feasible (" +
        (cands.empty()                   ? std::string("none tried")
         : cands.front().program.empty() ? ""
                                         : describe(cands.front().program)) +
        "); check the angle bounds, the masses and the constraints");
  }
  // Identifiability: cluster the programs within best + tolerance.
  const double best = cands.front().error;
  std::vector<std::size_t> reps;
  Identifiability& id = res.identifiability;
  for (std::size_t i = 0; i < cands.size(); ++i) {
    if (cands[i].status != EvalStatus::kOk || cands[i].error > best + cfg.identifiability.tolerance) continue;
    ++id.equivalent;
    int cl = -1;
    for (std::size_t r = 0; r < reps.size() && cl < 0; ++r)
      if (same_program(cands[reps[r]].program, cands[i].program, cfg.identifiability))
        cl = static_cast<int>(r);
    if (cl < 0) {
      cl = static_cast<int>(reps.size());
      reps.push_back(i);
    }
    cands[i].cluster = cl;
  }
  id.distinct = static_cast<int>(reps.size());
  id.unique = id.distinct == 1;
  const std::size_t Kb = cands.front().program.size();
  Spread& sp = id.spread;
  for (std::size_t k = 0; k < Kb; ++k) {
    double amin = 1e300, amax = -1e300, cmin = 1e300, cmax = -1e300, mmin = 1e300, mmax = -1e300;
    for (std::size_t r : reps) {
      const Program& pr = cands[r].program;
      if (pr.size() != Kb) continue;
      amin = std::min(amin, pr[k].chute_angle_deg), amax = std::max(amax, pr[k].chute_angle_deg);
      cmin = std::min(cmin, pr[k].circles), cmax = std::max(cmax, pr[k].circles);
      mmin = std::min(mmin, pr[k].mass_per_circle_kg), mmax = std::max(mmax, pr[k].mass_per_circle_kg);
    }
    sp.angle_min_deg.push_back(amin), sp.angle_max_deg.push_back(amax);
    sp.circles_min.push_back(cmin), sp.circles_max.push_back(cmax);
    sp.mass_min_kg.push_back(mmin), sp.mass_max_kg.push_back(mmax);
  }
  const bool vol = cfg.objective.measure == Measure::kVolume;
  auto err_text = [&](double e) { return vol ? fmt(100.0 * e, 3) + " %" : fmt(1e3 * e, 3) + " mm"; };
  {
    std::ostringstream m;
    if (id.unique) {
      m << "identifiable: every program within " << err_text(cfg.identifiability.tolerance)
        << " of the best is the same program (angles within " << cfg.identifiability.angle_resolution_deg
        << " deg, same circles)";
    } else {
      m << "not identifiable: " << id.distinct << " different programs give the profile within "
        << err_text(cfg.identifiability.tolerance) << " of the best:";
      for (std::size_t r : reps)
        m << " [" << describe(cands[r].program) << ": " << err_text(cands[r].error) << "]";
    }
    id.summary = m.str();
  }

  res.candidates = cands;
  res.best = cands.front().program;
  res.best_error = cands.front().error;
  res.best_measure = cands.front().measure;
  {
    Problem pb(cfg, static_cast<int>(res.best.size()));
    res.grid = pb.grid();
    res.best_setup = pb.setup_for(res.best);
    Evaluation e = pb.evaluate(res.best, true);
    res.prediction = std::move(e.run);
  }
  if (res.best_error <= cfg.objective.accept) {
    res.status = "converged";
    res.message = "the best program matches the target within " + err_text(cfg.objective.accept) + " (" +
                  err_text(res.best_error) + ")";
  } else if (res.best_error > cfg.objective.unreachable_above) {
    res.status = "unreachable";
    res.message = "the target is unreachable with these bounds: the best program found (" +
                  describe(res.best) + ") misses it by " + err_text(res.best_error) +
                  ", above objective.unreachable_above = " + err_text(cfg.objective.unreachable_above);
  } else {
    res.status = "not_reached";
    res.message = "no program found within " + err_text(cfg.objective.accept) +
                  " of the target; the best misses by " + err_text(res.best_error);
  }
  res.history.finished = !res.stopped_by_time;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

// ---------------------------------------------------------------- history file

void save_history(const std::filesystem::path& path, const core::Provenance& prov, const History& h,
                  const std::function<void(core::H5Writer&)>& extra) {
  core::H5Writer w(path);
  w.provenance(prov);
  w.attr("/", "kind", std::string("design"));
  w.attr("/", "state", std::string(h.finished && extra ? "finished" : "running"));
  std::vector<std::string> keys, vals;
  for (const auto& [k, v] : h.signature) keys.push_back(k), vals.push_back(v);
  if (keys.empty()) keys.push_back(""), vals.push_back("");
  w.write_strings("/history/signature_keys", keys, "resolved config keys identifying the design set-up");
  w.write_strings("/history/signature_values", vals, "their values");
  w.write_strings("/history/stages", h.stages.empty() ? std::vector<std::string>{""} : h.stages,
                  "stage names in run order (index = /history/stage)");
  const std::size_t n = h.records.size();
  w.attr("/history", "evaluations", static_cast<std::int64_t>(n));
  if (n > 0) {
    std::vector<std::int64_t> stage, rings, dim, offs{0}, circ_offs{0}, circles, status;
    std::vector<double> x, error, measure, best;
    double b = std::numeric_limits<double>::infinity();
    for (const auto& r : h.records) {
      stage.push_back(r.stage), rings.push_back(r.rings), status.push_back(r.status);
      x.insert(x.end(), r.x.begin(), r.x.end());
      offs.push_back(static_cast<std::int64_t>(x.size()));
      for (int c : r.circles) circles.push_back(c);
      circ_offs.push_back(static_cast<std::int64_t>(circles.size()));
      error.push_back(r.error), measure.push_back(r.measure);
      if (r.status == 0) b = std::min(b, r.measure);
      best.push_back(b);
    }
    if (circles.empty()) circles.push_back(-1);
    w.write("/history/stage", stage, "1", "per evaluation: its stage (index into /history/stages)");
    w.write("/history/rings", rings, "1", "per evaluation: rings of the program");
    w.write("/history/x", x, "1", "unit-cube points, evaluation i at [x_offset[i], x_offset[i+1])");
    w.write("/history/x_offset", offs, "1", "offsets into /history/x");
    w.write("/history/fixed_circles", circles, "1",
            "fixed circle counts of the problem, evaluation i at [circles_offset[i], circles_offset[i+1])");
    w.write("/history/circles_offset", circ_offs, "1", "offsets into /history/fixed_circles");
    w.write("/history/error", error, "1",
            "what NLopt minimised (objective.search; penalised: 1e3 + violation, 1e4 when the model failed)");
    w.write("/history/measure", measure, "1",
            "raw measure: volume ratio (1) or RMS thickness error (m), see /result attribute measure_units");
    w.write("/history/status", status, "1", "0 feasible, 1 a constraint violated, 2 the model failed");
    w.write("/history/best_measure", best, "1", "best feasible measure so far (units as /history/measure)");
  }
  if (extra) extra(w);
  w.commit();
}

History History::load(const std::filesystem::path& path) {
  core::H5Reader r(path);
  if (!r.has_attr("/", "kind") || r.attr_string("/", "kind") != "design")
    throw core::InputError(path.string() + ": not a design history (root attribute kind != \"design\")");
  History h;
  const auto keys = r.strings("/history/signature_keys");
  const auto vals = r.strings("/history/signature_values");
  for (std::size_t i = 0; i < keys.size() && i < vals.size(); ++i)
    if (!keys[i].empty()) h.signature.emplace_back(keys[i], vals[i]);
  h.stages = r.strings("/history/stages");
  h.finished = r.attr_string("/", "state") == "finished";
  if (!r.exists("/history/stage")) return h;
  const auto stage = r.integers("/history/stage"), rings = r.integers("/history/rings");
  const auto offs = r.integers("/history/x_offset"), coffs = r.integers("/history/circles_offset");
  const auto circles = r.integers("/history/fixed_circles"), status = r.integers("/history/status");
  const auto x = r.doubles("/history/x"), error = r.doubles("/history/error"),
             measure = r.doubles("/history/measure");
  const std::size_t n = stage.size();
  if (rings.size() != n || offs.size() != n + 1 || coffs.size() != n + 1 || error.size() != n ||
      status.size() != n)
    throw core::InputError(path.string() + ": inconsistent design history (dataset sizes disagree)");
  for (std::size_t i = 0; i < n; ++i) {
    Record rec;
    rec.stage = static_cast<int>(stage[i]);
    rec.rings = static_cast<int>(rings[i]);
    rec.x.assign(x.begin() + offs[i], x.begin() + offs[i + 1]);
    for (auto k = coffs[i]; k < coffs[i + 1]; ++k)
      rec.circles.push_back(static_cast<int>(circles.at(static_cast<std::size_t>(k))));
    rec.error = error[i];
    rec.measure = measure[i];
    rec.status = static_cast<int>(status[i]);
    h.records.push_back(std::move(rec));
  }
  return h;
}

}  // namespace stockline::design
