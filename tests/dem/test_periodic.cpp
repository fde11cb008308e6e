// Angular periodicity (SimulationSettings::periodic_sector_rad): particles crossing a side re-enter through
// the other one, and contacts across the sides act through rotated images.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <random>

#include "stockline/core/errors.hpp"
#include "stockline/core/units.hpp"
#include "stockline/dem/simulation.hpp"

using namespace stockline::dem;

namespace {

using stockline::core::kRadPerDeg;

Vec3 rotz(const Vec3& v, double a) {
  return {std::cos(a) * v.x - std::sin(a) * v.y, std::sin(a) * v.x + std::cos(a) * v.y, v.z};
}

// A train of 2 x 4 spheres in an annular track (frictional floor, smooth cylinders at r = 96 and 104 mm, a 30
// deg sector), squeezed between the cylinders and each other (0.02-0.04 mm overlaps) and running along the
// track across side 1 at ~0.4 m/s with spin, so that pair springs, wall springs and rolling resistance all
// carry history while particles wrap and while pairs straddle the side.
Simulation raft(bool periodic) {
  SimulationSettings s;
  s.seed = 3;
  if (periodic) s.periodic_sector_rad = 30 * kRadPerDeg;
  Simulation sim(s);
  const MaterialId m = sim.add_material({"coke", 5e6, 0.22, 1000});
  sim.set_interaction(m, m, {0.3, 0.5, 0.3, 0.3});
  sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), m, "floor"});
  const MaterialId smooth = sim.add_material({"smooth", 5e6, 0.22, 1000});
  sim.set_interaction(m, smooth, {0.3, 0.0, 0.0, 0.0});
  sim.set_interaction(smooth, smooth, {0.3, 0.0, 0.0, 0.0});
  sim.add_wall(
      {FrustumWall{{0, 0, -0.01}, {0, 0, 1}, 0.05, 0.096, 0.096, false}, Motion::fixed(), smooth, "inner"});
  sim.add_wall(
      {FrustumWall{{0, 0, -0.01}, {0, 0, 1}, 0.05, 0.104, 0.104, true}, Motion::fixed(), smooth, "outer"});
  const double r = 2.02e-3;
  for (int u = 0; u < 2; ++u)
    for (int w = 0; w < 4; ++w) {
      const double rr = 0.098 + 0.004 * u, a = 24 * kRadPerDeg + w * 4.05e-3 / rr;
      ParticleInit p;
      p.radius = r;
      p.x = {rr * std::cos(a), rr * std::sin(a), r * 0.999};
      const Vec3 tangent{-std::sin(a), std::cos(a), 0.0};
      p.v = tangent * (1.0 - 0.05 * w);  // the files run into each other
      p.w = {0.0, 0.0, 20.0 * (u - 0.5)};
      sim.add_particle(p);
    }
  return sim;
}

}  // namespace

// The same raft in free space and in the periodic sector: once rotated back by the number of wraps, every
// particle is where the free-space one is. This fails if the images, the rotated forces or any rotated
// history (pair springs, wall springs) are wrong.
TEST(DemPeriodic, CrossingASideMatchesFreeSpace) {
  Simulation free = raft(false), per = raft(true);
  std::size_t contacts = 0;  // summed over 1 ms samples
  for (int k = 1; k <= 60; ++k) {
    ASSERT_TRUE(free.run(0.001 * k).ok());
    const RunSummary rs = per.run(0.001 * k);
    ASSERT_TRUE(rs.ok()) << to_string(rs.status) << ": " << rs.message;
    contacts += per.contact_count();
  }
  const auto& pf = free.particles();
  const auto& pp = per.particles();
  ASSERT_EQ(pf.size(), pp.size());
  int wrapped = 0;
  double err_x = 0.0, err_v = 0.0;
  for (std::size_t i = 0; i < pf.size(); ++i) {
    const std::int64_t k = pp.index_of(pf.id[i]);
    ASSERT_GE(k, 0);
    const Vec3 xp = pp.x[k];
    // Undo the wraps: the free-space particle is beyond side 1 (angle >= 30 deg) after crossing.
    double best = 1e9;
    Vec3 xb, vb;
    for (int n = 0; n <= 2; ++n) {
      const Vec3 xr = rotz(xp, n * 30 * kRadPerDeg);
      if (norm(xr - pf.x[i]) < best) {
        best = norm(xr - pf.x[i]);
        xb = xr;
        vb = rotz(pp.v[k], n * 30 * kRadPerDeg);
        if (n > 0) ++wrapped;
      }
    }
    err_x = std::max(err_x, norm(xb - pf.x[i]));
    err_v = std::max(err_v, norm(vb - pf.v[i]));
  }
  EXPECT_GE(wrapped, 8) << "the train must cross the side for this test to mean anything";
  std::printf("wrapped %d contacts %zu err_x %.3g m err_v %.3g m/s\n", wrapped, contacts, err_x, err_v);
  EXPECT_LT(err_x, 1e-9);  // m (radius 2 mm)
  EXPECT_LT(err_v, 1e-7);  // m/s (speed 0.4 m/s)
  EXPECT_GE(contacts, 20u) << "the raft's particles must touch each other while crossing";
}

