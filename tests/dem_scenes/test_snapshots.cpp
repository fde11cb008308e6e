// ParaView snapshots: the files read back against the particle state they were written from (positions,
// velocities, speed, ids, circle of origin), wall meshes in their pose, a time series that leaves the run
// unchanged step for step, and the XDMF collection's references; then a charging run through the CLI, its
// snapshots checked against the result (particles and mass per circle) and its chute mesh against the chute
// geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <regex>
#include <set>
#include <sstream>

#include "../cli/run_cli.hpp"
#include "scenes/snapshots.hpp"
#include "stockline/core/store.hpp"

namespace fs = std::filesystem;
using stockline::core::H5Reader;
using namespace stockline::dem;

namespace {
const std::string kData = std::string(STOCKLINE_SOURCE_DIR) + "/tests/dem_scenes/data/";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("stockline_snapshots_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Every "FILE:/path" in the XDMF with the dimensions it claims: each must exist with that shape.
int check_xdmf_references(const fs::path& xdmf, int& time_steps) {
  std::ifstream in(xdmf);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_NE(text.find("CollectionType=\"Temporal\""), std::string::npos);
  time_steps = 0;
  for (std::size_t at = text.find("<Time Value=\""); at != std::string::npos;
       at = text.find("<Time Value=\"", at + 1))
    ++time_steps;
  const std::regex item("<DataItem Dimensions=\"([0-9 ]+)\"[^>]*>([^:<]+):([^<]+)</DataItem>");
  int checked = 0;
  std::map<std::string, std::unique_ptr<H5Reader>> open;
  for (std::sregex_iterator it(text.begin(), text.end(), item), end; it != end; ++it) {
    const std::string dims = (*it)[1], file = (*it)[2], path = (*it)[3];
    auto& r = open[file];
    if (!r) r = std::make_unique<H5Reader>(xdmf.parent_path() / file);
    EXPECT_TRUE(r->exists(path)) << file << ":" << path;
    if (!r->exists(path)) continue;
    std::vector<std::size_t> d;
    r->doubles(path, &d);
    std::ostringstream want;
    for (std::size_t k = 0; k < d.size(); ++k) want << (k ? " " : "") << d[k];
    EXPECT_EQ(dims, want.str()) << file << ":" << path;
    ++checked;
  }
  return checked;
}

// A few particles falling past a rotating triangle and onto a floor.
Simulation small_scene(WallId& plate, WallSpec& plate_spec, WallSpec& floor_spec) {
  SimulationSettings st;
  st.domain = Box{{-0.2, -0.2, -0.1}, {0.2, 0.2, 0.4}};
  st.dt_s = 2e-5;
  st.r_min_m = 0.004;
  Simulation sim(st);
  const MaterialId m = sim.add_material(Material{});
  auto tri = std::make_shared<TriangleMesh>();
  tri->add_triangle({0.05, 0, 0.1}, {0.15, 0, 0.1}, {0.1, 0.05, 0.1});
  tri->name = "plate";
  floor_spec = {PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), m, "floor"};
  plate_spec = {std::shared_ptr<const TriangleMesh>(tri), Motion::rotation({0, 0, 0}, {0, 0, 1}, 2.0), m,
                "rotating plate"};
  sim.add_wall(floor_spec);
  plate = sim.add_wall(plate_spec);
  for (int k = 0; k < 6; ++k)
    sim.add_particle({{-0.1 + 0.03 * k, 0.01 * k, 0.05 + 0.02 * k},
                      {0.1 * k, -0.05, 0.2 - 0.1 * k},
                      {},
                      0.004 + 0.001 * k,
                      m});
  sim.initialise();
  return sim;
}
}  // namespace

