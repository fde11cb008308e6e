// Charging the scaled furnace on the engine (see charging.hpp).
#include "stockline/dem/scenes/charging.hpp"

#include <cmath>
#include <numbers>

#include "chute_mesh.hpp"
#include "scene_engine.hpp"
#include "stockline/core/landing.hpp"
#include "stockline/core/progress.hpp"

namespace stockline::dem::scenes {

namespace {
constexpr double kEdgeFraction = 0.03;  // the seed's 3 % edges of the landing distribution
}  // namespace

ChargingResult run_charging(const ChargingConfig& cfg, std::uint64_t seed) {
  using namespace detail;
  const auto wall_t0 = std::chrono::steady_clock::now();
  ChargingResult res;
  res.exit = chute_exit(cfg.chute);
  const double R = cfg.throat_radius_m, s_rad = cfg.sector_deg * std::numbers::pi / 180.0;
  const double rmax = cfg.material.max_radius();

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
  struct RingSources {
    ChuteExit exit;
    double W = 0.0, src_r = 0.0, margin = 0.0, sector_mass = 0.0;
    int K = 1;
  };
  auto layout = [&](const ChuteExit& ex, double W, double sector_mass) {
    RingSources r{ex, W, 0.0, 0.0, sector_mass, 1};
    r.src_r = std::max(2.0 * rmax, 0.5 * std::max(2.0 * rmax, W / (cfg.feed.stream_bulk_density * ex.v_c) /
                                                                  cfg.feed.stream_width_m));
    r.K = std::max(1, static_cast<int>(std::ceil(s_rad * ex.rho_t / (2.0 * r.src_r + 2.0 * rmax))));
    r.margin = (r.src_r + rmax) / std::max(ex.rho_t, 1e-9);  // keep release regions off the side walls
    return r;
  };
  std::vector<RingSources> ring_sources;
  std::vector<std::size_t> ring_of;  // per circle
  if (cfg.rings.size() <= 1) {
    ring_sources.push_back(layout(res.exit, cfg.feed.mass_rate_kg_per_s, cfg.sector_mass_kg()));
    ring_of.assign(static_cast<std::size_t>(cfg.circles), 0);
  } else {
    for (std::size_t q = 0; q < cfg.rings.size(); ++q) {
      ChuteGeometry g = cfg.chute;
      g.inclination_rad = cfg.rings[q].inclination_rad;
      const double m = cfg.rings[q].mass_per_circle_kg;
      ring_sources.push_back(layout(chute_exit(g), m * cfg.chute.omega_rad_per_s / (2.0 * std::numbers::pi),
                                    m * cfg.sector_deg / 360.0));
      ring_of.insert(ring_of.end(), static_cast<std::size_t>(cfg.rings[q].circles), q);
    }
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
  RunSummary s;
  for (int k = 0; k < cfg.circles; ++k) {
    const auto circle_t0 = std::chrono::steady_clock::now();
    const double t0 = sim.time();
    const ParticleId first_id = sim.particles().next_id;
    chute_t0 = t0;
    snaps.begin_circle(k + 1, first_id);
    const RingSources& rs = ring_sources[ring_of.at(static_cast<std::size_t>(k))];
    for (int j = 0; j < rs.K; ++j) {
      double az = (j + 0.5) / rs.K * s_rad;
      if (cfg.sector_deg < 360.0)
        az = std::clamp(az, std::min(rs.margin, 0.5 * s_rad), std::max(s_rad - rs.margin, 0.5 * s_rad));
      sim.add_source(tip_source(rs.exit, cfg.feed, cfg.material, mat.particle, az, tangential, rs.W,
                                rs.sector_mass / rs.K, t0 + j * sweep_s / rs.K, false,
                                recorded.empty() ? nullptr : &recorded));
    }
    s = run_sources(sim, cfg.run, t0 + cfg.run.max_time_s, wall_t0, &snaps);
    if (s.ok())
      s = settle(sim, cfg.run, sim.time() + cfg.run.min_settle_s, sim.time() + cfg.run.max_time_s, wall_t0,
                 &snaps);
    if (!s.ok()) {
      snaps.write(sim, "failed");
      break;
    }
    const ParticleId end_id = sim.particles().next_id;
    Snapshot p = snapshot(sim);
    std::vector<std::uint8_t> mask(p.id.size());
    for (std::size_t q = 0; q < p.id.size(); ++q) mask[q] = p.id[q] >= first_id && p.id[q] < end_id;
    CircleResult c;
    c.columns = monitors::sample_columns(p.view(), grid, mask);
    c.flanks = monitors::fit_flanks(c.columns.r, c.columns.height, grid.base_z, cfg.flanks);
    // The three landing radii from this circle's radial mass fraction (the seed's reading: maximum and 3 %).
    const core::LandingEdges e = c.columns.r.size() >= 3
                                     ? core::landing_edges(c.columns.r, c.columns.mass_fraction,
                                                           kEdgeFraction, core::LandingMethod::kWalk)
                                     : core::LandingEdges{std::nan(""), std::nan(""), std::nan(""), false};
    c.landing.bin_r = c.columns.r;
    c.landing.mass_fraction = c.columns.mass_fraction;
    c.landing.r_lower = e.lower;
    c.landing.r_centroid = e.centroid;
    c.landing.r_upper = e.upper;
    for (std::size_t q = 0; q < p.id.size(); ++q)
      if (mask[q]) c.mass_charged_kg += p.m[q];
    c.particles = static_cast<std::int64_t>(p.id.size());
    c.simulated_time_s = sim.time() - t0;
    c.wall_time_s = seconds_since(circle_t0);
    res.circles.push_back(std::move(c));
    const auto& b = res.circles.back();
    char line[200];
    std::snprintf(line, sizeof line, "h %.1f mm, phi_in %.1f, phi_out %.1f deg, %lld particles",
                  1e3 * b.flanks.packing_height_m, b.flanks.phi_in_deg, b.flanks.phi_out_deg,
                  static_cast<long long>(b.particles));
    progress.update(k + 1, line);
    char label[32];
    std::snprintf(label, sizeof label, "circle_%03d", k + 1);
    snaps.write(sim, label);
  }
  progress.finish();
  res.status = status_of(s);
  res.status_message = s.message;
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
    Snapshot p = snapshot(sim);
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
  f.theta_ch_deg = c.chute.inclination_rad * 180.0 / std::numbers::pi;
  f.stock_line_depth_m = c.stock_line_depth_m;
  f.throat_radius_m = c.throat_radius_m;
  f.bulk_density_kg_per_m3 = r.bulk_density_kg_per_m3;
  f.length_scale = c.length_scale;
  f.sector_deg = c.sector_deg;
  f.side = c.side;
  f.feed_mode = c.feed.mode;
  f.contact_from = c.material.contact_from;
  f.status = to_string(r.status);
  f.status_message = r.status_message;
  f.circles_done = static_cast<std::int64_t>(r.circles.size());
  // A multi-ring program: theta_ch_deg is its first ring's angle; each circle says its own.
  std::vector<double> circle_angle_deg;
  if (c.rings.size() > 1) {
    f.rings = static_cast<std::int64_t>(c.rings.size());
    for (const auto& ring : c.rings)
      circle_angle_deg.insert(circle_angle_deg.end(), static_cast<std::size_t>(ring.circles),
                              ring.inclination_rad * 180.0 / std::numbers::pi);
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
}

}  // namespace stockline::dem::scenes
