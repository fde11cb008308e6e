// Hard cases that must stay stable: no NaN, bounded energy, small overlaps.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_util.hpp"
#include "stockline/dem/simulation.hpp"

using namespace stockline::dem;
using stockline::dem::test::add_box_walls;
using stockline::dem::test::hertz_max_overlap;
using stockline::dem::test::sphere_mass;

namespace {

// At rest: kinetic energy per unit mass below 1e-5 J/kg (rms speed ~4.5 mm/s). Measured at the end of
// the settling times below: below 1e-5 (G = 1 GPa, 0.36 s; 0.3 s gave 4.9e-7 before the force kernel
// changed its summation order and 1.08e-5 after, one late settling event) and 2.8e-6 J/kg (step at 0.9 of
// the bound, 0.6 s). Free spin about the vertical is left out (rest_ke_per_mass).
constexpr double kKeRest = 1e-5;

struct Box5 {
  MaterialId mat;
};

// Mechanical energy bookkeeping of a run that starts at rest without overlaps: the contacts only
// dissipate, so kinetic + potential energy can never rise above its initial value (the elastic energy
// stored in the contacts is >= 0). `gain` is the largest rise seen, relative to the initial value.
struct EnergyWatch {
  double e0 = 0.0;
  double gain = 0.0;
  void sample(const Simulation& s) {
    const double e = s.kinetic_energy() + s.potential_energy();
    gain = std::max(gain, (e - e0) / std::abs(e0));
  }
};

// Particles dropped into a box of planes; returns the simulation after `settle_s`. With `watch`, the
// mechanical energy is sampled every 0.5 ms of simulated time.
Simulation settle_box(double g_mod, std::size_t count, const SizeDistribution& sizes, double settle_s,
                      double dt_fraction = 0.2, double dt_s = 0.0, double half_width = 0.01,
                      double height_factor = 8.0, EnergyWatch* watch = nullptr, double mu_s = 0.57) {
  SimulationSettings s;
  s.dt_fraction = dt_fraction;
  s.dt_s = dt_s;
  s.seed = 3;
  Simulation sim(s);
  const MaterialId a = sim.add_material({"m", g_mod, 0.22, 1000});
  sim.set_interaction(a, a, {0.18, mu_s, 0.35, 0.32});
  const double L = half_width;
  add_box_walls(sim, L, a);
  const std::size_t got =
      sim.fill_region(BoxRegion{{-L, -L, 0}, {L, L, height_factor * L}}, sizes, a, count, 17);
  EXPECT_EQ(got, count);
  if (watch) watch->e0 = sim.kinetic_energy() + sim.potential_energy();
  const RunSummary r = watch ? sim.run(settle_s, 5e-4,
                                       [&](const Simulation& q) {
                                         watch->sample(q);
                                         return true;
                                       })
                             : sim.run(settle_s);
  EXPECT_TRUE(r.ok()) << r.message;
  return sim;
}

double max_speed(const Simulation& sim) {
  double v = 0;
  for (const auto& x : sim.particles().v) v = std::max(v, norm(x));
  return v;
}

// Kinetic energy per unit mass without the spin about the vertical axis. The contact model resists no
// twisting (physics.md; as LIGGGHTS' epsd): a particle that ends up resting on the floor alone, spinning
// about the floor normal, keeps that spin for ever (no contact-point velocity, so no friction). Seen here:
// one of 150 particles at 122 rad/s about z, 1.7e-5 J/kg for the pile, constant in time. That is the model,
// not creep; rest is judged on everything else.
double rest_ke_per_mass(const Simulation& sim) {
  const auto& p = sim.particles();
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& w = p.w[i];
    e += 0.5 * p.mass[i] * norm2(p.v[i]) +
         0.2 * p.mass[i] * p.radius[i] * p.radius[i] * (w.x * w.x + w.y * w.y);
  }
  return e / p.total_mass();
}

bool all_finite(const Simulation& sim) {
  for (std::size_t i = 0; i < sim.particles().size(); ++i) {
    const Vec3 &x = sim.particles().x[i], &v = sim.particles().v[i];
    if (!std::isfinite(x.x + x.y + x.z + v.x + v.y + v.z)) return false;
  }
  return true;
}

}  // namespace

