// Charging the scaled furnace on the engine (see charging.hpp).
#include "stockline/dem/scenes/charging.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "chute_mesh.hpp"
#include "scene_engine.hpp"
#include "stockline/core/landing.hpp"
#include "stockline/core/progress.hpp"
#include "stockline/core/store.hpp"
#include "stockline/core/units.hpp"
#include "stockline/dem/monitors/release_clearance.hpp"
#include "stockline/dem/scenes/scene_common.hpp"

namespace stockline::dem::scenes {

namespace {

constexpr double kEdgeFraction = 0.03;  // the seed's 3 % edges of the landing distribution

namespace fs = std::filesystem;
using detail::Snapshot;

// What a circle's measurement is computed from: the bed at the end of the circle, the id range of the
// circle's particles, and its times. Kept per circle in the resume folder, so that a resumed run measures
// the earlier circles again from the same numbers (same result bit for bit) without storing every field of
// CircleResult.
struct CircleRecord {
  double t0 = 0.0;  // simulated time at the start of the circle, s
  ParticleId first_id = 0, end_id = 0;
  double simulated_time_s = 0.0, wall_time_s = 0.0;
  Snapshot bed;
};

CircleResult measure_circle(const CircleRecord& rec, const ChargingConfig& cfg,
                            const monitors::ColumnGrid& grid) {
  const Snapshot& p = rec.bed;
  std::vector<std::uint8_t> mask(p.id.size());
  for (std::size_t q = 0; q < p.id.size(); ++q) mask[q] = p.id[q] >= rec.first_id && p.id[q] < rec.end_id;
  CircleResult c;
  c.columns = monitors::sample_columns(p.view(), grid, mask);
  c.flanks = monitors::fit_flanks(c.columns.r, c.columns.height, grid.base_z, cfg.flanks);
  // The three landing radii from this circle's radial mass fraction (the seed's reading: maximum and 3 %).
  const core::LandingEdges e = c.columns.r.size() >= 3
                                   ? core::landing_edges(c.columns.r, c.columns.mass_fraction, kEdgeFraction,
                                                         core::LandingMethod::kWalk)
                                   : core::LandingEdges{std::nan(""), std::nan(""), std::nan(""), false};
  c.landing.bin_r = c.columns.r;
  c.landing.mass_fraction = c.columns.mass_fraction;
  c.landing.r_lower = e.lower;
  c.landing.r_centroid = e.centroid;
  c.landing.r_upper = e.upper;
  for (std::size_t q = 0; q < p.id.size(); ++q)
    if (mask[q]) c.mass_charged_kg += p.m[q];
  c.particles = static_cast<std::int64_t>(p.id.size());
  c.simulated_time_s = rec.simulated_time_s;
  c.wall_time_s = rec.wall_time_s;
  return c;
}

// The source layout of one ring: the sector is cut into K sub-arcs as wide as the release region (radius
// src_r around the chute tip), released one after the other as the chute passes.
struct RingSources {
  ChuteExit exit;
  double W = 0.0, src_r = 0.0, margin = 0.0, sector_mass = 0.0;
  int K = 1;
};

RingSources ring_layout(const ChargingConfig& cfg, const ChuteExit& ex, double W, double sector_mass) {
  const double rmax = cfg.material.max_radius(), s_rad = core::deg_to_rad(cfg.sector_deg);
  RingSources r{ex, W, 0.0, 0.0, sector_mass, 1};
  r.src_r = std::max(2.0 * rmax, 0.5 * std::max(2.0 * rmax, W / (cfg.feed.stream_bulk_density * ex.v_c) /
                                                                cfg.feed.stream_width_m));
  r.K = std::max(1, static_cast<int>(std::ceil(s_rad * ex.rho_t / (2.0 * r.src_r + 2.0 * rmax))));
  r.margin = (r.src_r + rmax) / std::max(ex.rho_t, 1e-9);  // keep release regions off the side walls
  return r;
}

// The layout of every ring of the program (one ring: the config's chute, mass rate and mass).
std::vector<RingSources> ring_layouts(const ChargingConfig& cfg) {
  std::vector<RingSources> out;
  if (cfg.rings.size() <= 1) {
    out.push_back(ring_layout(cfg, chute_exit(cfg.chute), cfg.feed.mass_rate_kg_per_s, cfg.sector_mass_kg()));
    return out;
  }
  for (const auto& ring : cfg.rings) {
    ChuteGeometry g = cfg.chute;
    g.inclination_rad = ring.inclination_rad;
    const double m = ring.mass_per_circle_kg;
    out.push_back(ring_layout(cfg, chute_exit(g), m * cfg.chute.omega_rad_per_s / (2.0 * std::numbers::pi),
                              m * cfg.sector_deg / 360.0));
  }
  return out;
}

std::string mm(double m) {
  char b[48];
  std::snprintf(b, sizeof b, "%.4g mm", 1e3 * m);
  return b;
}

fs::path circle_file(const fs::path& dir, int k) {
  char b[32];
  std::snprintf(b, sizeof b, "circle_%03d.h5", k);
  return dir / b;
}
fs::path state_file(const fs::path& dir, int k) {
  char b[32];
  std::snprintf(b, sizeof b, "state_%03d.h5", k);
  return dir / b;
}

void write_circle_record(const fs::path& file, const CircleRecord& r) {
  core::H5Writer w(file);
  w.attr("/", "kind", std::string("charging-resume-circle"));
  w.attr("/", "resume_key", resume_key());
  w.write("/times", std::vector<double>{r.t0, r.simulated_time_s, r.wall_time_s}, "s",
          "circle start, simulated time, wall time");
  w.write(
      "/ids",
      std::vector<std::int64_t>{static_cast<std::int64_t>(r.first_id), static_cast<std::int64_t>(r.end_id)},
      "1", "first and end particle id of the circle");
  const Snapshot& b = r.bed;
  w.write("/bed/x", b.x, "m");
  w.write("/bed/y", b.y, "m");
  w.write("/bed/z", b.z, "m");
  w.write("/bed/r", b.r, "m");
  w.write("/bed/m", b.m, "kg");
  w.write("/bed/id", std::vector<std::int64_t>(b.id.begin(), b.id.end()), "1");
  w.commit();
}

CircleRecord read_circle_record(const fs::path& file) {
  core::H5Reader h(file);
  if (h.attr_string("/", "resume_key") != resume_key())
    throw core::InputError(file.string() + ": written by another run (resume key differs)");
  CircleRecord r;
  const auto t = h.doubles("/times");
  const auto ids = h.integers("/ids");
  if (t.size() != 3 || ids.size() != 2) throw core::InputError(file.string() + ": malformed circle record");
  r.t0 = t[0], r.simulated_time_s = t[1], r.wall_time_s = t[2];
  r.first_id = static_cast<ParticleId>(ids[0]), r.end_id = static_cast<ParticleId>(ids[1]);
  r.bed.x = h.doubles("/bed/x");
  r.bed.y = h.doubles("/bed/y");
  r.bed.z = h.doubles("/bed/z");
  r.bed.r = h.doubles("/bed/r");
  r.bed.m = h.doubles("/bed/m");
  const auto bid = h.integers("/bed/id");
  r.bed.id.assign(bid.begin(), bid.end());
  const std::size_t n = r.bed.x.size();
  if (r.bed.y.size() != n || r.bed.z.size() != n || r.bed.r.size() != n || r.bed.m.size() != n ||
      r.bed.id.size() != n)
    throw core::InputError(file.string() + ": malformed circle record (array lengths differ)");
  return r;
}

}  // namespace

std::optional<ReleaseProblem> release_problem(const ChargingConfig& cfg) {
  const bool multi = cfg.rings.size() > 1;
  const std::size_t n = multi ? cfg.rings.size() : 1;
  const double R = cfg.throat_radius_m, s_rad = core::deg_to_rad(cfg.sector_deg);
  const double rmax = cfg.material.max_radius();
  const bool side_walls = cfg.sector_deg < 360.0 && !(cfg.side == "periodic");
  for (std::size_t q = 0; q < n; ++q) {
    auto problem = [&](const std::string& what) {
      return ReleaseProblem{multi ? static_cast<int>(q) : -1, multi ? "charge.rings" : "chute",
                            multi ? "chute_angle_deg" : "inclination_deg", what};
    };
    RingSources rs;
    try {
      ChargingConfig one = cfg;
      if (multi) {
        one.rings = {cfg.rings[q]};
        one.chute.inclination_rad = cfg.rings[q].inclination_rad;
        one.mass_per_circle_kg = cfg.rings[q].mass_per_circle_kg;
        one.feed.mass_rate_kg_per_s =
            one.mass_per_circle_kg * cfg.chute.omega_rad_per_s / (2.0 * std::numbers::pi);
      }
      rs = ring_layouts(one).front();
    } catch (const core::InputError& e) {
      return problem(e.what());
    }
    const double rho = rs.exit.rho_t, rc = rs.src_r;
    std::string region = "the release region at the chute tip (radius " + mm(rc) + " around r = " + mm(rho) +
                         ", z = " + mm(rs.exit.z_t) + ")";
    if (rc > 2.0 * rmax)
      region +=
          " (its radius is half the stream's thickness: mass rate / (feed.stream_bulk_density x v_c x "
          "feed.stream_width_mm), the rate from the mass per circle and chute.speed_rpm)";
    if (rho + rc > R)
      return problem(region + " reaches r = " + mm(rho + rc) +
                     ", beyond the throat wall (furnace.throat_diameter_mm / 2 = " + mm(R) + ")");
    if (cfg.inner_radius_m > 0 && rho - rc < cfg.inner_radius_m)
      return problem(region + " reaches in to r = " + mm(rho - rc) +
                     ", inside the inner wall (furnace.inner_radius_mm = " + mm(cfg.inner_radius_m) + ")");
    if (rs.exit.z_t - 2.0 * rmax < 0)
      return problem(region + " reaches below the bed floor (z = 0): raise furnace.pivot_above_zero_mm");
    if (side_walls) {
      const double half = rho * std::sin(std::min(rs.margin, 0.5 * s_rad));
      if (!(half >= rc)) {
        ReleaseProblem p =
            problem(region + " does not fit between the side walls (" + mm(std::max(half, 0.0)) +
                    " from the nearer one): widen furnace.sector_deg or change the chute angle");
        if (rho > 0) p.table = "furnace", p.key = "sector_deg", p.ring = -1;
        return p;
      }
    }
  }
  return std::nullopt;
}

ChargingResult run_charging(const ChargingConfig& cfg, std::uint64_t seed) {
  using namespace detail;
  const auto wall_t0 = std::chrono::steady_clock::now();
  ChargingResult res;
  res.exit = chute_exit(cfg.chute);
  const double R = cfg.throat_radius_m, s_rad = core::deg_to_rad(cfg.sector_deg);

  SimulationSettings st = make_settings(cfg.material, cfg.run, seed);
  st.kill_below_z = -0.02;
  st.domain = Box{{-R - 0.05, -R - 0.05, -0.05}, {R + 0.05, R + 0.05, cfg.chute.pivot_z_m + 0.3}};
  st.remove_escaped = true;
  const bool periodic = cfg.side == "periodic" && cfg.sector_deg < 360.0;
  if (periodic) st.periodic_sector_rad = s_rad;
  Simulation sim(st);
  const SceneMaterials mat = add_materials(sim, cfg.material);
  // Walls, kept for the snapshots' meshes (drawn over the simulated sector only).
  std::vector<std::pair<WallId, WallSpec>> walls;
  auto add_wall = [&](const WallSpec& w) { walls.emplace_back(sim.add_wall(w), w); };
  add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), mat.wall, "bed floor"});
  add_wall({FrustumWall{{0, 0, 0}, {0, 0, 1}, cfg.chute.pivot_z_m + 0.2, R, R, true}, Motion::fixed(),
            mat.wall, "throat wall"});
  if (cfg.sector_deg < 360.0 && !periodic) {
    // Side walls with the particles' own contact properties (seed's quarter model).
    add_wall({PlaneWall{{0, 0, 0}, {0, 1, 0}}, Motion::fixed(), mat.particle, "side wall 0"});
    add_wall({PlaneWall{{0, 0, 0}, {std::sin(s_rad), -std::cos(s_rad), 0}}, Motion::fixed(), mat.particle,
              "side wall 1"});
  }
  if (cfg.inner_radius_m > 0)
    add_wall({FrustumWall{
                  {0, 0, 0}, {0, 0, 1}, cfg.chute.pivot_z_m, cfg.inner_radius_m, cfg.inner_radius_m, false},
              Motion::fixed(), mat.wall, "inner wall"});
  sim.initialise();
  res.dt_s = sim.dt();

  // Initial stock line: the flat floor.
  monitors::ColumnGrid grid = cfg.columns;
  grid.base_z = 0.0;
  res.initial_r = grid.centres();
  res.initial_z.assign(res.initial_r.size(), 0.0);

  // Sources per circle: the sector is cut into sub-arcs as wide as the release region, released one after
  // the other as the chute passes (mass rate W = mass per circle x rotations per second). With side walls
  // in a sector narrower than 45 deg the tip's circumferential velocity is dropped: it would carry the
  // stream several degrees sideways into the side wall (its effect on the landing radius is below 0.2 %
  // here). A periodic sector keeps it: the stream re-enters through the other side.
  // A multi-ring program ([[charge.rings]]) changes the chute angle (so the exit) and the rate between rings:
  // one source layout per ring.
  const double sweep_s = s_rad / cfg.chute.omega_rad_per_s;
  const bool tangential = periodic || cfg.sector_deg >= 45.0;  // periodic: the stream may cross a side
  if (const auto bad = release_problem(cfg))
    throw core::InputError(bad->table + "." + bad->key + ": " + bad->message);
  const std::vector<RingSources> ring_sources = ring_layouts(cfg);
  std::vector<std::size_t> ring_of;  // per circle
  if (cfg.rings.size() <= 1) {
    ring_of.assign(static_cast<std::size_t>(cfg.circles), 0);
  } else {
    for (std::size_t q = 0; q < cfg.rings.size(); ++q)
      ring_of.insert(ring_of.end(), static_cast<std::size_t>(cfg.rings[q].circles), q);
  }
  const int K = ring_sources.front().K;
  std::vector<Vec3> recorded;
  if (cfg.feed.exit_velocity == "recorded") recorded = read_recorded_stream(cfg.feed.recorded_stream);
  SnapshotSeries snaps;
  double chute_t0 = 0.0;  // start of the current circle: the chute enters the sector then
  if (cfg.run.wants_snapshots() && !snapshot_base().empty()) {
    snaps = SnapshotSeries(snapshot_base(), cfg.run);
    const double span = cfg.sector_deg < 360.0 ? s_rad : 2 * std::numbers::pi;
    const Vec3 mid{std::cos(0.5 * span), std::sin(0.5 * span), 0.0};
    for (const auto& [id, w] : walls) {
      auto pose = [id](const Simulation& sm) { return sm.wall_pose(id); };
      const PlaneWall* plane = std::get_if<PlaneWall>(&w.shape);
      if (plane && plane->normal.z > 0.5) {
        snaps.add_mesh(w.name, mesh_of(DiskWall{{0, 0, 0}, {0, 0, 1}, R}, 0.0, span), pose);
      } else if (plane) {
        // A side wall: the half-plane from the axis out to the throat wall, as high as the throat wall.
        Vec3 e = normalized(cross(plane->normal, {0, 0, 1}));
        if (dot(e, mid) < 0) e = e * -1.0;
        const Vec3 up{0, 0, cfg.chute.pivot_z_m + 0.2};
        TriangleMesh m;
        m.add_triangle({0, 0, 0}, e * R, e * R + up);
        m.add_triangle({0, 0, 0}, e * R + up, up);
        snaps.add_mesh(w.name, std::move(m), pose);
      } else {
        snaps.add_wall(id, w, R + 0.05, span);
      }
    }
    // The chute is not a wall here (the stream starts at its tip): drawn where it is, sweeping the sector
    // at omega from the start of each circle, over the first sub-arc's centre at that time.
    const double omega = cfg.chute.omega_rad_per_s, az0 = 0.5 * s_rad / K;
    snaps.add_mesh("chute", mesh_of(chute_mesh(cfg.chute), 0.0),
                   [&chute_t0, omega, az0](const Simulation& sm) {
                     return Pose{Mat3::rotation({0, 0, 1}, az0 + omega * (sm.time() - chute_t0)), {0, 0, 0}};
                   });
  }
  core::Progress progress("charging " + cfg.case_name, cfg.circles, "circles");
  std::size_t n_sources = 0;
  // The sources of circle k (0-based) starting at t0: one per sub-arc of its ring.
  auto circle_sources = [&](int k, double t0) {
    const RingSources& rs = ring_sources[ring_of.at(static_cast<std::size_t>(k))];
    std::vector<SourceSpec> out;
    for (int j = 0; j < rs.K; ++j) {
      double az = (j + 0.5) / rs.K * s_rad;
      if (cfg.sector_deg < 360.0)
        az = std::clamp(az, std::min(rs.margin, 0.5 * s_rad), std::max(s_rad - rs.margin, 0.5 * s_rad));
      out.push_back(tip_source(rs.exit, cfg.feed, cfg.material, mat.particle, az, tangential, rs.W,
                               rs.sector_mass / rs.K, t0 + j * sweep_s / rs.K, false,
                               recorded.empty() ? nullptr : &recorded));
    }
    return out;
  };
  auto add_circle_sources = [&](int k, double t0) {
    for (const SourceSpec& sp : circle_sources(k, t0)) {
      sim.add_source(sp);
      ++n_sources;
    }
  };
  // Whether circle k (0-based) can be charged: the heap under its release regions against their bottom
  // (monitors/release_clearance.hpp). Only particles slower than half the chute's exit speed count as the
  // heap, so that the stream of a circle under way is not taken for it. Returns the stop when the heap has
  // reached a region; otherwise `note` says where the bed under the regions stands.
  auto heap_stop = [&](int k, bool during, std::string* note = nullptr) -> std::optional<ChargingStop> {
    const RingSources& rs = ring_sources[ring_of.at(static_cast<std::size_t>(k))];
    std::vector<monitors::ReleaseRegion> regions;
    for (const SourceSpec& sp : circle_sources(k, 0.0)) {
      const auto& c = std::get<CylinderRegion>(sp.region);
      regions.push_back({c.base.x, c.base.y, c.radius, c.base.z, c.base.z + c.height});
    }
    const Snapshot bed = snapshot(sim);
    std::vector<double> speed(bed.id.size());
    for (std::size_t q = 0; q < speed.size(); ++q)
      speed[q] = std::sqrt(bed.vx[q] * bed.vx[q] + bed.vy[q] * bed.vy[q] + bed.vz[q] * bed.vz[q]);
    const monitors::ReleaseClearance c = monitors::release_clearance(
        bed.view(), speed, regions, 0.5 * rs.exit.v_c, 0.0, periodic ? s_rad : 0.0);
    ChargingStop st;
    st.circle = k + 1;
    st.circles_requested = cfg.circles;
    st.during_circle = during;
    st.heap_top_m = c.heap_top_z;
    st.heap_r_m = c.heap_r;
    st.region_z_lo_m = regions[c.region].z_bottom;
    st.region_z_hi_m = regions[c.region].z_top;
    st.region_r_m = rs.exit.rho_t;
    st.tip_z_m = rs.exit.z_t;
    const double pivot_above = cfg.chute.pivot_z_m - cfg.stock_line_depth_m / cfg.length_scale;
    char b[1400];
    std::snprintf(
        b, sizeof b,
        "%s: the heap has reached the chute's release region %s circle %d of %d: the bed under the region "
        "stands %.1f mm above the initial bed (at r = %.1f mm; the region, at r = %.1f mm, spans z = "
        "%.2f-%.2f mm, the chute tip at z = %.2f mm), so the chute would plough into the burden. The run "
        "ends with the %d circle%s charged before it%s (charge.when_full = \"%s\"). Fixes: raise "
        "furnace.pivot_above_zero_mm (now %.4g mm), a larger %s (the tip sits higher), or fewer "
        "charge.circles (at most %d here)",
        cfg.case_name.c_str(), during ? "during" : "before", k + 1, cfg.circles, 1e3 * c.heap_top_z,
        1e3 * c.heap_r, 1e3 * rs.exit.rho_t, 1e3 * st.region_z_lo_m, 1e3 * st.region_z_hi_m,
        1e3 * rs.exit.z_t, k, k == 1 ? "" : "s",
        during ? " (its stream found no room there; the part of the circle charged is discarded)" : "",
        cfg.when_full.c_str(), 1e3 * pivot_above,
        cfg.rings.size() > 1 ? "chute_angle_deg in [[charge.rings]]" : "chute.inclination_deg", k);
    st.message = b;
    if (!c.reached()) {
      // Not the heap: what the bed under the region is, for the message of whatever else went wrong.
      char n[256];
      std::snprintf(n, sizeof n,
                    " (the bed under the release region stands at %.1f mm, %.1f mm below its bottom: the "
                    "heap is not what fills it)",
                    1e3 * c.heap_top_z, 1e3 * c.clearance_m);
      if (note) *note = n;
      return std::nullopt;
    }
    return st;
  };
  // Resume: the circles of an earlier run of the same key are measured again from their records, their
  // sources added again, and the state after the last of them is read back.
  const fs::path rdir = resume_dir();
  const int resumed = detail::resumable_checkpoints(rdir, "", "circles_done", cfg.circles, snaps.enabled());
  Snapshot last_bed;  // the bed after the last circle charged (a stop measures the bulk density on it)
  if (resumed > 0) {
    for (int k = 1; k <= resumed; ++k) {
      CircleRecord rec = read_circle_record(circle_file(rdir, k));
      add_circle_sources(k - 1, rec.t0);
      res.circles.push_back(measure_circle(rec, cfg, grid));
      if (k == resumed) last_bed = std::move(rec.bed);
    }
    sim.read_checkpoint(state_file(rdir, resumed));
    std::fprintf(stderr, "note: resumed %s after circle %d of %d from %s\n", cfg.case_name.c_str(), resumed,
                 cfg.circles, rdir.c_str());
  }
  // Progress by cost: a circle costs about (particles in the bed) x (steps), and the bed grows circle by
  // circle, so the later circles cost more than the first ones (a straight line in circles underestimates
  // what is left).
  double cost_done = 0.0, steps_sum = 0.0, particles_per_circle = 0.0;
  RunSummary s;
  for (int k = resumed; k < cfg.circles; ++k) {
    // The heap may have reached the chute tip in the circles before: then this one cannot be charged.
    if ((res.stop = heap_stop(k, false))) break;
    const auto circle_t0 = std::chrono::steady_clock::now();
    const double t0 = sim.time();
    const std::int64_t steps0 = sim.summary().steps;
    const ParticleId first_id = sim.particles().next_id;
    chute_t0 = t0;
    snaps.begin_circle(k + 1, first_id);
    const std::size_t sources_before = n_sources;
    add_circle_sources(k, t0);
    try {
      s = run_sources(sim, cfg.run, t0 + cfg.run.max_time_s, wall_t0, &snaps);
      if (s.ok())
        s = settle(sim, cfg.run, sim.time() + cfg.run.min_settle_s, sim.time() + cfg.run.max_time_s, wall_t0,
                   &snaps);
    } catch (const core::InputError& e) {
      // A source with no room (placement.cpp): the heap grown into the release region during this circle,
      // or a region too small for its rate (then the error stands, with where the bed is).
      std::string note;
      if (!(res.stop = heap_stop(k, true, &note))) throw core::InputError(e.what() + note);
      n_sources = sources_before;  // the circle is discarded: its sources count for nothing
      break;
    }
    if (!s.ok()) {
      snaps.write(sim, "failed");
      break;
    }
    CircleRecord rec;
    rec.t0 = t0;
    rec.first_id = first_id;
    rec.end_id = sim.particles().next_id;
    rec.simulated_time_s = sim.time() - t0;
    rec.wall_time_s = seconds_since(circle_t0);
    rec.bed = snapshot(sim);
    res.circles.push_back(measure_circle(rec, cfg, grid));
    if (!rdir.empty()) {
      // Record, state, then the index: a kill at any point leaves the previous complete set.
      fs::create_directories(rdir);
      write_circle_record(circle_file(rdir, k + 1), rec);
      sim.write_checkpoint(state_file(rdir, k + 1));
      core::H5Writer idx(rdir / "resume.h5");
      idx.attr("/", "kind", std::string("charging-resume"));
      idx.attr("/", "resume_key", resume_key());
      idx.attr("/", "circles_done", static_cast<std::int64_t>(k + 1));
      idx.commit();
      std::error_code ec;
      if (k > 0) fs::remove(state_file(rdir, k), ec);
    }
    last_bed = std::move(rec.bed);
    const auto& b = res.circles.back();
    const double steps = static_cast<double>(sim.summary().steps - steps0);
    const double n_bed = static_cast<double>(b.particles);
    const int done = k + 1 - resumed;
    cost_done += n_bed * steps;
    steps_sum += steps;
    particles_per_circle = n_bed / (k + 1);
    double cost_left = 0.0;
    for (int j = k + 2; j <= cfg.circles; ++j) cost_left += particles_per_circle * j * (steps_sum / done);
    char line[200];
    std::snprintf(line, sizeof line, "h %.1f mm, phi_in %.1f, phi_out %.1f deg, %lld particles",
                  1e3 * b.flanks.packing_height_m, b.flanks.phi_in_deg, b.flanks.phi_out_deg,
                  static_cast<long long>(b.particles));
    progress.update_by_cost(k + 1, cost_done, cost_done + cost_left, line);
    char label[32];
    std::snprintf(label, sizeof label, "circle_%03d", k + 1);
    snaps.write(sim, label);
  }
  progress.finish();
  if (res.stop) {
    // Not even the first circle charged: there is no result to keep, so the run failed either way.
    res.fail_when_full = cfg.when_full == "fail" || res.circles.empty();
    if (!res.fail_when_full) std::fprintf(stderr, "warning: %s\n", res.stop->message.c_str());
  }
  {
    const SizeDistribution sizes = sizes_of(cfg.material);
    std::vector<std::int64_t> counts(sizes.radii_m.size(), 0);
    for (std::size_t i = 0; i < n_sources; ++i) {
      const auto& c = sim.source_state(i).class_counts;
      for (std::size_t k = 0; k < c.size() && k < counts.size(); ++k) counts[k] += c[k];
    }
    res.insertion = insertion_check(sizes.radii_m, sizes.mass_fractions, counts);
  }
  res.status = s.status;
  res.status_message = res.stop ? res.stop->message : s.message;
  if (!res.circles.empty()) {
    // Bulk density: mass in the monitored region / volume under the stock line there.
    const auto& last = res.circles.back().columns;
    const double dr = (grid.r_max - grid.r_min) / grid.radial;
    double vol = 0, mass = 0;
    for (int i = 0; i < grid.radial; ++i) {
      const double ri = grid.r_min + i * dr, ro = ri + dr;
      vol += (last.height[static_cast<std::size_t>(i)] - grid.base_z) * 0.5 * grid.span_rad *
             (ro * ro - ri * ri);
    }
    // After a stop the engine may hold a circle cut short: the bed of the last circle charged instead.
    const Snapshot p = res.stop ? std::move(last_bed) : snapshot(sim);
    for (std::size_t q = 0; q < p.id.size(); ++q) {
      const double r = std::hypot(p.x[q], p.y[q]);
      double a = std::atan2(p.y[q], p.x[q]);
      if (a < 0) a += 2 * std::numbers::pi;
      if (r >= grid.r_min && r < grid.r_max && a < grid.span_rad) mass += p.m[q];
    }
    res.bulk_density_kg_per_m3 = vol > 0 ? mass / vol : 0.0;
  }
  res.wall_time_s = seconds_since(wall_t0);
  return res;
}