TEST(Snapshots, ReadBackMatchesParticleStateAndWallPose) {
  const fs::path d = scratch("state");
  WallId plate;
  WallSpec plate_spec, floor_spec;
  Simulation sim = small_scene(plate, plate_spec, floor_spec);
  scenes::RunControl rc;
  rc.snapshots = 1;
  scenes::detail::SnapshotSeries snaps(d / "s", rc);
  snaps.add_wall(0, floor_spec, 0.2);
  snaps.add_wall(plate, plate_spec, 0.2);
  snaps.begin_circle(1, 0);
  snaps.begin_circle(2, 4);  // ids 0-3 from circle 1, 4-5 from circle 2
  sim.run(0.01);
  snaps.write(sim, "after");
  ASSERT_EQ(snaps.files().size(), 1u);
  const H5Reader r(snaps.files()[0]);
  EXPECT_EQ(r.attr_string("/", "kind"), "snapshot");
  EXPECT_DOUBLE_EQ(r.attr_double("/", "time_s"), sim.time());
  const ParticleStore& p = sim.particles();
  const auto pos = r.doubles("/position"), vel = r.doubles("/velocity"), speed = r.doubles("/speed");
  const auto rad = r.doubles("/radius");
  const auto ids = r.integers("/id"), circle = r.integers("/circle");
  ASSERT_EQ(pos.size(), 3 * p.size());
  ASSERT_EQ(ids.size(), p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    EXPECT_EQ(pos[3 * k], p.x[k].x);
    EXPECT_EQ(pos[3 * k + 1], p.x[k].y);
    EXPECT_EQ(pos[3 * k + 2], p.x[k].z);
    EXPECT_EQ(vel[3 * k + 2], p.v[k].z);
    EXPECT_NEAR(speed[k],
                std::sqrt(vel[3 * k] * vel[3 * k] + vel[3 * k + 1] * vel[3 * k + 1] +
                          vel[3 * k + 2] * vel[3 * k + 2]),
                1e-15);
    EXPECT_EQ(rad[k], p.radius[k]);
    EXPECT_EQ(ids[k], static_cast<std::int64_t>(p.id[k]));
    EXPECT_EQ(circle[k], p.id[k] < 4 ? 1 : 2) << "id " << p.id[k];
  }
  // The plate has turned by omega t about z: its first vertex (0.05, 0, 0.1) is now at angle 2 t.
  const auto v = r.doubles("/walls/rotating_plate/vertices");
  const double a = 2.0 * sim.time();
  EXPECT_NEAR(v[0], 0.05 * std::cos(a), 1e-12);
  EXPECT_NEAR(v[1], 0.05 * std::sin(a), 1e-12);
  EXPECT_NEAR(v[2], 0.1, 1e-12);
  EXPECT_GT(a, 0.01);  // the check above would not see a missing rotation otherwise
  EXPECT_EQ(r.integers("/walls/floor/triangles").size(), 6u);
  int steps = 0;
  EXPECT_EQ(check_xdmf_references(d / "s.xdmf", steps),
            2 + 6 + 2 * 2);  // topology, geometry, 6 attributes, 2 meshes
  EXPECT_EQ(steps, 1);
}

TEST(Snapshots, TimeSeriesLeavesTheRunUnchanged) {
  const fs::path d = scratch("series");
  WallId plate;
  WallSpec plate_spec, floor_spec;
  Simulation a = small_scene(plate, plate_spec, floor_spec);
  Simulation b = small_scene(plate, plate_spec, floor_spec);
  int calls_a = 0, calls_b = 0;
  auto cb_a = [&](const Simulation&) { return ++calls_a < 1000; };
  auto cb_b = [&](const Simulation&) { return ++calls_b < 1000; };
  scenes::RunControl rc;
  rc.snapshot_every_steps = 100;
  scenes::detail::SnapshotSeries snaps(d / "s", rc);
  snaps.add_wall(plate, plate_spec, 0.2);
  ASSERT_TRUE(snaps.timed());
  const RunSummary ra = a.run(0.0301, 0.0013, cb_a);
  const RunSummary rb = scenes::detail::run_observed(b, 0.0301, 0.0013, cb_b, 0.0, &snaps);
  EXPECT_EQ(ra.steps, rb.steps);
  EXPECT_EQ(calls_a, calls_b);
  ASSERT_EQ(a.particles().size(), b.particles().size());
  for (std::size_t k = 0; k < a.particles().size(); ++k) {
    EXPECT_EQ(a.particles().x[k].z, b.particles().x[k].z);
    EXPECT_EQ(a.particles().v[k].x, b.particles().v[k].x);
  }
  // 0.0301 s at 2e-5 s: 1505 steps, a snapshot at steps 100, 200, ..., 1500.
  ASSERT_EQ(snaps.files().size(), 15u);
  for (std::size_t k = 0; k < snaps.files().size(); ++k) {
    const H5Reader r(snaps.files()[k]);
    EXPECT_NEAR(r.attr_double("/", "time_s"), 100 * (k + 1) * 2e-5, 1e-12);
  }
  int steps = 0;
  check_xdmf_references(d / "s.xdmf", steps);
  EXPECT_EQ(steps, 15);
}

