// The trajectory test on the engine (see trajectory.hpp).
#include "stockline/dem/scenes/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "chute_mesh.hpp"
#include "scene_engine.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/units.hpp"

namespace stockline::dem::scenes {

namespace detail {
// A source at the chute tip releasing the stream with the closed-form exit velocity (feed.mode = source).
// `azimuth`: where the tip points; the region is a short vertical cylinder around the tip whose radius
// holds the stream cross-section (A = W / (rho_bulk v_c), at least one largest particle).
SourceSpec tip_source(const ChuteExit& e, const FeedConfig& f, const MaterialConfig& m, MaterialId mat,
                      double azimuth, bool tangential, double mass_rate, double total_mass, double start_s,
                      bool box, const std::vector<Vec3>* stream) {
  SourceSpec s;
  const double rmax = m.max_radius();
  // Stream cross-section at the tip: A = W / (rho_bulk v_c) spread over the stream width; never thinner
  // than one largest particle.
  const double area = mass_rate / (f.stream_bulk_density * e.v_c);
  const double thick = std::max(2.0 * rmax, area / f.stream_width_m);
  const double c = std::cos(azimuth), sn = std::sin(azimuth);
  if (box) {  // azimuth 0 only: width along y (tangential), thickness along x (radial)
    s.region = BoxRegion{{e.rho_t - 0.5 * thick, -0.5 * f.stream_width_m, e.z_t - 2 * rmax},
                         {e.rho_t + 0.5 * thick, 0.5 * f.stream_width_m, e.z_t + 2 * rmax}};
  } else {  // any azimuth: a short vertical cylinder around the tip
    s.region = CylinderRegion{
        {e.rho_t * c, e.rho_t * sn, e.z_t - 2 * rmax}, std::max(2.0 * rmax, 0.5 * thick), 4.0 * rmax};
  }
  const double ut = tangential ? e.u_t : 0.0;
  s.velocity = {e.u_r * c - ut * sn, e.u_r * sn + ut * c, -e.w_down};
  s.velocity_jitter_m_per_s = f.speed_spread * e.v_c * std::sqrt(3.0);  // uniform on [-j, j]: rms j / sqrt(3)
  if (stream && !stream->empty()) {
    s.velocity_jitter_m_per_s = 0.0;
    s.velocity_samples.reserve(stream->size());
    for (const Vec3& u : *stream) {
      const double t = tangential ? u.y : 0.0;
      s.velocity_samples.push_back({u.x * c - t * sn, u.x * sn + t * c, u.z});
    }
  }
  s.sizes = sizes_of(m);
  s.material = mat;
  s.mass_rate_kg_per_s = mass_rate;
  s.total_mass_kg = total_mass;
  s.start_s = start_s;
  s.interval_s = 1e-3;
  return s;
}
std::vector<Vec3> read_recorded_stream(const std::string& file) {
  core::H5Reader r(file);
  if (!r.has_attr("/", "kind") || r.attr_string("/", "kind") != "trajectory")
    throw core::InputError(file +
                           ": not a trajectory-test result (root attribute kind = \"trajectory\" expected)");
  for (const char* d : {"/stream/u_r", "/stream/u_t", "/stream/v_z"})
    if (!r.exists(d))
      throw core::InputError(file + ": no dataset " + d +
                             " (written by stockline simulate on a trajectory config)");
  const auto ur = r.doubles("/stream/u_r"), ut = r.doubles("/stream/u_t"), vz = r.doubles("/stream/v_z");
  if (ur.empty() || ur.size() != ut.size() || ur.size() != vz.size())
    throw core::InputError(file + ": /stream holds no particles (or datasets of different lengths)");
  std::vector<Vec3> out(ur.size());
  for (std::size_t k = 0; k < ur.size(); ++k) out[k] = {ur[k], ut[k], vz[k]};
  return out;
}
}  // namespace detail

TrajectoryResult run_trajectory_test(const TrajectoryConfig& cfg, std::uint64_t seed) {
  using namespace detail;
  const auto wall_t0 = std::chrono::steady_clock::now();
  TrajectoryResult res;
  res.exit = chute_exit(cfg.chute);
  res.model_centroid_m = landing_radius_on_plane(res.exit, cfg.capture_z_m);

  SimulationSettings st = make_settings(cfg.material, cfg.run, seed);
  const double rmax = cfg.material.max_radius();
  st.kill_below_z = cfg.capture_z_m - 10 * rmax;
  const double span = cfg.throat_radius_m * 3 + 0.2;
  st.domain = Box{{-span, -span, cfg.capture_z_m - 0.5},
                  {span, span, cfg.chute.pivot_z_m + cfg.feed.pipe_distance_m + 0.5}};
  st.remove_escaped = true;
  Simulation sim(st);
  const SceneMaterials mat = add_materials(sim, cfg.material);
  std::vector<std::pair<WallId, WallSpec>> walls;  // for the snapshots' meshes
  if (cfg.feed.mode == "source") {
    sim.add_source(tip_source(res.exit, cfg.feed, cfg.material, mat.particle, 0.0, true,
                              cfg.feed.mass_rate_kg_per_s, cfg.mass_kg, 0.0, true));
  } else {
    // Feeding pipe on the axis above the pivot, rotating chute below it.
    const double rp = 0.5 * cfg.feed.pipe_diameter_m;
    const double z_pipe = cfg.chute.pivot_z_m + 0.5 * cfg.chute.width_m;
    const WallSpec pipe{FrustumWall{{0, 0, z_pipe}, {0, 0, 1}, cfg.feed.pipe_distance_m, rp, rp, true},
                        Motion::fixed(), mat.wall, "feeding pipe"};
    const WallSpec chute{chute_mesh(cfg.chute),
                         Motion::rotation({0, 0, 0}, {0, 0, 1}, cfg.chute.omega_rad_per_s), mat.wall,
                         "chute"};
    walls.emplace_back(sim.add_wall(pipe), pipe);
    walls.emplace_back(sim.add_wall(chute), chute);
    SourceSpec s;
    s.region = CylinderRegion{{0, 0, z_pipe + cfg.feed.pipe_distance_m - 0.04}, rp - 2 * rmax, 0.03};
    s.sizes = sizes_of(cfg.material);
    s.material = mat.particle;
    s.mass_rate_kg_per_s = cfg.feed.mass_rate_kg_per_s;
    s.total_mass_kg = cfg.mass_kg;
    s.interval_s = 2e-3;
    s.velocity = {0, 0, -0.5};
    sim.add_source(s);
  }
  sim.initialise();
  res.dt_s = sim.dt();
  monitors::CapturePlane plane(cfg.capture_z_m);
  SnapshotSeries snaps;
  if (cfg.run.wants_snapshots() && !snapshot_base().empty()) {
    snaps = SnapshotSeries(snapshot_base(), cfg.run);
    for (const auto& [id, w] : walls) snaps.add_wall(id, w, 0.2);
  }
  // Observe every few steps; recorded particles are removed (they have landed).
  const double every = std::max(sim.dt() * 10, 0.2 * (10 * rmax) / std::max(1.0, res.exit.w_down + 3.0));
  RunSummary s;
  bool done = false;
  double empty_since = -1;
  std::vector<std::uint64_t> recorded;  // ids already recorded at the tip radius (sorted)
  while (!done) {
    s = run_observed(
        sim, std::min(cfg.run.max_time_s, sim.time() + 0.05), every,
        [&](const Simulation& sm) {
          Snapshot p = snapshot(sm);
          for (std::size_t k = 0; k < p.id.size(); ++k) {
            const double rho = std::hypot(p.x[k], p.y[k]);
            if (rho < res.exit.rho_t || std::binary_search(recorded.begin(), recorded.end(), p.id[k]))
              continue;
            recorded.insert(std::upper_bound(recorded.begin(), recorded.end(), p.id[k]), p.id[k]);
            const double er_x = p.x[k] / rho, er_y = p.y[k] / rho;
            res.stream_u_r.push_back(p.vx[k] * er_x + p.vy[k] * er_y);
            res.stream_u_t.push_back(-p.vx[k] * er_y + p.vy[k] * er_x);
            res.stream_v_z.push_back(p.vz[k]);
            res.stream_radius.push_back(p.r[k]);
            res.stream_z.push_back(p.z[k]);
          }
          const auto hit = plane.observe(p.id, p.view(), p.vx, p.vy, p.vz, sm.time());
          if (!hit.empty()) {
            std::vector<std::uint64_t> gone;
            for (auto k : hit) gone.push_back(p.id[k]);
            std::sort(gone.begin(), gone.end());
            sim.remove_if([&](const ParticleStore& ps, std::size_t i) {
              return std::binary_search(gone.begin(), gone.end(), ps.id[i]);
            });
          }
          return true;
        },
        cfg.run.max_wall_s > 0 ? std::max(1e-3, cfg.run.max_wall_s - seconds_since(wall_t0)) : 0.0, &snaps);
    if (!s.ok()) break;
    if (sim.sources_done() && sim.particles().size() == 0) {
      if (empty_since < 0) empty_since = sim.time();
      done = true;
    }
    if (sim.time() >= cfg.run.max_time_s - 0.5 * sim.dt()) {
      if (!done) {
        // Particles left on the chute or in the pipe at the limit: report, but keep what landed.
        s.status = dem::RunStatus::kTimeout;
        s.message = std::to_string(sim.particles().size()) +
                    " particles had not reached the capture plane by " + std::to_string(cfg.run.max_time_s) +
                    " s";
      }
      break;
    }
  }
  snaps.write(sim, "end");
  res.status = s.status;
  res.status_message = s.message;
  res.particles_inserted = s.inserted;
  res.crossing_r_m = plane.radii();
  res.crossing_mass_kg = plane.masses();
  res.crossing_t_s = plane.times();
  res.landing = monitors::landing_statistics(res.crossing_r_m, res.crossing_mass_kg, cfg.landing);
  res.simulated_time_s = sim.time();
  res.wall_time_s = seconds_since(wall_t0);
  return res;
}

void write_trajectory_result(core::H5Writer& w, const TrajectoryConfig& c, const TrajectoryResult& r) {
  w.attr("/", "kind", std::string("trajectory"));
  w.attr("/", "name", c.name);
  w.attr("/", "status", std::string(to_string(r.status)));
  w.attr("/", "status_message", r.status_message);
  w.attr("/", "feed_mode", c.feed.mode);
  w.attr("/", "phi0_deg", c.material.phi0_deg);
  w.attr("/", "theta_ch_deg", core::rad_to_deg(c.chute.inclination_rad));
  w.attr("/", "chute_length_m", c.chute.length_m);
  w.attr("/", "chute_speed_rpm", core::rad_per_s_to_rpm(c.chute.omega_rad_per_s));
  w.attr("/", "edge_fraction", c.landing.edge_fraction);
  w.attr("/", "edge_method", c.landing.method);
  w.write_scalar("/capture_z", c.capture_z_m, "m", "height of the capture plane");
  w.write("/bin_r", r.landing.bin_r, "m", "centres of the radial bins");
  w.write("/mass_fraction", r.landing.mass_fraction, "1", "radial mass fraction of the captured stream");
  w.write_scalar("/landing_r_lower", r.landing.r_lower, "m",
                 "lower (inner) edge: mass fraction falls to the edge fraction");
  w.write_scalar("/landing_r_centroid", r.landing.r_centroid, "m", "radius of the maximum mass fraction");
  w.write_scalar("/landing_r_upper", r.landing.r_upper, "m", "upper (outer) edge");
  w.write("/crossing_r", r.crossing_r_m, "m", "crossing radius of each captured particle");
  w.write("/crossing_mass", r.crossing_mass_kg, "kg", "mass of each captured particle");
  w.write("/crossing_t", r.crossing_t_s, "s", "crossing time of each captured particle");
  w.write_scalar("/captured_mass", r.landing.total_mass, "kg", "captured mass inside the binned range");
  w.write("/stream/u_r", r.stream_u_r, "m/s",
          "radial velocity of each particle where it first passed the tip radius rho_t");
  w.write("/stream/u_t", r.stream_u_t, "m/s",
          "tangential velocity there (positive: counter-clockwise about z)");
  w.write("/stream/v_z", r.stream_v_z, "m/s", "vertical velocity there");
  w.write("/stream/radius", r.stream_radius, "m", "particle radius");
  w.write("/stream/z", r.stream_z, "m", "height where it was observed beyond rho_t");
  w.write_scalar("/model/v_c", r.exit.v_c, "m/s", "closed-form chute exit speed (growth-model.md section 1)");
  w.write_scalar("/model/rho_t", r.exit.rho_t, "m", "release radius");
  w.write_scalar("/model/z_t", r.exit.z_t, "m", "release height");
  w.write_scalar("/model/landing_r_centroid", r.model_centroid_m, "m",
                 "closed-form centroid landing radius on the plane");
  w.write_scalar("/particles_inserted", static_cast<double>(r.particles_inserted), "1", "particles inserted");
  w.write_scalar("/simulated_time", r.simulated_time_s, "s", "simulated time");
  w.write_scalar("/wall_time", r.wall_time_s, "s", "wall-clock time");
  w.write_scalar("/dt", r.dt_s, "s", "time step");
}

}  // namespace stockline::dem::scenes