// Real coke stiffness (G = 1 GPa) with the automatic step: a pile settles without NaN, overlap < 1 %, its
// mechanical energy never rises above the initial value, and it comes to rest.
TEST(DemStability, StiffCokeAutomaticStep) {
  EnergyWatch ew;
  Simulation sim = settle_box(1e9, 150, SizeDistribution::coke_table2(), 0.36, 0.2, 0.0, 0.008, 8.0, &ew);
  EXPECT_TRUE(all_finite(sim));
  EXPECT_LT(sim.max_overlap_ratio(), 0.01);
  EXPECT_LT(ew.gain, 1e-9);
  EXPECT_LT(rest_ke_per_mass(sim), kKeRest);
}

// A step at 0.9 of the stable bound stays stable.
TEST(DemStability, StepAtNinetyPercentOfBound) {
  const auto ts = compute_time_step({{"m", 5e6, 0.22, 1000}}, {0}, 0.6e-3, 3.0, 0.2, 0.0, false);
  EnergyWatch ew;
  Simulation sim =
      settle_box(5e6, 400, SizeDistribution::coke_table2(), 0.6, 0.2, 0.9 * ts.bound_s, 0.01, 8.0, &ew);
  EXPECT_TRUE(all_finite(sim));
  EXPECT_LT(sim.max_overlap_ratio(), 0.02);  // soft coke (G = 5 MPa) under its own weight: 1.6 % static
  EXPECT_LT(ew.gain, 1e-9);
  EXPECT_LT(rest_ke_per_mass(sim), kKeRest);
}

// High sliding friction (mu_s = 1): the pile settles and stays at rest, with the health checks on. Before
// the tangential spring stored only its elastic part, the capped elastic + viscous force was written back
// into the spring at every slip; at mu_s = 1 that stored energy came back when contacts stuck again and
// this pile failed the energy-growth check at 0.11 s (and kept popping at 1e-4..1e-2 J/kg without it).
TEST(DemStability, HighFrictionPackingComesToRest) {
  EnergyWatch ew;
  Simulation sim = settle_box(5e6, 400, SizeDistribution::coke_table2(), 0.6, 0.3, 0.0, 0.01, 8.0, &ew, 1.0);
  EXPECT_TRUE(all_finite(sim));
  EXPECT_LT(ew.gain, 1e-9);
  EXPECT_LT(rest_ke_per_mass(sim), kKeRest);
}

// Size ratio 10: small and large spheres settle together (real coke stiffness, a low drop: a 3 mm sphere
// falling fast onto a 0.3 mm one squeezes it by more than its radius at lower stiffness).
TEST(DemStability, SizeRatioTen) {
  SizeDistribution d;
  d.radii_m = {0.3e-3, 3e-3};
  d.mass_fractions = {0.5, 0.5};
  EnergyWatch ew;
  Simulation sim = settle_box(1e9, 300, d, 0.15, 0.2, 0.0, 0.012, 4.0, &ew);
  EXPECT_TRUE(all_finite(sim));
  EXPECT_LT(sim.max_overlap_ratio(), 0.01);
  EXPECT_LT(ew.gain, 1e-9);
  // Not asserted: rest. The 0.3 mm spheres at 1 GPa force a very small step, and the pile still moves
  // at 0.4 s (3.7e-3 J/kg after 100 s of test time), so the test stops at 0.15 s with the energy bound.
}

