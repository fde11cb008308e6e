// The natural repose test on the engine (see repose.hpp).
#include "stockline/dem/scenes/repose.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>

#include "scene_engine.hpp"
#include "stockline/core/store.hpp"
#include "stockline/core/units.hpp"
#include "stockline/dem/monitors/surface.hpp"
#include "stockline/dem/scenes/scene_common.hpp"

namespace stockline::dem::scenes {

namespace {
namespace fs = std::filesystem;

// Resumable repose runs (`stockline simulate`: resume_dir() is set): the engine state after each finished
// stage goes into the resume folder, then an index naming the stage (written last, each file atomically).
// Stages: 1 poured; with a lifted cylinder also 2 settled inside it and 3 cylinder lifted. A run of the same
// key restores the state after the last finished stage and runs the rest, ending with the same result bit
// for bit; a folder of another key (config text, seed, program version, thread count) or a run with
// snapshots starts fresh, said on stderr.
fs::path stage_state(const fs::path& dir, int stage) {
  return dir / ("state_" + std::to_string(stage) + ".h5");
}

void checkpoint_stage(const fs::path& dir, const Simulation& sim, int stage) {
  if (dir.empty()) return;
  fs::create_directories(dir);
  sim.write_checkpoint(stage_state(dir, stage));
  core::H5Writer idx(dir / "resume.h5");
  idx.attr("/", "kind", std::string("repose-resume"));
  idx.attr("/", "resume_key", resume_key());
  idx.attr("/", "stages_done", static_cast<std::int64_t>(stage));
  idx.commit();
  std::error_code ec;
  if (stage > 1) fs::remove(stage_state(dir, stage - 1), ec);
}
}  // namespace

ReposeResult run_repose_test(const ReposeConfig& cfg_in, std::uint64_t seed) {
  using namespace detail;
  const auto wall_t0 = std::chrono::steady_clock::now();
  ReposeConfig cfg = cfg_in;
  auto& pp = cfg.material.particle_particle;
  auto& pw = cfg.material.particle_wall;

  const double R = 0.5 * cfg.base_diameter_m;
  SimulationSettings st = make_settings(cfg.material, cfg.run, seed);
  st.kill_below_z = -cfg.kill_depth_m;
  const double top = cfg.pour_height_m + std::max(cfg.funnel_height_m, cfg.cylinder_height_m) + 0.2;
  st.domain =
      Box{{-2 * R - 0.1, -2 * R - 0.1, -cfg.kill_depth_m - 0.1}, {2 * R + 0.1, 2 * R + 0.1, top + 0.5}};
  st.remove_escaped = true;
  Simulation sim(st);
  const SceneMaterials mat = add_materials(sim, cfg.material);
  std::vector<std::pair<WallId, WallSpec>> walls;  // for the snapshots' meshes
  auto add_wall = [&](const WallSpec& w) {
    walls.emplace_back(sim.add_wall(w), w);
    return walls.back().first;
  };
  add_wall({DiskWall{{0, 0, 0}, {0, 0, 1}, R}, Motion::fixed(), mat.wall, "base"});

  const SizeDistribution sizes = sizes_of(cfg.material);
  const double rmax = cfg.material.max_radius();
  SourceSpec src;
  src.sizes = sizes;
  src.material = mat.particle;
  src.mass_rate_kg_per_s = cfg.mass_rate_kg_per_s;
  src.total_mass_kg = cfg.mass_kg;
  src.interval_s = 2e-3;
  std::optional<WallId> cylinder;
  if (cfg.pour == "funnel") {
    const double z0 = cfg.pour_height_m;
    add_wall({FrustumWall{{0, 0, z0},
                          {0, 0, 1},
                          cfg.funnel_height_m,
                          0.5 * cfg.funnel_outlet_diameter_m,
                          0.5 * cfg.funnel_top_diameter_m,
                          true},
              Motion::fixed(), mat.wall, "funnel"});
    // Fill region: a cylinder above the funnel mouth, inside its top radius.
    src.region = CylinderRegion{
        {0, 0, z0 + cfg.funnel_height_m + 2 * rmax}, 0.5 * cfg.funnel_top_diameter_m - 2 * rmax, 0.03};
  } else {
    const double rc = 0.5 * cfg.cylinder_diameter_m;
    cylinder = add_wall({FrustumWall{{0, 0, 0}, {0, 0, 1}, cfg.cylinder_height_m, rc, rc, true},
                         Motion::fixed(), mat.wall, "cylinder"});
    src.region =
        CylinderRegion{{0, 0, cfg.cylinder_height_m * 0.6}, rc - 2 * rmax, cfg.cylinder_height_m * 0.35};
  }
  sim.add_source(src);

  ReposeResult res;
  res.particle_particle = pp;
  res.particle_wall = pw;
  auto finish = [&](const RunSummary& s) {
    res.status = s.status;
    res.status_message = s.message;
    res.simulated_time_s = sim.time();
    res.wall_time_s = seconds_since(wall_t0);
    res.dt_s = sim.dt();
    res.particles_inserted = s.inserted;
    res.insertion = insertion_check(sizes.radii_m, sizes.mass_fractions, sim.source_state(0).class_counts);
    return res;
  };
  SnapshotSeries snaps;
  if (cfg.run.wants_snapshots() && !snapshot_base().empty()) {
    snaps = SnapshotSeries(snapshot_base(), cfg.run);
    for (const auto& [id, w] : walls) snaps.add_wall(id, w, R);
  }
  sim.initialise();
  const fs::path rdir = resume_dir();
  const int done =
      detail::resumable_checkpoints(rdir, "repose-resume", "stages_done", cylinder ? 3 : 1, snaps.enabled());
  if (done > 0) {
    sim.read_checkpoint(stage_state(rdir, done));
    std::fprintf(stderr, "note: resumed %s after stage %d of %d from %s\n", cfg.name.c_str(), done,
                 cylinder ? 3 : 1, rdir.c_str());
  }
  RunSummary s;
  if (done < 1) {
    s = run_sources(sim, cfg.run, cfg.run.max_time_s, wall_t0, &snaps);
    if (!s.ok()) return finish(s);
    snaps.write(sim, "poured");
    checkpoint_stage(rdir, sim, 1);
  }
  if (cylinder && done < 2) {
    s = settle(sim, cfg.run, sim.time() + cfg.run.min_settle_s, cfg.run.max_time_s, wall_t0, &snaps);
    if (!s.ok()) return finish(s);
    checkpoint_stage(rdir, sim, 2);
  }
  if (cylinder && done < 3) {
    sim.set_wall_motion(*cylinder, Motion::translation({0, 0, cfg.cylinder_lift_speed_m_per_s}, sim.time()));
    const double lift_time = (cfg.pour_height_m + cfg.cylinder_height_m) / cfg.cylinder_lift_speed_m_per_s;
    s = run_observed(
        sim, std::min(cfg.run.max_time_s, sim.time() + lift_time), 0.0, {},
        cfg.run.max_wall_s > 0 ? std::max(1e-3, cfg.run.max_wall_s - seconds_since(wall_t0)) : 0.0, &snaps);
    if (!s.ok()) return finish(s);
    sim.set_wall_enabled(*cylinder, false);
    checkpoint_stage(rdir, sim, 3);
  }
  s = settle(sim, cfg.run, sim.time() + cfg.run.min_settle_s, cfg.run.max_time_s, wall_t0, &snaps);
  finish(s);
  snaps.write(sim, "settled");
  if (!s.ok()) return res;

  // Measure: free surface of the particles resting on the base. Particles left resting on the funnel wall
  // (coke with rolling resistance can stay on a steep cone) are not part of the heap: only particles below
  // the funnel outlet count.
  Snapshot p = snapshot(sim);
  Snapshot on;
  const double z_cut = cfg.pour == "funnel" ? cfg.pour_height_m : std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < p.x.size(); ++k)
    if (p.z[k] >= z_cut) {
      res.mass_held_kg += p.m[k];
    } else if (p.z[k] > -p.r[k] && std::hypot(p.x[k], p.y[k]) < R + p.r[k]) {
      on.x.push_back(p.x[k]), on.y.push_back(p.y[k]), on.z.push_back(p.z[k]);
      on.r.push_back(p.r[k]), on.m.push_back(p.m[k]);
    }
  res.particles_on_base = static_cast<std::int64_t>(on.x.size());
  for (double m : on.m) res.mass_on_base_kg += m;
  monitors::SurfaceGrid g;
  g.r_max = R;
  g.radial_bins = cfg.radial_bins;
  g.sectors = cfg.sectors;
  const monitors::FreeSurface surf = monitors::extract_free_surface(on.view(), g);
  // The heap foot: where the surface stands two largest diameters above the base; never beyond the base.
  res.heap_radius_m = std::min(R, monitors::heap_foot_radius(surf, 0.0, 4 * rmax));
  if (!(res.heap_radius_m > 0)) res.heap_radius_m = R;
  const auto m =
      monitors::measure_repose(surf, cfg.flank_from * res.heap_radius_m, cfg.flank_to * res.heap_radius_m);
  res.angle_deg = m.angle_deg;
  res.sector_angles_deg = m.sector_angles_deg;
  res.spread_deg = m.spread_deg;
  res.residual_m = m.residual_m;
  for (const auto& pt : surf.points) {
    res.surface_r_m.push_back(pt.r);
    res.surface_z_m.push_back(pt.z);
    res.surface_sector.push_back(pt.sector);
    res.heap_height_m = std::max(res.heap_height_m, pt.z);
  }
  res.cone_angle_deg = core::rad_to_deg(std::atan2(res.heap_height_m, res.heap_radius_m));
  if (res.mass_held_kg > 0.05 * cfg.mass_kg) {
    // A blocked funnel (an arch over the outlet, e.g. at high sliding friction) leaves a small heap whose
    // angle says nothing about the material: not a measurement.
    res.status = RunStatus::kUnmeasurable;
    res.status_message = "funnel blocked: " + std::to_string(res.mass_held_kg) + " kg of the " +
                         std::to_string(cfg.mass_kg) +
                         " kg poured still rest in or on the funnel (above its outlet) after settling; widen "
                         "pour.funnel.outlet_diameter_mm";
  } else if (m.valid_sectors == 0) {
    res.status = RunStatus::kUnmeasurable;
    res.status_message = "no heap to measure: fewer than 3 surface points on the flank in every sector";
  }
  res.wall_time_s = seconds_since(wall_t0);
  return res;
}

