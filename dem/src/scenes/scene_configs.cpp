// Parsers of the scene configs (kind = "repose", "trajectory", "charging"): strict, every key read through
// a core::Section, semantic checks with Section::fail so the message names file, line and key.
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>

#include "stockline/core/format.hpp"
#include "stockline/core/units.hpp"
#include "stockline/dem/scenes/charging.hpp"
#include "stockline/dem/scenes/repose.hpp"
#include "stockline/dem/scenes/trajectory.hpp"

namespace stockline::dem::scenes {

using core::Range;

namespace {

std::string mm(double m) { return core::format_g(m * 1e3) + " mm"; }

std::string fmt_deg(double d) { return core::format_g(d) + " deg"; }

std::uint64_t read_seed(core::Section& root) {
  return static_cast<std::uint64_t>(
      root.integer_or("seed", 1, 0, std::int64_t{1} << 62, "random seed of the insertion"));
}

MaterialConfig read_material(core::Section& root) {
  auto m = root.table_or_empty("material", "particle material (defaults: the seed's coke, Tables 2-4)");
  return parse_material(m);
}

RunControl read_run(core::Section& root) {
  auto r = root.table_or_empty("run", "time step, settling and limits");
  return parse_run_control(r);
}
}  // namespace

ReposeConfig parse_repose_config(core::Section& root) {
  ReposeConfig c;
  c.name = root.string_or("name", "repose", "name of this test");
  c.seed = read_seed(root);
  c.material = read_material(root);

  auto base = root.table_or_empty("base", "the disk the heap forms on (free edge)");
  c.base_diameter_m =
      1e-3 * base.number_or("diameter_mm", 200.0, Range::positive(), "base disk diameter (mm)");
  c.kill_depth_m = 1e-3 * base.number_or("kill_depth_mm", 50.0, Range::positive(),
                                         "particles below this depth under the base are removed (mm)");
  base.finish();

  auto pour = root.table_or_empty("pour", "how the material is poured");
  c.pour =
      pour.choice_or("method", "funnel", {"funnel", "cylinder"}, "funnel pour or lifted hollow cylinder");
  c.pour_height_m = 1e-3 * pour.number_or("height_mm", 100.0, Range::positive(),
                                          "funnel outlet height above the base (mm); cylinder: lift height");
  c.mass_kg = pour.number_or("mass_kg", 0.10, Range::positive(), "mass poured (kg)");
  c.mass_rate_kg_per_s = pour.number_or("mass_rate_kg_per_s", 0.2, Range::positive(), "pour rate (kg/s)");
  auto funnel = pour.table_or_empty("funnel", "funnel geometry (cone frustum, outlet down)");
  c.funnel_top_diameter_m =
      1e-3 * funnel.number_or("top_diameter_mm", 100.0, Range::positive(), "funnel top diameter (mm)");
  c.funnel_outlet_diameter_m =
      1e-3 * funnel.number_or("outlet_diameter_mm", 30.0, Range::positive(), "funnel outlet diameter (mm)");
  c.funnel_height_m =
      1e-3 * funnel.number_or("height_mm", 60.0, Range::positive(), "funnel cone height (mm)");
  if (!(c.funnel_outlet_diameter_m < c.funnel_top_diameter_m))
    funnel.fail("outlet_diameter_mm", "the outlet (" + mm(c.funnel_outlet_diameter_m) +
                                          ") must be narrower than the top (" + mm(c.funnel_top_diameter_m) +
                                          ")");
  if (c.pour == "funnel" && c.funnel_outlet_diameter_m < 6.0 * c.material.max_radius())
    funnel.fail("outlet_diameter_mm", "the outlet (" + mm(c.funnel_outlet_diameter_m) +
                                          ") is narrower than three largest particle diameters (" +
                                          mm(6.0 * c.material.max_radius()) + "): it would arch");
  funnel.finish();
  auto cyl = pour.table_or_empty("cylinder", "hollow cylinder geometry and lift");
  c.cylinder_diameter_m =
      1e-3 * cyl.number_or("diameter_mm", 60.0, Range::positive(), "cylinder inner diameter (mm)");
  c.cylinder_height_m = 1e-3 * cyl.number_or("height_mm", 120.0, Range::positive(), "cylinder height (mm)");
  c.cylinder_lift_speed_m_per_s =
      1e-3 * cyl.number_or("lift_speed_mm_per_s", 50.0, Range::positive(), "lifting speed (mm/s)");
  // The fill region stands 2 largest radii inside the cylinder wall, from 0.6 to 0.95 of its height: it must
  // hold one largest particle, or the particles start inside the wall or the base.
  if (c.pour == "cylinder" && c.cylinder_diameter_m < 6.0 * c.material.max_radius())
    cyl.fail("diameter_mm", "the cylinder (" + mm(c.cylinder_diameter_m) +
                                ") is narrower than three largest particle diameters (" +
                                mm(6.0 * c.material.max_radius()) +
                                "): the fill region inside it would be empty");
  if (c.pour == "cylinder" && 0.35 * c.cylinder_height_m < 2.0 * c.material.max_radius())
    cyl.fail("height_mm", "the cylinder (" + mm(c.cylinder_height_m) + " high) must be at least " +
                              mm(2.0 * c.material.max_radius() / 0.35) +
                              " high: its fill region (0.35 of the height) must hold a largest particle");
  if (c.pour == "cylinder" && !(c.cylinder_diameter_m < c.base_diameter_m))
    cyl.fail("diameter_mm", "the cylinder (" + mm(c.cylinder_diameter_m) + ") must stand inside the base (" +
                                mm(c.base_diameter_m) + ")");
  cyl.finish();
  pour.finish();

  auto meas = root.table_or_empty("measure", "free surface and flank fit");
  c.radial_bins =
      static_cast<int>(meas.integer_or("radial_bins", 20, 4, 1000, "rings of the free-surface grid"));
  c.sectors = static_cast<int>(meas.integer_or("sectors", 8, 1, 360, "angular sectors (one flank fit each)"));
  c.flank_from = meas.number_or("flank_from", 0.25, Range::closed(0.0, 1.0),
                                "inner end of the fitted flank, fraction of the heap foot radius");
  c.flank_to = meas.number_or("flank_to", 0.80, Range::closed(0.0, 1.0),
                              "outer end of the fitted flank, fraction of the heap foot radius");
  if (!(c.flank_from < c.flank_to))
    meas.fail("flank_to", "must be larger than flank_from (" + std::to_string(c.flank_from) + ")");
  meas.finish();
  c.run = read_run(root);
  note_calibration_fidelity(c.material, c.run.dt_fraction, c.run.dt_s);
  check_run_size(root, c.run, c.material, c.mass_kg, c.run.max_time_s, "pour.mass_kg");
  root.finish();
  return c;
}

ReposeConfig load_repose_config(const std::string& path) {
  core::Config cfg = core::Config::load_file(path);
  core::Section root = cfg.root();
  root.choice("kind", {"repose"}, "what this config describes");
  return parse_repose_config(root);
}

FeedConfig parse_feed(core::Section& s) {
  FeedConfig f;
  f.mode = s.choice_or(
      "mode", "source", {"source", "chute"},
      "source: particle source at the chute tip (closed-form exit); chute: simulate pipe + chute");
  f.pipe_diameter_m =
      1e-3 * s.number_or("pipe_diameter_mm", 42.0, Range::positive(), "feeding pipe diameter (mm)");
  f.pipe_distance_m = 1e-3 * s.number_or("pipe_distance_mm", 650.0, Range::positive(),
                                         "distance of the feeding pipe (mm; seed Table 1)");
  f.mass_rate_kg_per_s =
      s.number_or("mass_rate_kg_per_s", 0.02, Range::positive(), "burden mass flow through the chute (kg/s)");
  f.stream_width_m = 1e-3 * s.number_or("stream_width_mm", 42.0, Range::positive(),
                                        "stream width at the chute tip (mm; source mode)");
  f.stream_bulk_density = s.number_or("stream_bulk_density_kg_per_m3", 550.0, Range::positive(),
                                      "bulk density of the stream at the tip, for its thickness (kg/m3)");
  f.speed_spread = s.number_or("speed_spread", 0.05, Range::closed(0.0, 0.5),
                               "relative rms spread of the release speed (source mode)");
  if (f.stream_width_m > f.pipe_diameter_m * 4)
    s.fail("stream_width_mm", "is more than four feeding-pipe diameters; the chute could not carry it");
  f.exit_velocity =
      s.choice_or("exit_velocity", "chute_model", {"chute_model", "recorded"},
                  "source mode: release velocity from the closed-form chute model, or sampled from "
                  "the stream a trajectory test recorded at the chute tip (recorded_stream)");
  const std::string rec =
      s.string_or("recorded_stream", "",
                  "trajectory-test result (HDF5, kind trajectory) whose /stream velocities the "
                  "source replays (exit_velocity = \"recorded\"; relative to this config)");
  if (f.exit_velocity == "recorded") {
    if (f.mode != "source")
      s.fail("exit_velocity", "\"recorded\" replaces the chute: it needs mode = \"source\"");
    if (rec.empty()) s.fail("recorded_stream", "is required with exit_velocity = \"recorded\"");
    std::filesystem::path p(rec);
    if (p.is_relative()) p = std::filesystem::path(s.source_name()).parent_path() / p;
    if (!std::filesystem::exists(p))
      s.fail("recorded_stream", "file " + p.string() + " does not exist (run the trajectory test first)");
    f.recorded_stream = p.string();
  } else if (!rec.empty()) {
    s.fail("recorded_stream", "is only read with exit_velocity = \"recorded\"");
  }
  s.finish();
  return f;
}

ChuteGeometry parse_chute(core::Section& s, double default_friction) {
  ChuteGeometry g;
  g.length_m = 1e-3 * s.number_or("length_mm", 259.3, Range::positive(), "chute length (mm; seed Table 1)");
  g.inclination_rad = core::deg_to_rad(s.number_or("inclination_deg", 35.0, Range::closed(0.0, 80.0),
                                                   "chute inclination from the vertical (deg; seed 0-52)"));
  g.omega_rad_per_s = core::rpm_to_rad_per_s(s.number_or(
      "speed_rpm", 8.0, Range::closed(0.0, 60.0),
      "chute rotation speed (rpm; seed 8; at most 60, faster chutes throw the burden past the wall)"));
  g.friction =
      s.number_or("friction", default_friction, Range::non_negative(),
                  "burden-chute friction mu of the chute model (default: particle-wall sliding friction)");
  g.floor_offset_m =
      1e-3 * s.number_or("floor_offset_mm", 0.0, Range::any(), "chute floor offset e from the pivot (mm)");
  g.entry_speed_m_per_s = s.number_or("entry_speed_m_per_s", 1.0, Range::non_negative(),
                                      "speed along the chute at its entry, v0 (m/s; the seed gives none)");
  g.width_m = 1e-3 * s.number_or("width_mm", 60.0, Range::positive(), "trough width (mm; feed.mode = chute)");
  g.side_height_m = 1e-3 * s.number_or("side_height_mm", 30.0, Range::positive(),
                                       "trough side-wall height (mm; feed.mode = chute)");
  return g;  // caller reads the position keys and calls finish()
}

TrajectoryConfig parse_trajectory_config(core::Section& root) {
  TrajectoryConfig c;
  c.name = root.string_or("name", "trajectory", "name of this test");
  c.seed = read_seed(root);
  c.material = read_material(root);
  auto fur = root.table_or_empty("furnace", "furnace throat");
  c.throat_radius_m =
      0.5e-3 * fur.number_or("throat_diameter_mm", 553.0, Range::positive(), "throat diameter (mm)");
  fur.finish();
  auto ch = root.table_or_empty("chute", "rotating chute");
  c.chute = parse_chute(ch, c.material.particle_wall.mu_s);
  c.chute.pivot_z_m =
      1e-3 * ch.number_or("pivot_height_mm", 500.0, Range::positive(), "chute pivot height above z = 0 (mm)");
  if (!(c.chute.length_m < c.throat_radius_m))
    ch.fail("length_mm", "the chute (" + mm(c.chute.length_m) +
                             ") is longer than the furnace throat radius (" + mm(c.throat_radius_m) + ")");
  ch.finish();
  auto feed = root.table_or_empty("feed", "feeding pipe / source at the chute tip");
  c.mass_kg = feed.number_or("mass_kg", 0.2, Range::positive(), "mass released in the test (kg)");
  c.feed = parse_feed(feed);
  auto cap = root.table_or_empty("capture", "horizontal capture plane and landing statistics");
  c.capture_z_m = 1e-3 * cap.number_or("plane_z_mm", 0.0, Range::any(), "height of the capture plane (mm)");
  c.landing.bins = static_cast<int>(cap.integer_or("bins", 64, 4, 10000, "radial bins (seed: 64)"));
  c.landing.edge_fraction = 0.01 * cap.number_or("edge_percent", 3.0, Range::open_closed(0.0, 50.0),
                                                 "edge threshold of the mass fraction (%; seed: 3)");
  c.landing.method =
      cap.choice_or("method", "bin", {"bin", "cumulative"},
                    "bin: seed's 3 % of the binned distribution; cumulative: 3 %/97 % quantiles");
  c.landing.r_min = 0.0;
  c.landing.r_max = 1e-3 * cap.number_or("r_max_mm", c.throat_radius_m * 1e3, Range::positive(),
                                         "outer radius of the binned range (mm; default: throat radius)");
  const double tip_z = c.chute.tip_z_m();
  if (!(c.capture_z_m < tip_z))
    cap.fail("plane_z_mm", "the capture plane (z = " + mm(c.capture_z_m) +
                               ") is not below the chute tip (z = " + mm(tip_z) + ")");
  cap.finish();
  c.run = read_run(root);
  note_calibration_fidelity(c.material, c.run.dt_fraction, c.run.dt_s);
  check_run_size(root, c.run, c.material, c.mass_kg, c.run.max_time_s, "feed.mass_kg");
  root.finish();
  return c;
}

ChargingConfig parse_charging_config(core::Section& root) {
  ChargingConfig c;
  c.case_name = root.string_or("case_name", "charging", "case name (e.g. NA-1)");
  c.fidelity = root.choice_or("fidelity", "quick", {"quick", "paper", "test"}, "fidelity label of this case");
  c.seed = read_seed(root);
  c.material = read_material(root);
  auto fur = root.table_or_empty("furnace", "scaled furnace (seed Table 1)");
  c.throat_radius_m =
      0.5e-3 * fur.number_or("throat_diameter_mm", 553.0, Range::positive(), "throat diameter (mm)");
  c.length_scale =
      fur.number_or("length_scale", 15.0, Range::positive(), "model-to-law length factor (seed: 15)");
  c.stock_line_depth_m = fur.number_or("stock_line_depth_m", 1.8, Range::positive(),
                                       "stock line depth D_st as the seed states it (full-scale m)");
  const double pivot_above_zero =
      1e-3 * fur.number_or("pivot_above_zero_mm", 150.0, Range::non_negative(),
                           "chute pivot height above the zero stock line (mm; our reading, docs/scenes.md)");
  c.sector_deg = fur.number_or("sector_deg", 90.0, Range::open_closed(0.0, 360.0),
                               "angular extent of the simulated bed (deg; 90: the seed's quarter model)");
  c.side = fur.choice_or(
      "side", "particle_walls", {"particle_walls", "periodic"},
      "side boundaries of a sector: \"particle_walls\" (plane walls with the particles' own "
      "contact properties, the seed's quarter model) or \"periodic\" (a particle leaving one side "
      "re-enters through the other; contacts act across the sides; needs inner_radius_mm)");
  if (c.sector_deg > 180.0 && c.sector_deg < 360.0)
    fur.fail("sector_deg",
             "sectors between 180 and 360 deg are not supported (the side walls are planes); use "
             "<= 180 or 360");
  c.inner_radius_m =
      1e-3 * fur.number_or("inner_radius_mm", 0.0, Range::non_negative(),
                           "inner cylinder wall around the axis (mm; 0: none) that keeps particles "
                           "out of the narrow wedge of a thin sector");
  if (!(c.inner_radius_m < 0.5 * c.throat_radius_m))
    fur.fail("inner_radius_mm", "must be below half the throat radius");
  if (c.side == "periodic") {
    if (c.sector_deg >= 360.0) fur.fail("side", "\"periodic\" needs a sector below 360 deg (sector_deg)");
    // Near the axis a thin sector is narrower than a contact: particles there would touch their own images.
    // The engine's cut-off: 2 r_max + skin, the skin being half the smallest radius (its default).
    const double cut = 2.0 * c.material.max_radius() + 0.5 * c.material.min_radius();
    const double r_need = cut / std::sin(core::deg_to_rad(std::min(c.sector_deg, 90.0)));
    if (c.inner_radius_m < r_need)
      fur.fail("inner_radius_mm",
               "with side = \"periodic\" and sector_deg = " + fmt_deg(c.sector_deg) +
                   " it must be at least " + mm(r_need) +
                   " (the sector must be wider than the neighbour cut-off 2 r_max + skin there)");
  }
  fur.finish();
  auto ch = root.table_or_empty("chute", "rotating chute");
  c.chute = parse_chute(ch, c.material.particle_wall.mu_s);
  c.chute.pivot_z_m = c.stock_line_depth_m / c.length_scale + pivot_above_zero;
  if (!(c.chute.length_m < c.throat_radius_m))
    ch.fail("length_mm", "the chute (" + mm(c.chute.length_m) +
                             ") is longer than the furnace throat radius (" + mm(c.throat_radius_m) + ")");
  const double tip_z = c.chute.tip_z_m();
  if (!(tip_z > 0))
    ch.fail("inclination_deg",
            "the chute tip (z = " + mm(tip_z) + ") would be below the initial bed surface");
  ch.finish();
  if (!(c.chute.omega_rad_per_s > 0))
    ch.fail("speed_rpm", "must be > 0: the chute sweeps the bed circle by circle");
  auto feed = root.table_or_empty("feed", "feeding pipe / source at the chute tip");
  if (feed.has("mass_rate_kg_per_s"))
    feed.fail("mass_rate_kg_per_s",
              "is set by charge.mass_per_circle_kg and chute.speed_rpm in a charging scene; remove it");
  c.feed = parse_feed(feed);
  auto charge = root.table_or_empty("charge", "circles and mass");
  auto rings = charge.tables("rings", 0,
                             "a multi-ring program in charging order (chute_angle_deg, circles, "
                             "mass_per_circle_kg per ring; e.g. from stockline design), instead of circles, "
                             "mass_per_circle_kg and chute.inclination_deg");
  if (rings.empty()) {
    c.circles =
        static_cast<int>(charge.integer_or("circles", 15, 1, 1000, "number of charging circles (seed: 15)"));
    c.mass_per_circle_kg = charge.number_or("mass_per_circle_kg", 0.15, Range::positive(),
                                            "mass charged per circle over the full 360 deg (kg)");
  } else {
    for (const char* k : {"circles", "mass_per_circle_kg"})
      if (charge.has(k)) charge.fail(k, "give either [[charge.rings]] or circles and mass_per_circle_kg");
    if (ch.has("inclination_deg"))
      ch.fail("inclination_deg", "the chute angles come from [[charge.rings]]; remove chute.inclination_deg");
    c.circles = 0;
    for (auto& r : rings) {
      ChargeRing x;
      x.inclination_rad =
          core::deg_to_rad(r.number("chute_angle_deg", Range::closed(0.0, 80.0),
                                    "chute inclination of this ring from the vertical (deg)"));
      x.circles = static_cast<int>(r.integer("circles", 1, 1000, "circles at this angle"));
      x.mass_per_circle_kg = r.number("mass_per_circle_kg", Range::positive(),
                                      "mass charged per circle over the full 360 deg (kg)");
      core::Chute at_ring = c.chute;
      at_ring.inclination_rad = x.inclination_rad;
      const double z = at_ring.tip_z_m();
      if (!(z > 0))
        r.fail("chute_angle_deg", "the chute tip (z = " + mm(z) + ") would be below the initial bed surface");
      r.finish();
      c.circles += x.circles;
      c.rings.push_back(x);
    }
    c.mass_per_circle_kg = c.rings.front().mass_per_circle_kg;
    c.chute.inclination_rad = c.rings.front().inclination_rad;
  }
  c.feed.mass_rate_kg_per_s = c.mass_per_circle_kg * c.chute.omega_rad_per_s / (2.0 * std::numbers::pi);
  c.when_full = charge.choice_or(
      "when_full", "stop", {"stop", "fail"},
      "when the heap reaches the chute's release region before a circle (or during it, when the stream "
      "finds no room), the circle cannot be charged: \"stop\" ends the run with the circles charged so far "
      "(exit 0, a warning; the result holds those circles), \"fail\" writes the same result with status "
      "heap_at_chute and exits 3 (docs/scenes.md)");
  charge.finish();
  auto mon = root.table_or_empty("monitors", "cuboid monitors (seed: 64 radial x 15 circumferential)");
  c.columns.radial =
      static_cast<int>(mon.integer_or("radial", 64, 2, 10000, "monitor columns along the radius"));
  // The seed's 15 monitors span its modelled arc (a quarter); a thinner sector keeps 15 over its own arc.
  c.columns.circumferential = static_cast<int>(mon.integer_or(
      "circumferential", 15, 1, 10000, "monitors around the modelled arc per column (seed: 15)"));
  const std::string cell = mon.choice_or(
      "cell_height", "surface", {"surface", "top"},
      "height of one monitor: the free surface above its centre (highest particle surface on that vertical), "
      "or the top of the highest particle centred in it (the floor where none is)");
  c.columns.cell_height = cell == "top" ? monitors::CellHeight::kTop : monitors::CellHeight::kSurface;
  c.columns.r_min =
      1e-3 * mon.number_or("r_min_mm", 0.0, Range::non_negative(), "inner radius of the monitors (mm)");
  c.columns.r_max = 1e-3 * mon.number_or("r_max_mm", c.throat_radius_m * 1e3, Range::positive(),
                                         "outer radius of the monitors (mm; default: throat radius)");
  if (c.columns.r_max > c.throat_radius_m * (1 + 1e-12))
    mon.fail("r_max_mm", "the monitors reach " + mm(c.columns.r_max) + ", outside the bed (throat radius " +
                             mm(c.throat_radius_m) + ")");
  if (c.columns.r_min < c.inner_radius_m - 1e-12)
    mon.fail("r_min_mm", "the monitors start at " + mm(c.columns.r_min) + ", inside the inner wall (" +
                             mm(c.inner_radius_m) + ")");
  if (!(c.columns.r_min < c.columns.r_max))
    mon.fail("r_min_mm", "must be smaller than r_max_mm (" + mm(c.columns.r_max) + ")");
  c.columns.theta0_rad = 0.0;
  c.columns.span_rad = core::deg_to_rad(c.sector_deg);
  c.columns.periodic = c.side == "periodic" && c.sector_deg < 360.0;
  c.flanks.from = mon.number_or("flank_from", 0.15, Range::closed(0.0, 1.0),
                                "fitted flank window: start, fraction of the flank's drop below the apex");
  c.flanks.to = mon.number_or("flank_to", 0.85, Range::closed(0.0, 1.0),
                              "fitted flank window: end, fraction of the flank's drop below the apex");
  if (!(c.flanks.from < c.flanks.to))
    mon.fail("flank_to", "must be larger than flank_from (" + std::to_string(c.flanks.from) + ")");
  mon.finish();
  c.run = read_run(root);
  note_calibration_fidelity(c.material, c.run.dt_fraction, c.run.dt_s);
  // Each circle runs until its material has settled or run.max_time_s has passed.
  check_run_size(root, c.run, c.material, c.sector_mass_kg() * c.circles, c.run.max_time_s * c.circles,
                 "charge.mass_per_circle_kg x charge.circles x furnace.sector_deg / 360");
  if (const auto bad = release_problem(c)) {
    if (bad->ring >= 0) rings.at(static_cast<std::size_t>(bad->ring)).fail(bad->key, bad->message);
    if (bad->table == "furnace") fur.fail(bad->key, bad->message);
    ch.fail(bad->key, bad->message);
  }
  root.finish();
  return c;
}

}  // namespace stockline::dem::scenes
