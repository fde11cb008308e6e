#include "stockline/dem/scenes/registry.hpp"

#include <cmath>
#include <iostream>

#include "stockline/dem/scenes/charging.hpp"
#include "stockline/dem/scenes/repose.hpp"
#include "stockline/dem/scenes/trajectory.hpp"

namespace stockline::dem::scenes {

namespace {

nlohmann::json nan_safe(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The steps every scene shares: parse, seed, snapshots beside the result file, run, write, status.
template <class Config, class Result, class Parse, class Run, class Write, class Summary>
SceneOutcome run_scene(core::Section& root, const SceneRequest& rq, Parse parse, Run run, Write write,
                       Summary summary) {
  const Config c = parse(root);
  // What the material reader noticed (another fidelity than its calibration file, a provisional phi0 row):
  // on stderr now, in the summary and, through the scene's writer, in the result (/contact/warnings).
  for (const auto& m : c.material.warnings) std::cerr << "warning: " << m << "\n";
  SceneOutcome o;
  o.seed = rq.seed.value_or(c.seed);
  o.snapshots = c.run.wants_snapshots();
  // The scene-wide settings below are cleared however the run ends (one scene at a time).
  struct Reset {
    ~Reset() {
      set_snapshot_base({});
      set_snapshot_provenance({});
      set_resume({}, {});
    }
  } reset;
  std::filesystem::path snap_base;
  if (o.snapshots)
    snap_base = rq.snapshot_base ? rq.snapshot_base()
                                 : rq.out.parent_path() / (rq.out.stem().string() + "_particles");
  set_snapshot_base(snap_base);
  set_snapshot_provenance(rq.provenance(o.seed));
  if (!rq.resume.empty() && rq.resume_key) set_resume(rq.resume, rq.resume_key(o.seed));
  const Result r = run(c, o.seed);
  core::H5Writer w(rq.out);
  w.provenance(rq.provenance(o.seed));
  write(w, c, r);
  w.commit();
  if constexpr (requires { r.status_name(); })
    o.status = r.status_name();
  else
    o.status = to_string(r.status);
  o.message = r.status_message;
  summary(o.summary, c, r);
  for (const auto& m : c.material.warnings) o.summary["warnings"].push_back(m);
  return o;
}

Scene repose_scene() {
  Scene s;
  s.name = "repose";
  s.description = "angle-of-repose test (heap on a disk from a funnel or a lifted cylinder)";
  s.validate = [](core::Section& r) { parse_repose_config(r); };
  s.run = [](core::Section& root, const SceneRequest& rq) {
    return run_scene<ReposeConfig, ReposeResult>(
        root, rq, parse_repose_config,
        [](const ReposeConfig& c, std::uint64_t seed) { return run_repose_test(c, seed); },
        write_repose_result,
        [](nlohmann::json& j, const ReposeConfig&, const ReposeResult& r) {
          j["angle_deg"] = nan_safe(r.angle_deg);
          j["spread_deg"] = nan_safe(r.spread_deg);
          j["residual_m"] = nan_safe(r.residual_m);
          j["cone_angle_deg"] = nan_safe(r.cone_angle_deg);
          j["heap_radius_m"] = r.heap_radius_m;
          j["heap_height_m"] = r.heap_height_m;
          j["mass_on_base_kg"] = r.mass_on_base_kg;
          j["sector_angles_deg"] = nlohmann::json::array();
          for (double a : r.sector_angles_deg) j["sector_angles_deg"].push_back(nan_safe(a));
          j["particles_on_base"] = r.particles_on_base;
          j["wall_time_s"] = r.wall_time_s;
          j["simulated_time_s"] = r.simulated_time_s;
        });
  };
  return s;
}

Scene trajectory_scene() {
  Scene s;
  s.name = "trajectory";
  s.description = "chute trajectory test (stream from the rotating chute, landing band)";
  s.validate = [](core::Section& r) { parse_trajectory_config(r); };
  s.run = [](core::Section& root, const SceneRequest& rq) {
    return run_scene<TrajectoryConfig, TrajectoryResult>(
        root, rq, parse_trajectory_config, run_trajectory_test, write_trajectory_result,
        [](nlohmann::json& j, const TrajectoryConfig&, const TrajectoryResult& r) {
          j["landing_r_lower_m"] = nan_safe(r.landing.r_lower);
          j["landing_r_centroid_m"] = nan_safe(r.landing.r_centroid);
          j["landing_r_upper_m"] = nan_safe(r.landing.r_upper);
          j["model_centroid_m"] = r.model_centroid_m;
          j["captured"] = r.landing.count;
          j["wall_time_s"] = r.wall_time_s;
        });
  };
  return s;
}

Scene charging_scene() {
  Scene s;
  s.name = "charging";
  s.description = "burden charging of the furnace top circle by circle (stock lines per circle)";
  s.validate = [](core::Section& r) { parse_charging_config(r); };
  s.run = [](core::Section& root, const SceneRequest& rq) {
    return run_scene<ChargingConfig, ChargingResult>(
        root, rq, parse_charging_config, run_charging, write_charging_result,
        [](nlohmann::json& j, const ChargingConfig& c, const ChargingResult& r) {
          j["case_name"] = c.case_name;
          j["circles_done"] = r.circles.size();
          j["circles_requested"] = c.circles;
          if (r.stop)
            j["stop"] = {{"reason", "heap_at_chute"},
                         {"circle", r.stop->circle},
                         {"during_circle", r.stop->during_circle},
                         {"heap_top_mm", 1e3 * r.stop->heap_top_m},
                         {"heap_r_mm", 1e3 * r.stop->heap_r_m},
                         {"release_z_mm", {1e3 * r.stop->region_z_lo_m, 1e3 * r.stop->region_z_hi_m}},
                         {"chute_tip_z_mm", 1e3 * r.stop->tip_z_m},
                         {"message", r.stop->message}};
          j["circles"] = nlohmann::json::array();
          for (const auto& ci : r.circles)
            j["circles"].push_back({{"phi_in_deg", nan_safe(ci.flanks.phi_in_deg)},
                                    {"phi_out_deg", nan_safe(ci.flanks.phi_out_deg)},
                                    {"packing_height_m", ci.flanks.packing_height_m},
                                    {"wall_time_s", ci.wall_time_s}});
          j["bulk_density_kg_per_m3"] = r.bulk_density_kg_per_m3;
          j["wall_time_s"] = r.wall_time_s;
        });
  };
  return s;
}

}  // namespace

const std::vector<Scene>& scene_registry() {
  static const std::vector<Scene> s = {repose_scene(), trajectory_scene(), charging_scene()};
  return s;
}

std::vector<std::string> scene_names() {
  std::vector<std::string> out;
  for (const auto& s : scene_registry()) out.push_back(s.name);
  return out;
}

const Scene* find_scene(const std::string& name) {
  for (const auto& s : scene_registry())
    if (s.name == name) return &s;
  return nullptr;
}

}  // namespace stockline::dem::scenes