// A quick periodic charging run with a time series: one ParaView collection with the chute mesh.
TEST(Snapshots, ChargingTimeSeriesWithChuteMesh) {
  const fs::path d = scratch("charging");
  const CliResult c = run_stockline("simulate " + kData +
                                    "tiny-charging.toml --set furnace.side=periodic --set run.snapshots=1 "
                                    "--set run.snapshot_every_s=0.1 --threads 1 -q --out " +
                                    (d / "c.h5").string());
  ASSERT_EQ(c.code, 0) << c.output;
  const H5Reader res(d / "c.h5");
  int steps = 0;
  const int refs = check_xdmf_references(d / "c_particles.xdmf", steps);
  EXPECT_GT(refs, 0);
  std::vector<fs::path> files;
  for (int k = 0; fs::exists(d / ("c_particles_" +
                                  std::string(k < 10    ? "00"
                                              : k < 100 ? "0"
                                                        : "") +
                                  std::to_string(k) + ".h5"));
       ++k)
    files.push_back(d / ("c_particles_" +
                         std::string(k < 10    ? "00"
                                     : k < 100 ? "0"
                                               : "") +
                         std::to_string(k) + ".h5"));
  ASSERT_EQ(static_cast<int>(files.size()), steps);
  const double rho_t = res.scalar("/chute/rho_t"), z_t = res.scalar("/chute/z_t");
  const double omega = 2 * std::numbers::pi * 8.0 / 60.0;  // the tiny case keeps the default 8 rpm
  // Circle k starts when circle k - 1 has settled.
  std::vector<double> t0{0.0};
  for (int k = 1; k <= 2; ++k) {
    char g[32];
    std::snprintf(g, sizeof g, "/circles/%03d/simulated_time", k);
    t0.push_back(t0.back() + res.scalar(g));
  }
  double prev_t = -1, phase0 = std::nan("");
  int circles_seen = 0, series = 0;
  for (const auto& f : files) {
    const H5Reader r(f);
    // Provenance like every result: config, seed, version, units.
    EXPECT_EQ(r.attr_string("/", "config_text"), res.attr_string("/", "config_text"));
    EXPECT_EQ(r.attr_double("/", "seed"), res.attr_double("/", "seed"));
    EXPECT_FALSE(r.attr_string("/", "stockline_version").empty());
    EXPECT_EQ(r.units("/position"), "m");
    const std::string label = r.attr_string("/", "label");
    const double t = r.attr_double("/", "time_s");
    EXPECT_GT(t, prev_t) << f;
    const auto circle = r.integers("/circle"), ids = r.integers("/id");
    const auto mass = r.doubles("/mass");
    // Ids are unique and each circle's ids come after the previous circle's.
    std::map<std::int64_t, std::pair<std::int64_t, std::int64_t>> range;
    std::map<std::int64_t, double> mass_of;
    std::map<std::int64_t, int> count_of;
    std::set<std::int64_t> unique(ids.begin(), ids.end());
    EXPECT_EQ(unique.size(), ids.size());
    for (std::size_t k = 0; k < ids.size(); ++k) {
      auto& [lo, hi] = range.try_emplace(circle[k], ids[k], ids[k]).first->second;
      lo = std::min(lo, ids[k]), hi = std::max(hi, ids[k]);
      mass_of[circle[k]] += mass[k];
      ++count_of[circle[k]];
      EXPECT_GE(circle[k], 1);
    }
    for (auto it = range.begin(); std::next(it) != range.end(); ++it)
      EXPECT_LT(it->second.second, std::next(it)->second.first);
    if (label.rfind("circle_", 0) == 0) {
      // The stage snapshot after circle k: the bed the result describes.
      const int k = std::stoi(label.substr(7));
      char g[32];
      std::snprintf(g, sizeof g, "/circles/%03d/", k);
      EXPECT_EQ(static_cast<double>(ids.size()), res.scalar(std::string(g) + "particles"));
      EXPECT_NEAR(mass_of[k], res.scalar(std::string(g) + "mass_charged"), 1e-12);
      EXPECT_GT(count_of[k], 0);
      ++circles_seen;
    } else {
      ++series;
    }
    // The chute mesh against the chute geometry: its tip (the floor's far edge, the two vertices farthest
    // along the chute) at the release radius and height, at an azimuth that advances at omega.
    const auto v = r.doubles("/walls/chute/vertices");
    ASSERT_GE(v.size(), 12u);
    std::vector<std::pair<double, std::size_t>> reach;
    for (std::size_t q = 0; q < v.size() / 3; ++q) reach.emplace_back(-v[3 * q + 2], q);  // lowest points
    std::sort(reach.begin(), reach.end(), std::greater<>());
    const std::size_t i0 = reach[0].second, i1 = reach[1].second;
    const double mx = 0.5 * (v[3 * i0] + v[3 * i1]), my = 0.5 * (v[3 * i0 + 1] + v[3 * i1 + 1]);
    const double mz = 0.5 * (v[3 * i0 + 2] + v[3 * i1 + 2]);
    EXPECT_NEAR(std::hypot(mx, my), rho_t, 1e-9) << f;
    EXPECT_NEAR(mz, z_t, 1e-9) << f;
    // The chute sweeps at omega from the start of each circle: azimuth - omega (t - t0 of the circle) is
    // the same at every snapshot.
    int k = 0;
    while (k + 1 < static_cast<int>(t0.size()) && t0[k + 1] < t - 1e-9) ++k;
    if (label.rfind("circle_", 0) == 0) k = std::stoi(label.substr(7)) - 1;
    double phase = std::atan2(my, mx) - omega * (t - t0[k]);
    phase = std::remainder(phase, 2 * std::numbers::pi);
    if (std::isnan(phase0)) phase0 = phase;
    EXPECT_NEAR(phase, phase0, 1e-6) << f << " " << label;
    prev_t = t;
    EXPECT_TRUE(r.exists("/walls/bed_floor/vertices"));
    EXPECT_TRUE(r.exists("/walls/throat_wall/vertices"));
  }
  EXPECT_EQ(circles_seen, 2);
  EXPECT_GT(series, 3);
}