// Angular momentum about the axis is conserved by the periodic system: a dissipative, frictional gas
// between a frictionless inner and outer cylinder and frictionless floor and lid, with many wraps and
// collisions across the sides. Also a checkpoint in the middle restarts bitwise.
TEST(DemPeriodic, ConservesAxialAngularMomentumAndRestartsBitwise) {
  auto build = [] {
    SimulationSettings s;
    s.gravity = {0, 0, 0};
    s.seed = 11;
    s.health.check_energy = false;
    s.periodic_sector_rad = 40 * kRadPerDeg;
    Simulation sim(s);
    const MaterialId m = sim.add_material({"grain", 5e6, 0.22, 1000});
    const MaterialId w = sim.add_material({"smooth", 5e6, 0.22, 1000});
    sim.set_interaction(m, m, {0.5, 0.5, 0.3, 0.3});
    sim.set_interaction(m, w, {0.9, 0.0, 0.0, 0.0});
    sim.set_interaction(w, w, {0.9, 0.0, 0.0, 0.0});
    sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), w, "floor"});
    sim.add_wall({PlaneWall{{0, 0, 0.014}, {0, 0, -1}}, Motion::fixed(), w, "lid"});
    sim.add_wall(
        {FrustumWall{{0, 0, -0.01}, {0, 0, 1}, 0.04, 0.03, 0.03, false}, Motion::fixed(), w, "inner"});
    sim.add_wall(
        {FrustumWall{{0, 0, -0.01}, {0, 0, 1}, 0.04, 0.06, 0.06, true}, Motion::fixed(), w, "outer"});
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    int placed = 0;
    std::vector<Vec3> xs;
    while (placed < 40) {
      const double r = 0.033 + 0.024 * U(rng), a = (1.0 + 38.0 * U(rng)) * kRadPerDeg,
                   z = 0.0025 + 0.009 * U(rng);
      const Vec3 x{r * std::cos(a), r * std::sin(a), z};
      bool ok = true;
      for (const auto& y : xs) ok = ok && norm(x - y) > 4.2e-3;
      if (!ok) continue;
      xs.push_back(x);
      ParticleInit p;
      p.x = x;
      p.radius = 2e-3;
      p.v = {U(rng) - 0.5, U(rng) - 0.5, 0.2 * (U(rng) - 0.5)};
      sim.add_particle(p);
      ++placed;
    }
    return sim;
  };
  auto lz = [](const Simulation& sim) {
    const auto& p = sim.particles();
    double l = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      l += p.mass[i] * (p.x[i].x * p.v[i].y - p.x[i].y * p.v[i].x);
      l += 0.4 * p.mass[i] * p.radius[i] * p.radius[i] * p.w[i].z;
    }
    return l;
  };
  auto scale = [](const Simulation& sim) {
    const auto& p = sim.particles();
    double s = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) s += p.mass[i] * std::hypot(p.x[i].x, p.x[i].y) * norm(p.v[i]);
    return s;
  };
  Simulation a = build();
  a.initialise();
  const double l0 = lz(a), s0 = scale(a);
  ASSERT_TRUE(a.run(0.02).ok());
  const auto file = std::filesystem::temp_directory_path() / "stockline_periodic_ckpt.h5";
  a.write_checkpoint(file);
  ASSERT_TRUE(a.run(0.04).ok());
  EXPECT_NEAR(lz(a), l0, 1e-9 * s0);
  // Every particle is inside the sector (the gas moved ~20 mm, the sector is ~31 mm wide at mid-radius).
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    const Vec3 x = a.particles().x[i];
    const double th = std::atan2(x.y, x.x);
    EXPECT_GE(th, 0.0);
    EXPECT_LT(th, 40 * kRadPerDeg);
  }
  // Restart from the checkpoint: bitwise the same.
  Simulation b = build();
  b.read_checkpoint(file);
  ASSERT_TRUE(b.run(0.04).ok());
  ASSERT_EQ(a.particles().size(), b.particles().size());
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    EXPECT_EQ(a.particles().x[i].x, b.particles().x[i].x);
    EXPECT_EQ(a.particles().x[i].y, b.particles().x[i].y);
    EXPECT_EQ(a.particles().w[i].z, b.particles().w[i].z);
  }
  std::filesystem::remove(file);
}