// Impact at 10 m/s (G = 1 GPa): finite, and the peak overlap is the Hertz analytic one (~3 % of r here).
TEST(DemStability, TenMetresPerSecondImpact) {
  const double r = 1e-3, g = 1e9, v = 10.0;
  SimulationSettings s;
  s.gravity = {0, 0, 0};
  s.v_max_m_per_s = v;
  Simulation sim(s);
  const MaterialId a = sim.add_material({"m", g, 0.22, 1000});
  sim.set_interaction(a, a, {0.5, 0.57, 0.35, 0.32});
  sim.add_particle({{0, 0, r * 1.001}, {0, 0, -0.5 * v}, {}, r, a});
  sim.add_particle({{0, 0, -r * 1.001}, {0, 0, 0.5 * v}, {}, r, a});
  double peak = 0;
  auto top = [&] { return sim.particles().index_of(0); };  // indices change when the store is re-sorted
  auto bottom = [&] { return sim.particles().index_of(1); };
  for (int k = 0; k < 4000; ++k) {
    ASSERT_TRUE(sim.step()) << sim.summary().message;
    peak = std::max(peak, 2 * r - (sim.particles().x[top()].z - sim.particles().x[bottom()].z));
  }
  EXPECT_TRUE(all_finite(sim));
  const double y = PairTable::combine({"m", g, 0.22, 1000}, {"m", g, 0.22, 1000}, {}).y_star;
  const double elastic_peak = hertz_max_overlap(0.5 * sphere_mass(r, 1000), 0.5 * r, y, v);
  EXPECT_LT(peak, elastic_peak);  // damping only lowers it
  EXPECT_GT(peak, 0.7 * elastic_peak);
  EXPECT_LT(peak / r, 0.05);
  EXPECT_GT(sim.particles().v[top()].z, 0.0);  // rebounded
}

// Coincident centres: the pair separates along a fixed direction, nothing becomes NaN.
TEST(DemStability, CoincidentCentres) {
  SimulationSettings s;
  s.gravity = {0, 0, 0};
  s.health.max_overlap_ratio = 3.0;  // start at 200 % overlap on purpose
  Simulation sim(s);
  const MaterialId a = sim.add_material({"m", 5e6, 0.22, 1000});
  sim.add_particle({{0, 0, 0}, {}, {}, 1e-3, a});
  sim.add_particle({{0, 0, 0}, {}, {}, 1e-3, a});
  const RunSummary r = sim.run(0.01);
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(all_finite(sim));
  EXPECT_GT(norm(sim.particles().x[0] - sim.particles().x[1]), 2e-3);
  EXPECT_LT(max_speed(sim), 100.0);
}

// A particle whose position became non-finite (a blow-up between health checks, no domain set) fails the
// run with its id at the next rebuild, instead of sizing the cell grid from a NaN bounding box; whether it
// comes first in the arrays (the box starts from it) or later (a min/max passes a NaN over).
TEST(DemStability, NonFinitePositionFailsTheRunWithTheParticle) {
  for (const bool first : {true, false}) {
    SimulationSettings s;
    s.gravity = {0, 0, 0};
    s.health.every_steps = 0;  // the health check would name it too; here the rebuild must
    Simulation sim(s);
    const MaterialId a = sim.add_material({"m", 5e6, 0.22, 1000});
    for (int k = 0; k < 3; ++k) sim.add_particle({{0.01 * k, 0, 0}, {}, {}, 1e-3, a});
    ASSERT_TRUE(sim.step());
    ParticleStore& p = sim.particles_mutable();
    const std::size_t k = first ? 0 : p.size() - 1;
    const ParticleId bad = p.id[k];
    p.x[k] = {std::nan(""), 0.0, 0.0};
    p.v[first ? 1 : 0] = {0.0, 0.0, 5.0};  // moves past half the skin within a few steps: a rebuild
    const RunSummary r = sim.run(sim.time() + 0.01);
    EXPECT_EQ(r.status, RunStatus::kDiverged) << (first ? "first: " : "last: ") << r.message;
    EXPECT_NE(r.message.find("particle id " + std::to_string(bad) + " has a non-finite position"),
              std::string::npos)
        << r.message;
  }
}

