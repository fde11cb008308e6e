#include "stockline/design/config.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "stockline/core/chute.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"
#include "stockline/core/units.hpp"
#include "stockline/growth/results_io.hpp"

namespace stockline::design {

namespace fs = std::filesystem;
using core::Range;

namespace {

std::string fmt(double v) { return core::format_g(v); }

fs::path resolve(const core::Section& s, const std::string& p) {
  fs::path f(p);
  if (f.is_absolute()) return f;
  return fs::path(s.source_name()).parent_path() / f;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  return out;
}

// CSV target: a header naming the columns (r_mm and z_mm, or r_mm and thickness_mm), one row per node;
// lines starting with '#' and blank lines are skipped.
void read_csv_target(Target& t) {
  std::ifstream in(t.file);
  if (!in) throw core::InputError(t.file.string() + ": cannot be read");
  const std::string want = t.profile == Profile::kStockLine ? "z_mm" : "thickness_mm";
  std::string line;
  int lineno = 0;
  int ir = -1, iv = -1;
  std::size_t ncol = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto cells = split_csv(line);
    if (ir < 0) {
      for (std::size_t c = 0; c < cells.size(); ++c) {
        if (cells[c] == "r_mm") ir = static_cast<int>(c);
        if (cells[c] == want) iv = static_cast<int>(c);
      }
      if (ir < 0 || iv < 0)
        throw core::InputError(t.file.string() + ":" + std::to_string(lineno) +
                               ": the header must name the columns r_mm and " + want +
                               " (target.profile = \"" +
                               (t.profile == Profile::kStockLine ? "stock-line" : "thickness") + "\")");
      ncol = cells.size();
      continue;
    }
    if (cells.size() != ncol)
      throw core::InputError(t.file.string() + ":" + std::to_string(lineno) + ": expected " +
                             std::to_string(ncol) + " columns, found " + std::to_string(cells.size()));
    double vals[2];
    const int idx[2] = {ir, iv};
    for (int k = 0; k < 2; ++k) {
      const std::string& s = cells[static_cast<std::size_t>(idx[k])];
      std::size_t used = 0;
      double v = 0.0;
      try {
        v = std::stod(s, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != s.size() || s.empty() || !std::isfinite(v))
        throw core::InputError(t.file.string() + ":" + std::to_string(lineno) + ": \"" + s +
                               "\" is not a finite number");
      vals[k] = v / 1000.0;
    }
    if (!t.r.empty() && !(vals[0] > t.r.back()))
      throw core::InputError(t.file.string() + ":" + std::to_string(lineno) +
                             ": r_mm must increase strictly from row to row");
    if (vals[0] < 0.0)
      throw core::InputError(t.file.string() + ":" + std::to_string(lineno) + ": r_mm is negative");
    t.r.push_back(vals[0]);
    t.value.push_back(vals[1]);
  }
  if (ir < 0) throw core::InputError(t.file.string() + ": empty (no header line)");
  if (t.r.size() < 2) throw core::InputError(t.file.string() + ": fewer than two rows of data");
}

// A growth file's model lines or a charging file's DEM lines: one circle's stock line (or its thickness over
// the file's initial line).
void read_lines_target(Target& t, const std::string& model, int circle) {
  growth::StockLineSet set;
  if (t.source == "growth") {
    std::vector<std::string> order;
    auto models = growth::read_growth_models(t.file, &order);
    auto it = models.find(model);
    if (it == models.end()) {
      std::string known;
      for (const auto& m : order) known += (known.empty() ? "" : ", ") + m;
      throw core::InputError(t.file.string() + ": no model \"" + model + "\" (target.model); the file has " +
                             known);
    }
    set = it->second;
  } else {
    set = growth::read_charging_lines(t.file);
  }
  const int n = static_cast<int>(set.circles.size());
  if (circle > n)
    throw core::InputError(t.file.string() + ": target.circle = " + std::to_string(circle) +
                           " but the file has " + std::to_string(n) + " circles");
  const int k = circle == 0 ? n : circle;
  const auto& line = set.circles[static_cast<std::size_t>(k - 1)];
  t.r = line.r;
  t.value = line.z;
  t.initial_r = set.initial_r;
  t.initial_z = set.initial_z;
  if (t.profile == Profile::kThickness) {
    if (set.initial_r.size() < 2)
      throw core::InputError(t.file.string() + ": no /initial stock line, so no thickness (target.profile)");
    for (std::size_t i = 0; i < t.r.size(); ++i) {
      // linear interpolation of the initial line, constant outside
      const auto& ir = set.initial_r;
      const auto& iz = set.initial_z;
      double z0;
      if (t.r[i] <= ir.front()) {
        z0 = iz.front();
      } else if (t.r[i] >= ir.back()) {
        z0 = iz.back();
      } else {
        const auto j = static_cast<std::size_t>(std::upper_bound(ir.begin(), ir.end(), t.r[i]) - ir.begin());
        const double w = (t.r[i] - ir[j - 1]) / (ir[j] - ir[j - 1]);
        z0 = iz[j - 1] + w * (iz[j] - iz[j - 1]);
      }
      t.value[i] -= z0;
    }
  }
  t.description = t.source + " file " + t.file.string() + (t.source == "growth" ? ", model " + model : "") +
                  ", circle " + std::to_string(k) + " of " + std::to_string(n);
}

AngleBounds read_bounds(core::Section& s, const std::string& key, const std::string& what) {
  const auto b = s.numbers(key, Range{0.0, 90.0, false, true}, 2, 2, what);
  if (!(b[0] <= b[1]))
    s.fail(key, "the lower bound " + fmt(b[0]) + " deg is above the upper bound " + fmt(b[1]) + " deg");
  return {b[0], b[1]};
}

}  // namespace

const std::vector<std::string>& growth_sections() {
  static const std::vector<std::string> s = {"furnace", "material",   "chute", "trajectory",
                                             "angles",  "stock_line", "solver"};
  return s;
}

DesignConfig parse_design_config(core::Section& root) {
  DesignConfig cfg;
  cfg.name = root.string_or("name", "design", "name of this design (free text)");
  cfg.optimizer.seed = static_cast<std::uint64_t>(root.integer_or(
      "seed", 1, 0, std::int64_t{1} << 62, "seed of the start points and stochastic algorithms"));

  // ---- furnace, material, chute, trajectory, stock line, angles, solver: as in a growth config ----
  core::Section an = growth::parse_growth_setup(root, cfg.growth);
  cfg.growth.name = cfg.name;
  if (cfg.growth.coefficients == "match")
    an.fail(
        "coefficients",
        "coefficients = \"match\" needs a law case at each ring's exact chute angle, which a design varies "
        "continuously; use \"surfaces\" (Eq. 10-13) or \"case\"");
  const growth::GrowthSetup& g = cfg.growth.setup;
  const double R = g.throat_radius_m;

  cfg.model = root.choice_or("model", "self-adaption", growth::model_names(),
                             "the stacking model that predicts each candidate program's stock line");

  // ---- target ----
  core::Section ta = root.table("target", "the profile the program should produce");
  Target& t = cfg.target;
  t.source =
      ta.choice("source", {"csv", "growth", "charging"},
                "where the target comes from: a CSV file, a `growth` result, or a DEM `charging` result");
  t.file = resolve(ta, ta.string("file", "the target file (relative paths from the config's folder)"));
  const std::string prof = ta.choice_or("profile", "stock-line", {"stock-line", "thickness"},
                                        "the target is the stock line z(r) after charging, or the layer "
                                        "thickness charged over the initial line");
  t.profile = prof == "thickness" ? Profile::kThickness : Profile::kStockLine;
  const std::string model =
      ta.string_or("model", "self-adaption", "source = \"growth\": the model whose lines");
  const int circle = static_cast<int>(
      ta.integer_or("circle", 0, 0, 1000000, "growth/charging source: the circle whose line (0: the last)"));
  t.r_min_m =
      ta.number_or("r_min_mm", 0.0, Range::non_negative(), "inner end of the radius range compared [mm]") /
      1000.0;
  t.r_max_m = ta.number_or("r_max_mm", R * 1000.0, Range::positive(),
                           "outer end of the radius range compared (default: the throat radius) [mm]") /
              1000.0;
  ta.finish();
  if (!(t.r_max_m > t.r_min_m))
    ta.fail("r_max_mm",
            "the radius range [" + fmt(t.r_min_m * 1e3) + ", " + fmt(t.r_max_m * 1e3) + "] mm is empty");
  if (t.r_max_m > R * (1.0 + 1e-9))
    ta.fail("r_max_mm", "the target range ends at r = " + fmt(t.r_max_m * 1e3) +
                            " mm, outside the throat (R = " + fmt(R * 1e3) + " mm)");
  if (!fs::exists(t.file)) ta.fail("file", "no such file: " + t.file.string());
  if (t.source == "csv") {
    read_csv_target(t);
    t.description = "CSV file " + t.file.string();
  } else {
    read_lines_target(t, model, circle);
  }
  // The target must lie in the throat: a profile given beyond the wall cannot be charged.
  if (t.r.back() > R * (1.0 + 1e-6))
    throw core::InputError(t.file.string() + ": the target profile reaches r = " + fmt(t.r.back() * 1e3) +
                           " mm, outside the throat (R = " + fmt(R * 1e3) + " mm in " + root.source_name() +
                           "): a target outside the throat cannot be charged");
  if (t.r.front() > t.r_min_m + 1e-9 || t.r.back() < t.r_max_m - 1e-9)
    throw core::InputError(t.file.string() + ": the target covers r = [" + fmt(t.r.front() * 1e3) + ", " +
                           fmt(t.r.back() * 1e3) + "] mm, not the whole range [" + fmt(t.r_min_m * 1e3) +
                           ", " + fmt(t.r_max_m * 1e3) + "] mm of target.r_min_mm / r_max_mm");

  // ---- program space ----
  core::Section pr = root.table("program", "the charging programs the design chooses from");
  ProgramSpace& p = cfg.program;
  if (pr.has("rings") && pr.has("rings_max"))
    pr.fail("rings_max", "give either rings or rings_min/rings_max");
  if (pr.has("rings_max")) {
    p.rings_min = static_cast<int>(pr.integer_or("rings_min", 1, 1, 12, "fewest rings tried"));
    p.rings_max = static_cast<int>(pr.integer("rings_max", 1, 12, "most rings tried"));
    if (p.rings_min > p.rings_max)
      pr.fail("rings_min", "rings_min = " + std::to_string(p.rings_min) +
                               " is above rings_max = " + std::to_string(p.rings_max));
  } else {
    p.rings_min = p.rings_max =
        static_cast<int>(pr.integer("rings", 1, 12, "number of rings (chute angles)"));
  }
  const std::string order = pr.choice_or("order", "descending", {"descending", "ascending", "free"},
                                         "order of the ring angles in charging order: descending (from the "
                                         "wall inwards, the usual practice), ascending, or free");
  p.order = order == "ascending" ? RingOrder::kAscending
            : order == "free"    ? RingOrder::kFree
                                 : RingOrder::kDescending;
  p.min_angle_step_deg = pr.number_or("min_angle_step_deg", 1.0, Range::non_negative(),
                                      "ordered rings: consecutive angles at least this far apart [deg]");
  auto per_ring =
      pr.tables("ring", 0, "optional per-ring angle bounds, one table per ring in charging order");
  if (!per_ring.empty()) {
    if (pr.has("chute_angle_deg"))
      pr.fail("chute_angle_deg", "give the angle bounds either for all rings here or per [[program.ring]]");
    if (static_cast<int>(per_ring.size()) != p.rings_max)
      pr.fail("ring", "expected " + std::to_string(p.rings_max) +
                          " [[program.ring]] tables (one per ring), found " +
                          std::to_string(per_ring.size()));
    for (auto& r : per_ring) {
      p.angle_bounds.push_back(read_bounds(r, "chute_angle_deg", "bounds of this ring's chute angle [deg]"));
      r.finish();
    }
  } else {
    const AngleBounds b = read_bounds(pr, "chute_angle_deg", "bounds of every ring's chute angle [deg]");
    p.angle_bounds.assign(static_cast<std::size_t>(p.rings_max), b);
  }
  const auto cb = pr.numbers("circles", Range{1.0, 1000.0, false, false}, 2, 2,
                             "bounds of the integer number of circles per ring [min, max]");
  if (cb[0] != std::floor(cb[0]) || cb[1] != std::floor(cb[1]) || cb[0] > cb[1])
    pr.fail("circles",
            "expected two whole numbers min <= max, found [" + fmt(cb[0]) + ", " + fmt(cb[1]) + "]");
  p.circles_min = static_cast<int>(cb[0]);
  p.circles_max = static_cast<int>(cb[1]);
  const int mass_keys = (pr.has("mass_per_circle_kg") ? 1 : 0) +
                        (pr.has("mass_per_circle_bounds_kg") ? 1 : 0) + (pr.has("batch_mass_kg") ? 1 : 0);
  if (mass_keys != 1)
    pr.fail(pr.has("batch_mass_kg") ? "batch_mass_kg" : "mass_per_circle_kg",
            "give exactly one of mass_per_circle_kg (the same in every ring), mass_per_circle_bounds_kg "
            "([lo, hi]: "
            "a variable per ring) and batch_mass_kg (split evenly over all circles)");
  if (pr.has("batch_mass_kg")) {
    p.mass = MassMode::kBatch;
    p.batch_mass_kg =
        pr.number("batch_mass_kg", Range::positive(), "total batch, split evenly over all circles [kg]");
  } else if (pr.has("mass_per_circle_bounds_kg")) {
    const auto m = pr.numbers("mass_per_circle_bounds_kg", Range::positive(), 2, 2,
                              "bounds [lo, hi] of each ring's mass per circle (a variable per ring) [kg]");
    if (!(m[0] < m[1])) pr.fail("mass_per_circle_bounds_kg", "expected lo < hi");
    p.mass = MassMode::kPerRing;
    p.mass_lo_kg = m[0];
    p.mass_hi_kg = m[1];
  } else {
    p.mass = MassMode::kFixed;
    p.mass_per_circle_kg =
        pr.number("mass_per_circle_kg", Range::positive(), "mass per circle in every ring [kg]");
  }
  pr.finish();
  // Bounds must leave at least one program: the chute tip inside the throat, the ring order feasible.
  for (std::size_t k = 0; k < p.angle_bounds.size(); ++k) {
    core::Chute at = g.chute;
    at.inclination_rad = core::deg_to_rad(p.angle_bounds[k].hi_deg);
    const double tip = at.tip_radius_m();
    if (tip >= R)
      pr.fail(per_ring.empty() ? "chute_angle_deg" : "ring",
              "at " + fmt(p.angle_bounds[k].hi_deg) + " deg the chute tip (r = " + fmt(tip * 1e3) +
                  " mm) is outside the throat (R = " + fmt(R * 1e3) + " mm)");
  }
  if (p.order != RingOrder::kFree) {
    // Each ring needs room for the later ones at min_angle_step_deg apart.
    const int K = p.rings_max;
    std::vector<AngleBounds> b = p.angle_bounds;
    if (p.order == RingOrder::kAscending) std::reverse(b.begin(), b.end());
    double lower = 0.0;
    for (int k = K - 1; k >= 0; --k) {
      const AngleBounds& bk = b[static_cast<std::size_t>(k)];
      lower = k == K - 1 ? bk.lo_deg : std::max(bk.lo_deg, lower + p.min_angle_step_deg);
      if (lower > bk.hi_deg + 1e-12)
        pr.fail(per_ring.empty() ? "chute_angle_deg" : "ring",
                "the bounds exclude every program: " + std::to_string(K) + " rings in " + order +
                    " order at least " + fmt(p.min_angle_step_deg) +
                    " deg apart do not fit in the angle bounds (a ring would need " + fmt(lower) +
                    " deg, above its upper bound " + fmt(bk.hi_deg) +
                    " deg); widen the bounds, lower program.min_angle_step_deg or use fewer rings");
    }
  }

  // ---- objective ----
  core::Section ob = root.table_or_empty("objective", "what is minimised");
  const std::string meas = ob.choice_or(
      "measure", "volume", {"volume", "thickness"},
      "volume: revolved volume between predicted and target line (Eq. 14-17) over the target's volume; "
      "thickness: area-weighted RMS thickness difference");
  cfg.objective.measure = meas == "thickness" ? Measure::kThickness : Measure::kVolume;
  const std::string search = ob.choice_or(
      "search", "mean-square", {"mean-square", "measure"},
      "what NLopt minimises: the area-weighted mean square of the profile difference (smooth), or the "
      "measure itself (Eq. 14-17 is V-shaped at its minimum, which stalls the local algorithms)");
  cfg.objective.search = search == "measure" ? Search::kMeasure : Search::kMeanSquare;
  const bool vol = cfg.objective.measure == Measure::kVolume;
  cfg.objective.accept =
      ob.number_or(vol ? "accept" : "accept_mm", vol ? 0.01 : 1.0, Range::positive(),
                   vol ? "a program matches the target when its volume ratio is below this (0.01 = 1 %)"
                       : "a program matches the target when its RMS thickness error is below this [mm]") *
      (vol ? 1.0 : 1e-3);
  cfg.objective.unreachable_above =
      ob.number_or(vol ? "unreachable_above" : "unreachable_above_mm", vol ? 0.5 : 20.0, Range::positive(),
                   "best error above this: the target is unreachable with these bounds (exit 2)") *
      (vol ? 1.0 : 1e-3);
  ob.finish();
  if (cfg.objective.unreachable_above <= cfg.objective.accept)
    ob.fail(vol ? "unreachable_above" : "unreachable_above_mm", "must be above accept");

  // ---- constraints ----
  core::Section co = root.table_or_empty("constraints", "what a feasible program must keep");
  cfg.constraints.chute_clearance_m =
      co.number_or("chute_clearance_mm", 0.0, Range::non_negative(),
                   "the bed stays at least this far below the lowest chute tip of the program [mm]") /
      1000.0;
  cfg.constraints.inside_throat = co.boolean_or(
      "inside_throat", true,
      "every flow line lands on the bed inside the throat (a line clipped at the wall is infeasible)");
  co.finish();

  // ---- optimiser ----
  core::Section op = root.table_or_empty("optimizer", "NLopt: a global stage, then local runs");
  OptimizerSpec& o = cfg.optimizer;
  o.global =
      op.choice_or("global", "multistart", {"multistart", "GN_DIRECT_L", "GN_CRS2_LM", "GN_ISRES", "none"},
                   "global stage: local runs from seeded start points, or an NLopt global algorithm whose "
                   "best points start the local runs");
  o.local = op.choice_or("local", "LN_BOBYQA", {"LN_BOBYQA", "LN_NELDERMEAD", "LN_SBPLX", "LN_COBYLA"},
                         "NLopt local algorithm (derivative-free)");
  o.starts = static_cast<int>(op.integer_or("starts", 6, 1, 10000, "local runs of the global stage"));
  o.global_evaluations = static_cast<int>(
      op.integer_or("global_evaluations", 400, 1, 100000000, "GN_* global stage: evaluation budget"));
  o.local_evaluations =
      static_cast<int>(op.integer_or("local_evaluations", 120, 1, 100000000, "budget of each local run"));
  o.polish = static_cast<int>(
      op.integer_or("polish", 3, 1, 10000, "integers = relax: rounded candidates polished by a local run"));
  o.xtol = op.number_or("xtol", 1e-4, Range::positive(), "NLopt xtol_abs on the unit-cube variables");
  const std::string ints = op.choice_or("integers", "relax", {"relax", "enumerate"},
                                        "circles per ring: relaxed (partial last circle) then rounded to the "
                                        "floor/ceil neighbours, or every combination enumerated");
  o.integers = ints == "enumerate" ? Integers::kEnumerate : Integers::kRelax;
  o.max_combinations = static_cast<int>(op.integer_or(
      "max_combinations", 256, 1, 1000000, "integers = enumerate: largest integer space accepted"));
  o.max_time_s =
      op.number_or("max_time_s", 0.0, Range::non_negative(),
                   "wall-time limit of one invocation (0: none; a limit makes the result depend on speed)");
  op.finish();

  // ---- identifiability ----
  core::Section id = root.table_or_empty("identifiability", "when do two programs give the same profile");
  cfg.identifiability.tolerance =
      id.number_or(vol ? "tolerance" : "tolerance_mm",
                   vol ? cfg.objective.accept : cfg.objective.accept * 1e3, Range::positive(),
                   "programs within the best error + this give the same profile (default: accept)") *
      (vol ? 1.0 : 1e-3);
  cfg.identifiability.angle_resolution_deg = id.number_or("angle_resolution_deg", 0.5, Range::positive(),
                                                          "angles closer than this are the same [deg]");
  cfg.identifiability.mass_resolution =
      id.number_or("mass_resolution", 0.05, Range::positive(),
                   "masses per circle closer than this (relative) are the same");
  id.finish();
  root.finish();

  if (o.integers == Integers::kEnumerate && p.circles_max > p.circles_min) {
    double combos = 0.0;
    for (int K = p.rings_min; K <= p.rings_max; ++K) combos += std::pow(p.circles_max - p.circles_min + 1, K);
    if (combos > o.max_combinations)
      throw core::InputError(
          root.source_name() + ": optimizer.integers = \"enumerate\" gives " + fmt(combos) +
          " integer combinations, above optimizer.max_combinations = " + std::to_string(o.max_combinations) +
          "; use integers = \"relax\" or narrow program.circles");
  }
  return cfg;
}

}  // namespace stockline::design