TEST(DemPeriodic, RefusesBadAnglesAndTooNarrowSectors) {
  for (double deg : {0.0, -10.0, 181.0}) {
    SimulationSettings s;
    s.periodic_sector_rad = deg * kRadPerDeg;
    Simulation sim(s);
    sim.add_material({"grain", 5e6, 0.22, 1000});
    sim.add_particle({{0.1, 0.01, 0.0}, {}, {}, 2e-3, 0, false});
    EXPECT_THROW(sim.initialise(), stockline::core::InputError) << deg;
  }
  // A particle 5 mm from the axis of a 30 deg sector is within the cut-off of both sides.
  SimulationSettings s;
  s.gravity = {0, 0, 0};
  s.periodic_sector_rad = 30 * kRadPerDeg;
  Simulation sim(s);
  sim.add_material({"grain", 5e6, 0.22, 1000});
  sim.add_particle({{0.1, 0.02, 0.0}, {}, {}, 2e-3, 0, false});
  sim.add_particle(
      {{0.005 * std::cos(15 * kRadPerDeg), 0.005 * std::sin(15 * kRadPerDeg), 0.0}, {}, {}, 2e-3, 0, false});
  const RunSummary r = sim.run(0.001);
  EXPECT_EQ(r.status, RunStatus::kDiverged);
  EXPECT_NE(r.message.find("both sides"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("inner wall"), std::string::npos) << r.message;
}

// The radius the divergence message advises is the one that suffices: at radius r the point farthest from
// both sides of a sector of alpha is on the bisector, r sin(alpha/2) from each, so the bound is
// cut / sin(alpha/2) (19.3 mm for a 5 mm cut-off in 30 deg, where cut / sin(alpha) would be 10 mm). A
// particle on the bisector inside it fails with that radius, its position and the sector it would need; one
// just beyond it runs.
TEST(DemPeriodic, DivergenceAdvisesARadiusThatSuffices) {
  auto run_at = [](double r) {
    SimulationSettings s;
    s.gravity = {0, 0, 0};
    s.periodic_sector_rad = 30 * kRadPerDeg;
    Simulation sim(s);
    sim.add_material({"grain", 5e6, 0.22, 1000});
    sim.add_particle({{0.1, 0.02, 0.0}, {}, {}, 2e-3, 0, false});
    sim.add_particle(
        {{r * std::cos(15 * kRadPerDeg), r * std::sin(15 * kRadPerDeg), 0.0}, {}, {}, 2e-3, 0, false});
    return sim.run(0.001);
  };
  auto number_after = [](const std::string& text, const std::string& label) {
    const auto at = text.find(label);
    EXPECT_NE(at, std::string::npos) << label << " in " << text;
    return at == std::string::npos ? std::nan("") : std::stod(text.substr(at + label.size()));
  };
  const RunSummary r = run_at(0.015);
  ASSERT_EQ(r.status, RunStatus::kDiverged) << r.message;
  const double cut_mm = number_after(r.message, "cut-off (");
  const double keep_mm = number_after(r.message, "beyond r = ");
  EXPECT_NEAR(keep_mm, cut_mm / std::sin(15 * kRadPerDeg), 0.01 * keep_mm) << r.message;
  EXPECT_GT(keep_mm, 15.0) << r.message;  // beyond the particle that failed
  EXPECT_NEAR(number_after(r.message, "at r = "), 15.0, 0.01) << r.message;
  EXPECT_NEAR(number_after(r.message, "theta = "), 15.0, 0.01) << r.message;
  EXPECT_NEAR(number_after(r.message, "sector of at least "), 2 * std::asin(cut_mm / 15.0) / kRadPerDeg, 0.05)
      << r.message;
  const RunSummary ok = run_at(1.01e-3 * keep_mm);
  EXPECT_EQ(ok.status, RunStatus::kOk) << ok.message;
}