// An overlap failure names its contact: a fast particle into a plane (the largest overlap) beside a pair
// moving apart gives the particle's id, radius and position and the wall's name; a pair
// that collides gives both particles.
TEST(DemStability, OverlapFailureNamesTheContact) {
  auto fail = [](bool wall) {
    SimulationSettings s;
    s.gravity = {0, 0, 0};
    s.health.every_steps = 1;
    s.health.max_overlap_ratio = 0.02;
    Simulation sim(s);
    const MaterialId a = sim.add_material({"m", 5e6, 0.22, 1000});
    sim.add_particle({{0.02, 0, 1.1e-3}, {0, 0, wall ? 0.1 : -1.0}, {}, 1e-3, a});
    sim.add_particle({{0.02, 0, -1.1e-3}, {0, 0, wall ? -0.1 : 1.0}, {}, 1e-3, a});
    if (wall) {
      sim.add_wall({PlaneWall{{0, 0, -0.01}, {0, 0, 1}}, Motion::fixed(), a, "test floor"});
      sim.add_particle({{0, 0, -0.01 + 2.05e-3}, {0, 0, -2.0}, {}, 2e-3, a});
    }
    const RunSummary r = sim.run(0.01);
    EXPECT_EQ(r.status, RunStatus::kDiverged) << r.message;
    return r.message;
  };
  const std::string w = fail(true), p = fail(false);
  EXPECT_NE(w.find("particle id 2 (r = 2 mm at (0, 0, "), std::string::npos) << w;
  EXPECT_NE(w.find("and wall 'test floor'"), std::string::npos) << w;
  EXPECT_NE(p.find("between particle id "), std::string::npos) << p;
  EXPECT_NE(p.find("(r = 1 mm at (20, 0, "), std::string::npos) << p;
  EXPECT_EQ(p.find("wall"), std::string::npos) << p;
  EXPECT_EQ(p.find("frozen"), std::string::npos) << p;  // no active set: nothing said about it
}

// A sphere resting on a mesh at a shared edge or vertex feels the same force as on a plane (one contact,
// no double counting); rolling across a tessellated flat mesh shows no bumps.
TEST(DemStability, MeshEdgesAndVertices) {
  const double r = 1e-3;
  auto grid_mesh = [] {
    auto m = std::make_shared<TriangleMesh>();
    const double h = 2e-3;
    for (int i = -5; i < 5; ++i)
      for (int j = -5; j < 5; ++j) {
        const Vec3 a{i * h, j * h, 0}, b{(i + 1) * h, j * h, 0}, c{(i + 1) * h, (j + 1) * h, 0},
            d{i * h, (j + 1) * h, 0};
        m->add_triangle(a, b, c);
        m->add_triangle(a, c, d);
      }
    return std::shared_ptr<const TriangleMesh>(m);
  };
  for (Vec3 at : {Vec3{0.3e-3, 0.7e-3, 0}, Vec3{1e-3, 1e-3, 0} /* diagonal edge */,
                  Vec3{0, 0.5e-3, 0} /* edge */, Vec3{0, 0, 0} /* vertex shared by 6 triangles */}) {
    SimulationSettings s;
    s.model = ContactModel::kHertzMindlin;
    Simulation sim(s);
    const MaterialId a = sim.add_material({"m", 5e6, 0.22, 1000});
    sim.add_wall({grid_mesh(), Motion::fixed(), a, "mesh"});
    sim.add_particle({{at.x, at.y, r}, {}, {}, r, a});
    sim.run(0.05);
    const double weight = sim.particles().mass[0] * 9.81;
    EXPECT_EQ(sim.wall_contact_count(), 1u) << at.x << " " << at.y;
    // At rest: the wall force balances gravity (double counting would push it up).
    EXPECT_LT(std::abs(sim.particles().v[0].z), 1e-4);
    const double overlap = r - sim.particles().x[0].z;
    const double y = PairTable::combine({"m", 5e6, 0.22, 1000}, {"m", 5e6, 0.22, 1000}, {}).y_star;
    const double f = 4.0 / 3.0 * y * std::sqrt(r) * std::pow(overlap, 1.5);
    EXPECT_NEAR(f / weight, 1.0, 0.01) << at.x << " " << at.y;
  }
  // Rolling across edges and vertices.
  SimulationSettings s;
  s.model = ContactModel::kHertzMindlin;
  Simulation sim(s);
  const MaterialId a = sim.add_material({"m", 5e6, 0.22, 1000});
  sim.add_wall({grid_mesh(), Motion::fixed(), a, "mesh"});
  sim.add_particle({{-6e-3, -3e-3, r}, {}, {}, r, a});
  sim.run(0.03);
  sim.particles_mutable().v[0] = {0.2, 0.1, 0};
  double zmin = 1, zmax = 0;
  for (int k = 0; k < 20000 && sim.particles().x[0].x < 6e-3; ++k) {
    sim.step();
    zmin = std::min(zmin, sim.particles().x[0].z);
    zmax = std::max(zmax, sim.particles().x[0].z);
  }
  EXPECT_GT(sim.particles().x[0].x, 5e-3);
  EXPECT_LT(zmax - zmin, 0.01 * r) << "bumps at mesh edges";
  // A convex ridge (roof of two faces) and a vertex of a pyramid: one contact, normal along the centre line.
  auto roof = std::make_shared<TriangleMesh>();
  roof->add_triangle({-5e-3, -5e-3, 0}, {5e-3, -5e-3, 0}, {5e-3, 0, 1e-3});
  roof->add_triangle({-5e-3, -5e-3, 0}, {5e-3, 0, 1e-3}, {-5e-3, 0, 1e-3});
  roof->add_triangle({-5e-3, 0, 1e-3}, {5e-3, 0, 1e-3}, {5e-3, 5e-3, 0});
  roof->add_triangle({-5e-3, 0, 1e-3}, {5e-3, 5e-3, 0}, {-5e-3, 5e-3, 0});
  Simulation rs(s);
  const MaterialId b = rs.add_material({"m", 5e6, 0.22, 1000});
  rs.settings();
  rs.add_wall({std::shared_ptr<const TriangleMesh>(roof), Motion::fixed(), b, "roof"});
  rs.add_particle({{0, 0, 1e-3 + 0.99 * r}, {}, {}, r, b});
  rs.step();
  EXPECT_EQ(rs.wall_contact_count(), 1u);
  EXPECT_NEAR(rs.particles().f[0].y, 0.0, 1e-12);
  EXPECT_GT(rs.particles().f[0].z, 0.0);
}

