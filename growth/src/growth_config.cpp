#include "stockline/growth/growth_config.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <tuple>

#include "stockline/core/charging_result.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"
#include "stockline/core/store.hpp"
#include "stockline/core/units.hpp"

namespace stockline::growth {

namespace fs = std::filesystem;
using core::Range;

namespace {

fs::path resolve(const core::Section& s, const std::string& p) {
  fs::path f(p);
  if (f.is_absolute()) return f;
  const fs::path base = fs::path(s.source_name()).parent_path();
  return base / f;
}

std::string fmt(double v) { return core::format_g(v); }

}  // namespace

core::Section parse_growth_setup(core::Section& root, GrowthConfig& cfg) {
  GrowthSetup& g = cfg.setup;
  // ---- furnace ----
  core::Section fu = root.table("furnace", "furnace geometry (model scale)");
  g.throat_radius_m =
      fu.number("throat_radius_mm", Range::positive(), "throat radius R: the bed ends at this wall [mm]") /
      1000.0;
  g.pivot_height_m = fu.number_or("pivot_height_mm", 259.3, Range::non_negative(),
                                  "chute pivot height above the zero stock line [mm]") /
                     1000.0;
  g.stock_line_depth_m = fu.number("stock_line_depth_mm", Range::non_negative(),
                                   "initial stock surface (z = 0) below the zero stock line [mm]") /
                         1000.0;
  fu.finish();

  // ---- material ----
  core::Section ma = root.table("material", "burden material");
  cfg.density_from_dem =
      ma.boolean_or("bulk_density_from_dem", false,
                    "take the bulk density from trajectory.dem_file (its bulk_density_kg_per_m3, measured "
                    "under the DEM stock line), so that V_k = m_k / rho is the DEM's charged volume");
  if (cfg.density_from_dem && ma.has("bulk_density_kg_per_m3"))
    ma.fail("bulk_density_kg_per_m3", "give either bulk_density_kg_per_m3 or bulk_density_from_dem = true");
  if (!cfg.density_from_dem)
    g.bulk_density = ma.number("bulk_density_kg_per_m3", Range::positive(),
                               "bulk density of the bed: V_k = m_k / rho [kg/m^3]");
  g.phi0_deg = ma.number("phi0_deg", Range{0.0, 90.0, true, true},
                         "natural repose angle phi0 (coefficient surfaces and both baselines) [deg]");
  ma.finish();

  // ---- chute ----
  core::Section ch = root.table("chute", "rotating chute");
  g.chute.length_m =
      ch.number("length_mm", Range::positive(), "chute length L from the pivot to the tip [mm]") / 1000.0;
  g.chute.floor_offset_m = ch.number_or("floor_offset_mm", 0.0, Range::any(),
                                        "floor offset e below the line through the pivot [mm]") /
                           1000.0;
  g.chute.omega_rad_per_s = core::rpm_to_rad_per_s(
      ch.number("speed_rpm", Range::positive(), "rotation speed n [rpm]; one circle takes 60/n s"));
  g.chute.friction =
      ch.number("friction", Range::non_negative(), "friction coefficient mu between burden and chute");
  const bool has_v0 = ch.has("entry_speed_m_per_s"), has_drop = ch.has("feed_drop_mm");
  if (has_v0 && has_drop)
    ch.fail("feed_drop_mm", "give either entry_speed_m_per_s or feed_drop_mm, not both");
  g.chute.entry_speed_m_per_s = ch.number_or("entry_speed_m_per_s", 0.0, Range::non_negative(),
                                             "burden speed along the chute at the pivot, v0 [m/s]");
  if (has_drop)
    g.feed_drop_m =
        ch.number("feed_drop_mm", Range::non_negative(),
                  "free fall from the feeding pipe onto the chute: v0 = cos(alpha) sqrt(2 g h) [mm]") /
        1000.0;
  const std::string nl =
      ch.choice_or("normal_load", "magnitude", {"floor", "floor-plus-coriolis", "magnitude"},
                   "normal load in the friction term: N_b (closed form), N_b + N_s, or "
                   "sqrt(N_b^2 + N_s^2) (ODE)");
  g.chute.normal_load = nl == "floor"                 ? NormalLoad::kFloor
                        : nl == "floor-plus-coriolis" ? NormalLoad::kFloorPlusCoriolis
                                                      : NormalLoad::kMagnitude;
  g.chute.ode_steps =
      static_cast<int>(ch.integer_or("ode_steps", 400, 1, 1000000, "RK4 steps along the chute (ODE forms)"));
  ch.finish();

  // ---- trajectory ----
  core::Section tr = root.table_or_empty("trajectory", "free fall and the edges of the stream");
  std::string dem_file = tr.string_or("dem_file", "",
                                      "DEM `charging` HDF5 result (landing radii per circle, "
                                      "optional initial stock line)");
  const std::string edges =
      tr.choice_or("edges", dem_file.empty() ? "stream" : "dem", {"stream", "dem"},
                   "edges of the stream: stream-thickness model, or 3 % points of the DEM "
                   "radial mass fraction (default: dem when dem_file is given)");
  g.edges = edges == "dem" ? EdgeSource::kDem : EdgeSource::kStream;
  g.stream.width_m =
      tr.number_or("stream_width_mm", 42.0, Range::positive(),
                   "channel width in the stream-thickness model d = W / (rho v_c width) [mm]") /
      1000.0;
  g.stream.speed_spread = tr.number_or("speed_spread", 0.0, Range{0.0, 1.0, false, true},
                                       "relative speed spread of the edge lines (lower 1-f, upper 1+f)");
  cfg.dem_threshold =
      tr.number_or("dem_threshold", 0.03, Range{0.0, 1.0, true, true},
                   "mass fraction per radial bin that marks the stream edges (the seed: 3 %)");
  cfg.dem_edges = core::landing_method(tr.choice_or(
      "dem_edge_method", "walk", {"walk", "cumulative"},
      "edges = dem: the seed's walk from the maximum to the dem_threshold points, or the "
      "dem_threshold and 1 - dem_threshold quantiles of the cumulative mass (core/landing.hpp)"));
  const std::vector<std::string> edge_files = tr.strings_or(
      "dem_edge_files", {},
      "edges = dem: further DEM `charging` runs of the same case (other seeds); each circle's radial mass "
      "fraction is the mean over dem_file and these before the edges and centroid are taken (program, "
      "density and initial line stay dem_file's)");
  cfg.dem_edge_mean_of_edges =
      tr.choice_or(
          "dem_edge_average", "fraction", {"fraction", "edges"},
          "with dem_edge_files: the edges of the runs' mean mass fraction, or the mean of each run's "
          "edges and centroid") == "edges";
  g.dem_centroid = tr.boolean_or("dem_centroid", true,
                                 "edges = dem: the centroid at the DEM maximum (else the chute model)");
  const std::string drag =
      tr.choice_or("drag", "none", {"none", "quadratic"}, "gas drag in free fall (off: the seed's choice)");
  g.drag.on = drag == "quadratic";
  g.drag.coefficient_per_m = tr.number_or("drag_coefficient_per_m", 0.0, Range::non_negative(),
                                          "k in a = g - k |v| v (drag = quadratic) [1/m]");
  if (g.drag.on && !(g.drag.coefficient_per_m > 0.0))
    tr.fail("drag_coefficient_per_m", "drag = \"quadratic\" needs drag_coefficient_per_m > 0");
  tr.finish();
  if (g.edges == EdgeSource::kDem && dem_file.empty())
    tr.fail("edges", "edges = \"dem\" needs trajectory.dem_file (a DEM `charging` HDF5 result)");

  // ---- stock line ----
  core::Section sl = root.table_or_empty("stock_line", "stock-line grid and boundaries");
  g.nodes =
      static_cast<std::size_t>(sl.integer_or("nodes", 500, 3, 1000000, "nodes from the axis to the wall"));
  const std::string init =
      sl.choice_or("initial", "flat", {"flat", "dem"},
                   "initial stock line: flat at z = 0, or /initial of trajectory.dem_file");
  cfg.initial_from_dem = init == "dem";
  if (cfg.initial_from_dem && dem_file.empty())
    sl.fail("initial", "initial = \"dem\" needs trajectory.dem_file");
  const std::string lo =
      sl.choice_or("landing_outside", "error", {"error", "clip"},
                   "a flow line reaching the throat wall above the bed: error, or clip at the wall");
  g.landing_outside = lo == "clip" ? LandingOutside::kClip : LandingOutside::kError;
  sl.finish();

  if (cfg.density_from_dem && dem_file.empty())
    tr.fail("dem_file", "material.bulk_density_from_dem = true needs trajectory.dem_file");
  if (!dem_file.empty()) {
    cfg.dem_file = resolve(tr, dem_file);
    if (!fs::exists(cfg.dem_file)) tr.fail("dem_file", "no such file: " + cfg.dem_file.string());
  }
  if (!edge_files.empty() && g.edges != EdgeSource::kDem)
    tr.fail("dem_edge_files", "dem_edge_files needs edges = \"dem\" and trajectory.dem_file");
  for (const auto& f : edge_files) {
    cfg.dem_edge_files.push_back(resolve(tr, f));
    if (!fs::exists(cfg.dem_edge_files.back()))
      tr.fail("dem_edge_files", "no such file: " + cfg.dem_edge_files.back().string());
  }

  // ---- angles ----
  core::Section an = root.table("angles", "repose-angle laws (Eq. 9-13)");
  const bool has_file = an.has("law_file"), has_inline = an.has("law");
  if (has_file == has_inline)
    an.fail(has_file ? "law" : "law_file",
            "give the angle laws either as law_file (an angle-law file) or as an inline [angles.law] table, "
            "exactly one of them");
  if (has_file) {
    const std::string name = an.string("law_file", "angle-law file (kind = \"angle-law\")");
    if (name.empty()) an.fail("law_file", "is empty: expected the path of an angle-law file");
    const fs::path p = resolve(an, name);
    if (!fs::exists(p)) an.fail("law_file", "no such file: " + p.string());
    if (fs::is_directory(p)) an.fail("law_file", p.string() + " is a folder, expected an angle-law file");
    cfg.law = read_angle_law_file(p);
    cfg.law_origin = p.string();
  } else {
    core::Section law = an.table("law", "inline angle law in the angle-law format (without `kind`)");
    cfg.law = parse_angle_law(law);
    cfg.law_origin = "<inline [angles.law]>";
  }
  const std::vector<std::string> modes = {"surfaces", "case", "match"};
  cfg.coefficients = an.choice_or("coefficients", cfg.law.surfaces ? "surfaces" : "match", modes,
                                  "a, b from the coefficient surfaces, from the named case, or from the case "
                                  "matching phi0 and each ring's chute angle");
  std::string case_name = an.string_or("case", "", "coefficients = \"case\": the case name (e.g. NA-3)");
  g.length_scale =
      an.number_or("length_scale", cfg.law.length_scale, Range::positive(),
                   "h_law = length_scale * h_model (default: the law file's; 15 for the seed's laws)");
  g.ceiling_deg =
      an.number_or("ceiling_deg", cfg.law.angle_ceiling_deg.value_or(90.0), Range::open_closed(0.0, 90.0),
                   "no predicted repose angle above this (default: the law file's, else 90) [deg]");
  const std::string ph = an.choice_or(
      "packing_height", "stock-line-apex", {"stock-line-apex", "above-initial-line", "above-base-level"},
      "packing height h: the apex of the new stock line above the initial line (as the DEM monitors and "
      "the refit measure it), or the moved centroid point above the initial line, or above z = 0");
  g.packing_height = ph == "above-base-level"     ? PackingHeight::kAboveBaseLevel
                     : ph == "above-initial-line" ? PackingHeight::kAboveInitialLine
                                                  : PackingHeight::kStockLineApex;
  g.min_law_height = an.number_or(
      "min_law_height_m", 0.0, Range::non_negative(),
      "law scale: below this packing height the angles are held at phi(min_law_height_m) instead of "
      "falling to phi(0) = 0 (set it to the smallest height the laws were fitted on) [m]");
  const Range prescribed_range{-std::numeric_limits<double>::infinity(), 90.0, false, false};
  for (auto [key, side, out] : {std::tuple{"prescribed_phi_in_deg", "inner", &g.prescribed_phi_in_deg},
                                std::tuple{"prescribed_phi_out_deg", "outer", &g.prescribed_phi_out_deg}}) {
    *out = an.numbers_or(key, {}, prescribed_range, 0, 100000,
                         std::string("self-adaption: the ") + side +
                             " flank angle of circle k + 1 at index k instead of the law's (e.g. the DEM "
                             "reference's measured angles, to separate the laws' error from the rest); a "
                             "negative entry, and circles past the end, keep the law's [deg]");
    for (double& x : *out)
      if (x < 0.0) x = std::numeric_limits<double>::quiet_NaN();
  }
  if (cfg.coefficients == "surfaces" && !cfg.law.surfaces)
    an.fail("coefficients", "coefficients = \"surfaces\" but " + cfg.law_origin + " has no [surfaces]");
  if (cfg.coefficients == "case" && case_name.empty())
    an.fail("case", "coefficients = \"case\" needs a case name");
  if (cfg.coefficients == "case" && !cfg.law.find_case(case_name)) {
    std::string known;
    for (const auto& c : cfg.law.cases) known += (known.empty() ? "" : ", ") + c.name;
    an.fail("case", "no case \"" + case_name + "\" in " + cfg.law_origin +
                        " (cases: " + (known.empty() ? "none" : known) + ")");
  }
  an.finish();

  // ---- solver ----
  core::Section so = root.table_or_empty("solver", "mass balance per circle");
  g.volume_tolerance = so.number_or("volume_tolerance", 1e-3, Range{0.0, 0.5, true, false},
                                    "|V - V_k| / V_k accepted (the seed: 1e-3)");
  g.max_iterations =
      static_cast<int>(so.integer_or("max_iterations", 200, 5, 100000, "root-finder iterations per circle"));
  so.finish();
  cfg.case_name = case_name;
  return an;
}

GrowthConfig parse_growth_config(core::Section& root) {
  GrowthConfig cfg;
  GrowthSetup& g = cfg.setup;
  cfg.name = root.string_or("name", "growth", "name of this run (free text)");
  core::Section an = parse_growth_setup(root, cfg);

  g.models = root.strings_or("models", model_names(), "models to run: self-adaption, one-line, two-line");
  if (g.models.empty()) root.fail("models", "no model to run; known: self-adaption, one-line, two-line");
  for (const auto& m : g.models)
    if (std::find(model_names().begin(), model_names().end(), m) == model_names().end())
      root.fail("models", "unknown model \"" + m + "\"; known: self-adaption, one-line, two-line");

  // ---- charging program ----
  core::Section cp = root.table("charging", "the charging program: rings of circles");
  std::optional<double> batch, rate;
  if (cp.has("batch_mass_kg")) batch = cp.number("batch_mass_kg", Range::positive(), "batch mass [kg]");
  if (cp.has("discharge_rate_kg_per_s"))
    rate = cp.number("discharge_rate_kg_per_s", Range::positive(),
                     "discharge rate [kg/s]; mass per circle = rate * 60/n");
  cfg.program_from_dem =
      cp.boolean_or("from_dem", false,
                    "take the program from trajectory.dem_file: its circles, each at its own chute "
                    "angle, and their masses (a sector's masses scaled to the full ring)");
  g.volume_factor = cp.numbers_or(
      "volume_factor", {}, Range::positive(), 0, 100000,
      "factor on the set volume m / rho of circle k + 1 at index k (e.g. the DEM reference's apparent volume "
      "per charged volume, to separate the bed's packing from the heap's shape); circles past the end: 1");
  auto rings = cp.tables("rings", 0, "rings of the charging program, in charging order");
  if (cfg.program_from_dem && cfg.dem_file.empty())
    cp.fail("from_dem", "from_dem = true needs trajectory.dem_file (a DEM `charging` HDF5 result)");
  if (cfg.program_from_dem && !rings.empty())
    cp.fail("rings", "give either [[charging.rings]] or from_dem = true, not both");
  if (rings.empty() && !cfg.program_from_dem)
    cp.fail("rings",
            "the charging program is empty: give at least one [[charging.rings]] with chute_angle_deg and "
            "circles");
  int total_circles = 0;
  struct RingIn {
    double angle;
    int circles;
    std::optional<double> mass;
  };
  std::vector<RingIn> rin;
  for (auto& r : rings) {
    RingIn x;
    x.angle = r.number("chute_angle_deg", Range{0.0, 90.0, false, true},
                       "chute inclination from the vertical [deg]");
    x.circles = static_cast<int>(r.integer("circles", 1, 100000, "number of circles at this angle"));
    if (r.has("mass_per_circle_kg"))
      x.mass = r.number("mass_per_circle_kg", Range::positive(), "mass charged per circle [kg]");
    else if (!batch && !rate)
      r.fail("mass_per_circle_kg",
             "no mass for this ring: give mass_per_circle_kg here, or charging.batch_mass_kg "
             "or charging.discharge_rate_kg_per_s");
    r.finish();
    core::Chute at_angle = g.chute;
    at_angle.inclination_rad = core::deg_to_rad(x.angle);
    const double tip = at_angle.tip_radius_m();
    if (tip >= g.throat_radius_m)
      r.fail("chute_angle_deg", "at " + fmt(x.angle) + " deg the chute tip (r = " + fmt(tip * 1000.0) +
                                    " mm) is outside the throat (R = " + fmt(g.throat_radius_m * 1000.0) +
                                    " mm)");
    total_circles += x.circles;
    rin.push_back(x);
  }
  const double period = g.chute.rotation_period_s();
  // Mass per circle: the ring's own, else rate * period, else batch / total circles. With both batch and
  // rate, circles are charged at rate * period until the batch is used up (the last one may be partial).
  double remaining = batch.value_or(0.0);
  const bool consume = batch && rate;
  for (std::size_t k = 0; k < rin.size(); ++k) {
    for (int c = 0; c < rin[k].circles; ++c) {
      double m = rin[k].mass ? *rin[k].mass : rate ? *rate * period : *batch / total_circles;
      if (consume) {
        if (remaining <= 1e-12 * *batch) break;
        m = std::min(m, remaining);
        remaining -= m;
      }
      g.program.push_back({static_cast<int>(k), rin[k].angle, m});
    }
  }
  if (consume && remaining > 1e-9 * *batch)
    cp.fail("batch_mass_kg", "the program's " + std::to_string(total_circles) + " circles at " +
                                 fmt(*rate * period) + " kg each hold less than the batch of " + fmt(*batch) +
                                 " kg: add circles");
  cp.finish();
  root.finish();

  // ---- angle laws per ring ----
  for (const auto& x : rin) {
    try {
      g.ring_laws.push_back(laws_for(cfg, x.angle));
    } catch (const core::InputError& e) {
      an.fail("coefficients", e.what());
    }
  }
  return cfg;
}

InOutLaws laws_for(const GrowthConfig& cfg, double chute_angle_deg) {
  const GrowthSetup& g = cfg.setup;
  CaseParameters p{g.phi0_deg, chute_angle_deg, g.length_scale * g.stock_line_depth_m};
  if (cfg.coefficients == "surfaces") return cfg.law.surfaces->evaluate(p);
  if (cfg.coefficients == "case") return cfg.law.find_case(cfg.case_name)->laws;
  const AngleLawCase* c = cfg.law.match_case(p);
  if (!c) {
    // depth-free match as a second try: cases without a depth, or files giving it for information.
    for (const auto& k : cfg.law.cases)
      if (std::abs(k.phi0_deg - p.phi0_deg) < 1e-9 && std::abs(k.theta_ch_deg - p.theta_ch_deg) < 1e-9)
        c = &k;
  }
  if (!c)
    throw core::InputError("coefficients = \"match\": no case in " + cfg.law_origin + " has phi0 = " +
                           fmt(p.phi0_deg) + " deg and theta_ch = " + fmt(p.theta_ch_deg) + " deg");
  return c->laws;
}

void load_dem_inputs(GrowthConfig& cfg) {
  if (cfg.dem_file.empty()) return;
  const core::ChargingResultFile dem = core::read_charging(cfg.dem_file);
  const std::string file = cfg.dem_file.string();
  GrowthSetup& g = cfg.setup;
  if (cfg.density_from_dem) {
    if (!dem.bulk_density_kg_per_m3 || !(*dem.bulk_density_kg_per_m3 > 0.0))
      throw core::InputError(file +
                             ": material.bulk_density_from_dem needs a positive root attribute "
                             "bulk_density_kg_per_m3");
    g.bulk_density = *dem.bulk_density_kg_per_m3;
  }
  if (dem.circles.empty()) throw core::InputError(file + ": /circles is empty");
  if (cfg.program_from_dem) {
    // Each circle at its own chute angle (/circles/NNN/chute_angle, written for a multi-ring program), else
    // at the file's theta_ch_deg; consecutive circles at the same angle form one ring with its own laws.
    const bool multi_ring = dem.rings && *dem.rings > 1;
    const double factor = dem.ring_factor();
    g.program.clear();
    std::vector<double> ring_angle_deg;
    for (const auto& c : dem.circles) {
      const std::string base = "/circles/" + c.name + "/";
      if (!c.mass_charged_kg)
        throw core::InputError(file + ": no " + base + "mass_charged (charging.from_dem)");
      const double mass = factor * *c.mass_charged_kg;
      if (!(mass > 0.0)) throw core::InputError(file + ": " + base + "mass_charged is not positive");
      if (!c.chute_angle_deg && (multi_ring || !dem.theta_ch_deg))
        throw core::InputError(file + ": charging.from_dem needs " + base + "chute_angle" +
                               (multi_ring ? " (a program of " + std::to_string(*dem.rings) + " rings)"
                                           : " or the root attribute theta_ch_deg"));
      const double theta = c.chute_angle_deg ? *c.chute_angle_deg : *dem.theta_ch_deg;
      if (ring_angle_deg.empty() || theta != ring_angle_deg.back()) {
        core::Chute at_theta = g.chute;
        at_theta.inclination_rad = core::deg_to_rad(theta);
        if (at_theta.tip_radius_m() >= g.throat_radius_m)
          throw core::InputError(file + ": at chute angle " + fmt(theta) + " deg (" + base +
                                 ") the chute tip is outside the throat of the growth config");
        ring_angle_deg.push_back(theta);
      }
      g.program.push_back({static_cast<int>(ring_angle_deg.size()) - 1, theta, mass});
    }
    g.ring_laws.clear();
    for (double theta : ring_angle_deg) g.ring_laws.push_back(laws_for(cfg, theta));
  }
  if (cfg.initial_from_dem) {
    if (dem.initial_r.empty())
      throw core::InputError(file + ": no /initial/stock_line_r (stock_line.initial = \"dem\")");
    g.initial = StockLine::resampled(dem.initial_r, dem.initial_z, g.throat_radius_m, g.nodes);
  }
  if (g.edges != EdgeSource::kDem) return;
  // Further runs for the mean mass fraction: the same radial bins, at least as many circles, each with one.
  std::vector<core::ChargingResultFile> others;
  for (const auto& p : cfg.dem_edge_files) {
    others.push_back(core::read_charging(p));
    const auto& o = others.back();
    const std::string of = p.string();
    if (o.radial_bins_r.size() != dem.radial_bins_r.size() ||
        !std::equal(o.radial_bins_r.begin(), o.radial_bins_r.end(), dem.radial_bins_r.begin(),
                    [](double a, double b) { return std::abs(a - b) <= 1e-12; }))
      throw core::InputError(of + ": /radial_bins_r differs from " + file +
                             "'s (trajectory.dem_edge_files must be runs of the same case)");
    if (o.circles.size() < dem.circles.size())
      throw core::InputError(of + ": " + std::to_string(o.circles.size()) + " circles, " + file + " has " +
                             std::to_string(dem.circles.size()) + " (trajectory.dem_edge_files)");
  }
  g.dem_landing.clear();
  for (std::size_t k = 0; k < dem.circles.size(); ++k) {
    const auto& c = dem.circles[k];
    const std::string base = "/circles/" + c.name + "/";
    if (!dem.radial_bins_r.empty() && !c.mass_fraction.empty()) {
      std::vector<double> fraction = c.mass_fraction;
      LandingRadii sum;
      const double w = 1.0 / static_cast<double>(1 + others.size());
      auto landing_of = [&](const std::vector<double>& f, const std::string& where) {
        try {
          return landing_from_mass_fraction(dem.radial_bins_r, f, cfg.dem_threshold, cfg.dem_edges);
        } catch (const core::InputError& e) {
          throw core::InputError(where + ": " + base + "mass_fraction: " + e.what());
        }
      };
      if (cfg.dem_edge_mean_of_edges) {
        const LandingRadii l = landing_of(fraction, file);
        sum = {w * l.lower, w * l.centroid, w * l.upper};
      }
      for (const auto& o : others) {
        const auto& f = o.circles[k].mass_fraction;
        if (f.size() != fraction.size())
          throw core::InputError(o.file.string() + ": /circles/" + o.circles[k].name +
                                 "/mass_fraction missing or of another length (trajectory.dem_edge_files)");
        if (cfg.dem_edge_mean_of_edges) {
          const LandingRadii l = landing_of(f, o.file.string());
          sum.lower += w * l.lower;
          sum.centroid += w * l.centroid;
          sum.upper += w * l.upper;
        }
        for (std::size_t i = 0; i < f.size(); ++i) fraction[i] += f[i];
      }
      for (double& x : fraction) x *= w;
      g.dem_landing.push_back(cfg.dem_edge_mean_of_edges ? sum : landing_of(fraction, file));
    } else if (c.landing_r_centroid_m && c.landing_r_lower_m && c.landing_r_upper_m) {
      g.dem_landing.push_back({*c.landing_r_lower_m, *c.landing_r_centroid_m, *c.landing_r_upper_m});
    } else {
      throw core::InputError(file + ": " + base + " has neither mass_fraction nor landing_r_*");
    }
  }
}

namespace {

GrowthConfig parse_loaded(core::Config& c) {
  core::Section root = c.root();
  root.choice("kind", {"growth"}, "what this config describes");
  GrowthConfig g = parse_growth_config(root);
  load_dem_inputs(g);
  return g;
}

}  // namespace

GrowthConfig growth_config_of_result(const fs::path& growth_file,
                                     const std::vector<std::string>& extra_sets) {
  core::H5Reader h(growth_file);
  const std::string kind = h.has_attr("/", "kind") ? h.attr_string("/", "kind") : "";
  if (kind != "growth")
    throw core::InputError(growth_file.string() + ": expected a `growth` result, found kind = \"" + kind +
                           "\"");
  if (!h.has_attr("/", "config_text") || !h.has_attr("/", "config_source"))
    throw core::InputError(
        growth_file.string() +
        ": records no config (root attributes config_text, config_source); give the growth "
        "config instead");
  // config_text is the file as read followed by one "# --set key=value" line per override.
  std::string text = h.attr_string("/", "config_text");
  std::vector<std::string> sets;
  const std::string marker = "\n# --set ";
  for (auto pos = text.rfind(marker); pos != std::string::npos; pos = text.rfind(marker)) {
    const std::string tail = text.substr(pos + marker.size());
    if (tail.find('\n') != std::string::npos) break;
    sets.insert(sets.begin(), tail);
    text.erase(pos);
  }
  core::Config c = core::Config::parse(text, h.attr_string("/", "config_source"));
  for (const auto& s : sets) c.set(s);
  for (const auto& s : extra_sets) c.set(s);
  return parse_loaded(c);
}

GrowthConfig growth_config_from_file(const fs::path& config_file, const std::vector<std::string>& sets) {
  core::Config c = core::Config::load_file(config_file);
  for (const auto& s : sets) c.set(s);
  return parse_loaded(c);
}

}  // namespace stockline::growth