void write_repose_result(core::H5Writer& w, const ReposeConfig& c, const ReposeResult& r) {
  w.attr("/", "kind", std::string("repose"));
  w.attr("/", "name", c.name);
  w.attr("/", "status", std::string(to_string(r.status)));
  w.attr("/", "status_message", r.status_message);
  w.attr("/", "phi0_deg", c.material.phi0_deg);
  w.attr("/", "pour", c.pour);
  write_insertion_check(w, r.insertion);
  w.write_scalar("/angle", r.angle_deg, "deg", "angle of repose: mean of the sector flank-fit angles");
  w.write("/sector_angles", r.sector_angles_deg, "deg",
          "flank-fit angle of each sector (NaN: too few points)");
  w.write_scalar("/spread", r.spread_deg, "deg", "sample standard deviation of the sector angles");
  w.write_scalar("/residual", r.residual_m, "m", "pooled rms vertical residual of the sector line fits");
  w.write_scalar("/heap_radius", r.heap_radius_m, "m", "heap foot radius (flank window is a fraction of it)");
  w.write_scalar("/heap_height", r.heap_height_m, "m", "highest surface point above the base");
  w.write_scalar("/cone_angle", r.cone_angle_deg, "deg",
                 "atan(heap_height / heap_radius): apex-to-foot cone angle");
  w.write_scalar("/flank_from", c.flank_from * r.heap_radius_m, "m", "inner end of the fitted flank");
  w.write_scalar("/flank_to", c.flank_to * r.heap_radius_m, "m", "outer end of the fitted flank");
  w.write("/surface/r", r.surface_r_m, "m", "free-surface points: radius of the top particle of each bin");
  w.write("/surface/z", r.surface_z_m, "m", "free-surface points: top of that particle (z + radius)");
  w.write("/surface/sector", r.surface_sector, "1", "sector index of each surface point");
  w.write_scalar("/base_diameter", c.base_diameter_m, "m", "diameter of the base disk");
  w.write_scalar("/mass_on_base", r.mass_on_base_kg, "kg", "mass resting on the base at the end");
  w.write_scalar("/mass_held", r.mass_held_kg, "kg", "funnel pour: mass left at or above the funnel outlet");
  w.write_scalar("/particles_on_base", static_cast<double>(r.particles_on_base), "1",
                 "particles on the base");
  w.write_scalar("/particles_inserted", static_cast<double>(r.particles_inserted), "1", "particles inserted");
  w.write_scalar("/simulated_time", r.simulated_time_s, "s", "simulated time");
  w.write_scalar("/wall_time", r.wall_time_s, "s", "wall-clock time of the run");
  w.write_scalar("/dt", r.dt_s, "s", "time step");
  const auto& pp = r.particle_particle;
  const auto& pw = r.particle_wall;
  w.write("/contact/particle_particle", std::vector<double>{pp.restitution, pp.mu_s, pp.mu_r, pp.eta_r}, "1",
          "coke-coke e, mu_s, mu_r, eta_r used");
  w.write("/contact/particle_wall", std::vector<double>{pw.restitution, pw.mu_s, pw.mu_r, pw.eta_r}, "1",
          "coke-wall e, mu_s, mu_r, eta_r used");
  write_contact_source(w, c.material);
}

}  // namespace stockline::dem::scenes