// Rolling with EPSD and f = 0 (no damping once mobilised): no growing oscillation, the sphere comes to rest.
TEST(DemStability, RollingOscillationWithFZero) {
  const double r = 1e-3;
  SimulationSettings s;
  s.law.rolling_f = 0.0;
  Simulation sim(s);
  const MaterialId a = sim.add_material({"m", 5e6, 0.22, 1000});
  sim.set_interaction(a, a, {0.18, 0.57, 0.35, 0.32});
  sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), a, "floor"});
  sim.add_particle({{0, 0, r}, {}, {0, 30, 0}, r, a});
  double ke_max_late = 0;
  const double ke0 = sim.kinetic_energy();
  const RunSummary res = sim.run(0.5, 0.01, [&](const Simulation& q) {
    if (q.time() > 0.25) ke_max_late = std::max(ke_max_late, q.kinetic_energy());
    return true;
  });
  EXPECT_TRUE(res.ok()) << res.message;
  EXPECT_TRUE(all_finite(sim));
  EXPECT_LT(ke_max_late, 1e-3 * ke0);
}

// Settled particles in a box stay at rest (no creep, no explosion). The 5000-particle, 1 s version is in
// test_slow.cpp (label slow).
TEST(DemStability, SettledBoxStaysAtRestSmall) {
  Simulation sim = settle_box(5e6, 300, SizeDistribution::coke_table2(), 0.6);
  std::vector<Vec3> x0(sim.particles().size());
  for (std::size_t i = 0; i < x0.size(); ++i) x0[sim.particles().id[i]] = sim.particles().x[i];
  const RunSummary r = sim.run(sim.time() + 0.2);
  ASSERT_TRUE(r.ok()) << r.message;
  double drift = 0;
  for (std::size_t i = 0; i < x0.size(); ++i)
    drift =
        std::max(drift, norm(sim.particles().x[i] - x0[sim.particles().id[i]]) / sim.particles().radius[i]);
  EXPECT_LT(drift, 0.01);
  EXPECT_LT(max_speed(sim), 5e-3);
  EXPECT_LT(sim.max_overlap_ratio(), 0.02);  // soft coke (G = 5 MPa) under its own weight: ~1-1.5 %
}