// With side walls (the tiny case's 10 deg sector): each is drawn as the sector's face at its azimuth, from
// the axis out to the throat wall.
TEST(Snapshots, SideWallsAreTheSectorFaces) {
  const fs::path d = scratch("sides");
  const CliResult c = run_stockline("simulate " + kData + "tiny-charging.toml --set charge.circles=1 " +
                                    "--set run.snapshots=1 --threads 1 -q --out " + (d / "c.h5").string());
  ASSERT_EQ(c.code, 0) << c.output;
  const H5Reader res(d / "c.h5");
  const double R = res.attr_double("/", "throat_radius_m");
  const double sector = res.attr_double("/", "sector_deg") * std::numbers::pi / 180.0;
  const H5Reader r(d / "c_particles_000.h5");
  for (const auto& [name, az] :
       {std::pair<std::string, double>{"side_wall_0", 0.0}, {"side_wall_1", sector}}) {
    const auto v = r.doubles("/walls/" + name + "/vertices");
    ASSERT_EQ(v.size(), 12u) << name;
    double reach = 0;
    for (std::size_t q = 0; q < v.size() / 3; ++q) {
      const double rho = std::hypot(v[3 * q], v[3 * q + 1]);
      reach = std::max(reach, rho);
      if (rho > 1e-12) {
        EXPECT_NEAR(std::atan2(v[3 * q + 1], v[3 * q]), az, 1e-12) << name;
      }
    }
    EXPECT_NEAR(reach, R, 1e-12) << name;
  }
}