core::ChargingResultFile charging_record(const ChargingConfig& c, const ChargingResult& r) {
  core::ChargingResultFile f;
  f.case_name = c.case_name;
  f.fidelity = c.fidelity;
  f.phi0_deg = c.material.phi0_deg;
  f.theta_ch_deg = core::rad_to_deg(c.chute.inclination_rad);
  f.stock_line_depth_m = c.stock_line_depth_m;
  f.throat_radius_m = c.throat_radius_m;
  f.bulk_density_kg_per_m3 = r.bulk_density_kg_per_m3;
  f.length_scale = c.length_scale;
  f.sector_deg = c.sector_deg;
  f.side = c.side;
  f.feed_mode = c.feed.mode;
  f.contact_from = c.material.contact_from;
  f.status = r.status_name();
  f.status_message = r.status_message;
  f.circles_done = static_cast<std::int64_t>(r.circles.size());
  if (static_cast<int>(r.circles.size()) < c.circles) f.circles_requested = c.circles;
  if (r.stop) {
    f.stop_reason = "heap_at_chute";
    f.stop_circle = r.stop->circle;
    f.stop_heap_top_mm = 1e3 * r.stop->heap_top_m;
    f.stop_heap_r_mm = 1e3 * r.stop->heap_r_m;
    f.stop_release_z_min_mm = 1e3 * r.stop->region_z_lo_m;
    f.stop_release_z_max_mm = 1e3 * r.stop->region_z_hi_m;
    f.stop_release_r_mm = 1e3 * r.stop->region_r_m;
    f.stop_chute_tip_z_mm = 1e3 * r.stop->tip_z_m;
  }
  // A multi-ring program: theta_ch_deg is its first ring's angle; each circle says its own.
  std::vector<double> circle_angle_deg;
  if (c.rings.size() > 1) {
    f.rings = static_cast<std::int64_t>(c.rings.size());
    for (const auto& ring : c.rings)
      circle_angle_deg.insert(circle_angle_deg.end(), static_cast<std::size_t>(ring.circles),
                              core::rad_to_deg(ring.inclination_rad));
  }
  const auto& pp = c.material.particle_particle;
  const auto& pw = c.material.particle_wall;
  f.contact_particle_particle = {pp.restitution, pp.mu_s, pp.mu_r, pp.eta_r};
  f.contact_particle_wall = {pw.restitution, pw.mu_s, pw.mu_r, pw.eta_r};
  f.initial_r = r.initial_r;
  f.initial_z = r.initial_z;
  f.radial_bins_r = c.columns.centres();
  f.chute_v_c = r.exit.v_c;
  f.chute_rho_t = r.exit.rho_t;
  f.chute_z_t = r.exit.z_t;
  f.wall_time_s = r.wall_time_s;
  f.dt_s = r.dt_s;
  f.monitor_radial = c.columns.radial;
  f.monitor_circumferential = c.columns.circumferential;
  f.monitor_cell_height = c.columns.cell_height == monitors::CellHeight::kTop ? "top" : "surface";
  f.landing_method = core::to_string(core::LandingMethod::kWalk);
  f.landing_edge_fraction = kEdgeFraction;
  const double dr = (c.columns.r_max - c.columns.r_min) / c.columns.radial;
  const std::vector<double>* before = &r.initial_z;
  for (const auto& ci : r.circles) {
    core::ChargingCircle o;
    // Apparent volume: the stock line's rise in this circle over the monitored part of the sector.
    double vol = 0.0;
    for (std::size_t i = 0; i < ci.columns.height.size() && i < before->size(); ++i) {
      const double ri = c.columns.r_min + static_cast<double>(i) * dr, ro = ri + dr;
      vol += (ci.columns.height[i] - (*before)[i]) * 0.5 * c.columns.span_rad * (ro * ro - ri * ri);
    }
    o.apparent_volume_m3 = vol;
    before = &ci.columns.height;
    o.stock_line_r = ci.columns.r;
    o.stock_line_z = ci.columns.height;
    o.mass_fraction = ci.columns.mass_fraction;
    o.phi_in_deg = ci.flanks.phi_in_deg;
    o.phi_out_deg = ci.flanks.phi_out_deg;
    o.packing_height_m = ci.flanks.packing_height_m;
    o.r_apex_m = ci.flanks.r_apex_m;
    o.mass_charged_kg = ci.mass_charged_kg;
    o.landing_r_lower_m = ci.landing.r_lower;
    o.landing_r_centroid_m = ci.landing.r_centroid;
    o.landing_r_upper_m = ci.landing.r_upper;
    o.wall_time_s = ci.wall_time_s;
    o.simulated_time_s = ci.simulated_time_s;
    o.particles = static_cast<double>(ci.particles);
    if (f.circles.size() < circle_angle_deg.size()) o.chute_angle_deg = circle_angle_deg[f.circles.size()];
    f.circles.push_back(std::move(o));
  }
  return f;
}

void write_charging_result(core::H5Writer& w, const ChargingConfig& c, const ChargingResult& r) {
  core::write_charging(w, charging_record(c, r));
  write_contact_source(w, c.material);
  write_insertion_check(w, r.insertion);
}

}  // namespace stockline::dem::scenes
