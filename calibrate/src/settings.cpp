#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "stockline/calibrate/config.hpp"

namespace stockline::calibrate {

namespace {
// Index of the parameter named `name` (its key path or its alias), or specs.size().
std::size_t find_parameter(const std::vector<ParameterSpec>& specs, const std::string& name) {
  for (std::size_t i = 0; i < specs.size(); ++i)
    if (specs[i].name == name || (!specs[i].alias.empty() && specs[i].alias == name)) return i;
  return specs.size();
}
std::string known_list(const std::vector<ParameterSpec>& specs) {
  std::string list;
  for (const auto& p : specs)
    list += (list.empty() ? "" : ", ") + p.name + (p.alias.empty() ? "" : " (" + p.alias + ")");
  return list;
}
}  // namespace

Settings parse_settings(core::Section& root, const Objective& objective,
                        const std::vector<std::string>& wanted) {
  const auto& specs = objective.parameters();
  Settings s;
  s.target_deg = root.number_or("target_angle_deg", 34.0, core::Range{0.0, 90.0, true, true},
                                "measured angle of repose to match (deg); the seed's coke: 34");
  const auto R = root.integer_or("replicates", 4, 2, 64, "replicates per evaluation (common random numbers)");
  const auto seed =
      root.integer_or("seed", 1, 0, std::int64_t{1} << 40, "first common seed; seeds seed .. seed+R-1");
  const auto R2 =
      root.integer_or("recheck_replicates", R, 1, 64, "replicates of the final re-check with fresh seeds");
  const auto seed2 = root.integer_or("recheck_seed", seed + 1000, 0, std::int64_t{1} << 40,
                                     "first fresh seed of the re-check; must not overlap the common seeds");
  for (std::int64_t i = 0; i < R; ++i) s.seeds.push_back(static_cast<std::uint64_t>(seed + i));
  for (std::int64_t i = 0; i < R2; ++i) s.recheck_seeds.push_back(static_cast<std::uint64_t>(seed2 + i));
  if (seed2 < seed + R && seed2 + R2 > seed)
    root.fail("recheck_seed", "the re-check seeds " + std::to_string(seed2) + ".." +
                                  std::to_string(seed2 + R2 - 1) + " overlap the common seeds " +
                                  std::to_string(seed) + ".." + std::to_string(seed + R - 1) +
                                  "; the re-check needs fresh seeds");

  s.fixed_values.resize(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) s.fixed_values[i] = specs[i].nominal;

  if (wanted.empty()) root.fail("calibrate", "expected at least one parameter name");
  auto ptab = root.table_or_empty("parameter", "bounds, start and tolerance per calibrated parameter");
  std::set<std::size_t> seen;
  for (const auto& name : wanted) {
    const std::size_t idx = find_parameter(specs, name);
    if (idx == specs.size()) {
      std::string hint;
      std::size_t best = 4;
      for (const auto& sp : specs)
        for (const auto& nm : {sp.name, sp.alias})
          if (const auto d = core::edit_distance(name, nm); !nm.empty() && d < best) best = d, hint = nm;
      root.fail("calibrate",
                "unknown parameter name \"" + name + "\" (known to the " + objective.name() +
                    " objective: " + known_list(specs) +
                    (objective.name() == "repose" ? "; or any numeric key path of the scene" : "") + ")" +
                    (hint.empty() ? "" : "; did you mean \"" + hint + "\"?"));
    }
    if (!seen.insert(idx).second) root.fail("calibrate", "parameter \"" + name + "\" is listed twice");
    const auto& sp = specs[idx];
    // The bounds table may be named by the key path or by the alias, not both.
    const bool by_name = ptab.has(sp.name), by_alias = !sp.alias.empty() && ptab.has(sp.alias);
    if (by_name && by_alias)
      ptab.fail(sp.alias, "the bounds of " + sp.name + " are given twice (as " + sp.name + " and as " +
                              sp.alias + "); keep one");
    const std::string tname = by_alias ? sp.alias : sp.name;
    auto p = ptab.table_or_empty(tname, "bounds of " + sp.name);
    const core::Range allowed = core::Range::closed(sp.allowed_min, sp.allowed_max);
    if (!std::isfinite(sp.default_lower) || !std::isfinite(sp.default_upper))
      for (const char* k : {"lower", "upper"})
        if (!p.has(k))
          p.fail(k, std::string("missing: ") + sp.name +
                        " has no default search bounds, give both lower and upper (its value in the scene: " +
                        std::to_string(sp.nominal) + ")");
    FreeParameter f;
    f.index = idx;
    f.lower = p.number_or("lower", sp.default_lower, allowed, "lower search bound");
    f.upper = p.number_or("upper", sp.default_upper, allowed, "upper search bound");
    if (!(f.lower < f.upper)) {
      std::ostringstream m;
      m << "bounds reversed or empty: lower " << f.lower << " must be below upper " << f.upper;
      p.fail(p.has("upper") ? "upper" : "lower", m.str());
    }
    f.start =
        p.number_or("start", std::clamp(sp.nominal, f.lower, f.upper), core::Range::closed(f.lower, f.upper),
                    "start value (default: the nominal value, kept inside the bounds)");
    f.tolerance =
        p.number_or("tolerance", 0.01 * (f.upper - f.lower), core::Range{0.0, f.upper - f.lower, true, true},
                    "stopping tolerance on the parameter (absolute; default 1 % of the range)");
    s.fixed_values[idx] = f.start;
    p.finish();
    s.free.push_back(f);
  }
  ptab.finish();

  auto opt = root.table_or_empty("optimizer", "NLopt settings");
  s.algorithm = opt.choice_or("algorithm", "LN_BOBYQA", supported_algorithms(), "NLopt algorithm");
  s.max_evaluations = static_cast<int>(
      opt.integer_or("max_evaluations", 12, 1, 100000, "NLopt evaluation budget (optimise phase)"));
  s.max_time_s = opt.number_or("max_time_s", 0.0, core::Range::non_negative(),
                               "wall-time budget of one invocation (s); 0: none");
  s.initial_step = opt.number_or("initial_step", 0.1, core::Range::open_closed(0.0, 0.5),
                                 "first step, as a fraction of each range");
  s.stop_within_noise = opt.number_or(
      "stop_within_noise", 1.0, core::Range::non_negative(),
      "stop once |mean - target| <= this x the noise floor, 2 pooled standard errors (0: never)");
  s.start_from_scan =
      opt.boolean_or("start_from_scan", true, "one parameter: start where the scan line crosses the target");
  opt.finish();

  auto scan = root.table_or_empty("scan", "sensitivity scan before optimising");
  s.scan = scan.boolean_or("enabled", true, "scan across the bounds before optimising");
  s.scan_points = static_cast<int>(
      scan.integer_or("points", 2, 2, 33, "scan points across the bounds (both bounds included)"));
  s.identifiable_factor =
      scan.number_or("identifiable_factor", 2.0, core::Range::positive(),
                     "identifiable iff the angle changes by at least this x the noise across the bounds");
  std::vector<std::string> default_cands;
  for (const auto& p : specs)
    if (p.scan_candidate) default_cands.push_back(p.name);
  const auto cands =
      scan.strings_or("candidates", default_cands, "other parameters to scan when one is not identifiable");
  for (const auto& c : cands) {
    const std::size_t idx = find_parameter(specs, c);
    if (idx == specs.size() || !std::isfinite(specs[idx].default_lower))
      scan.fail("candidates", "unknown parameter '" + c +
                                  "' (candidates need default bounds; known: " + known_list(specs) + ")");
    s.candidates.push_back(idx);
  }
  const auto fb = scan.strings_or("fallback", {},
                                  "parameters calibrated instead (default bounds, in the same history) when "
                                  "the scan finds the calibrated "
                                  "one not identifiable or the target out of its reach; empty: stop there");
  for (const auto& c : fb) {
    const std::size_t idx = find_parameter(specs, c);
    if (idx == specs.size() || !std::isfinite(specs[idx].default_lower))
      scan.fail("fallback", "unknown parameter '" + c +
                                "' (a fallback needs default bounds; known: " + known_list(specs) + ")");
    for (const auto& f : s.free)
      if (f.index == idx) scan.fail("fallback", "'" + c + "' is calibrated already");
    s.fallback.push_back(idx);
  }
  scan.finish();
  return s;
}

}  // namespace stockline::calibrate
