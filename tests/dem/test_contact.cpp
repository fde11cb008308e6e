// Single-contact physics against analytic results (physics.md; Chung & Ooi, Granular Matter 2011).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <tuple>

#include "dem_test_util.hpp"
#include "stockline/dem/contact_law.hpp"
#include "stockline/dem/simulation.hpp"

using namespace stockline::dem;
using stockline::dem::test::hertz_contact_time;
using stockline::dem::test::hertz_max_overlap;
using stockline::dem::test::quiet_settings;
using stockline::dem::test::sphere_mass;

namespace {

constexpr double kR = 1e-3;
constexpr double kRho = 1000.0;

struct ImpactResult {
  double e = 0.0;            // measured restitution
  double contact_time = 0;   // s
  double max_overlap = 0;    // m
  double max_force_err = 0;  // max relative deviation of F from 4/3 Y* sqrt(R*) d^1.5 (elastic case)
};

// Two equal spheres approaching head-on at relative speed v (or one sphere onto a plane when wall).
ImpactResult impact(double g_mod, double e, double v, bool wall, ContactModel model = ContactModel::kHertz,
                    DampingMode mode = DampingMode::kExactRestitution) {
  Material m{"m", g_mod, 0.3, kRho};
  const double y = PairTable::combine(m, m, {}).y_star;
  const double mass = sphere_mass(kR, kRho);
  const double m_eff = wall ? mass : 0.5 * mass;
  const double r_eff = wall ? kR : 0.5 * kR;
  const double tc = hertz_contact_time(m_eff, r_eff, y, v);
  SimulationSettings st = quiet_settings(model, tc / 400.0);
  st.law.damping = mode;
  Simulation sim(st);
  const MaterialId a = sim.add_material(m);
  sim.set_interaction(a, a, {e, 0.0, 0.0, 0.0});
  if (wall) {
    sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), a, "floor"});
    sim.add_particle({{0, 0, kR * 1.0001}, {0, 0, -v}, {}, kR, a});
  } else {
    sim.add_particle({{0, 0, kR * 1.0001}, {0, 0, -0.5 * v}, {}, kR, a});
    sim.add_particle({{0, 0, -kR * 1.0001}, {0, 0, 0.5 * v}, {}, kR, a});
  }
  ImpactResult res;
  double t_in = -1, t_out = -1;
  for (int k = 0; k < 100000; ++k) {
    sim.step();
    const auto& p = sim.particles();
    const double gap = wall ? p.x[0].z - kR : (p.x[0].z - p.x[1].z) - 2 * kR;
    if (gap < 0) {
      if (t_in < 0) t_in = sim.time() - sim.dt();
      res.max_overlap = std::max(res.max_overlap, -gap);
      if (e == 1.0) {
        const double f_expect = 4.0 / 3.0 * y * std::sqrt(r_eff) * std::pow(-gap, 1.5);
        if (-gap > 0.05 * res.max_overlap && f_expect > 0)
          res.max_force_err = std::max(res.max_force_err, std::abs(p.f[0].z - f_expect) / f_expect);
      }
    } else if (t_in >= 0 && t_out < 0) {
      t_out = sim.time();
      // Let the spheres separate, then read the velocities.
      for (int j = 0; j < 10; ++j) sim.step();
      const double vrel = wall ? p.v[0].z : p.v[0].z - p.v[1].z;
      res.e = vrel / v;
      break;
    }
  }
  res.contact_time = t_out - t_in;
  return res;
}

}  // namespace

TEST(DemContact, HertzElasticImpactMatchesAnalytic) {
  for (bool wall : {false, true}) {
    const double g = 5e6, v = 1.0;
    const ImpactResult r = impact(g, 1.0, v, wall);
    Material m{"m", g, 0.3, kRho};
    const double y = PairTable::combine(m, m, {}).y_star;
    const double mass = sphere_mass(kR, kRho);
    const double m_eff = wall ? mass : 0.5 * mass, r_eff = wall ? kR : 0.5 * kR;
    EXPECT_NEAR(r.contact_time / hertz_contact_time(m_eff, r_eff, y, v), 1.0, 0.01) << "wall " << wall;
    EXPECT_NEAR(r.max_overlap / hertz_max_overlap(m_eff, r_eff, y, v), 1.0, 0.01) << "wall " << wall;
    EXPECT_LT(r.max_force_err, 1e-6) << "force-overlap curve off Hertz, wall " << wall;
    EXPECT_NEAR(r.e, 1.0, 1e-3);
  }
}

class Restitution : public ::testing::TestWithParam<std::tuple<double, double, double, bool>> {};

TEST_P(Restitution, RecoveredWithinTwoPercent) {
  const auto [e, g, v, wall] = GetParam();
  const ImpactResult r = impact(g, e, v, wall);
  EXPECT_NEAR(r.e / e, 1.0, 0.02) << "e " << e << " G " << g << " v " << v << " wall " << wall << " got "
                                  << r.e;
}

// The EDEM/LIGGGHTS formula (DampingMode::kFormula) does not recover e with the no-attraction clamp, but what
// it gives is the same at every stiffness and speed and equals the dimensionless solution.
TEST(DemContact, FormulaDampingIsSpeedIndependent) {
  for (double e : {0.18, 0.5}) {
    const double le = std::log(e);
    const double c = 2.0 * std::sqrt(5.0 / 6.0) * -le / std::sqrt(le * le + M_PI * M_PI);
    const double expect = realised_restitution(c, true);
    for (double g : {5e6, 1e9})
      for (double v : {0.1, 5.0}) {
        const ImpactResult r = impact(g, e, v, false, ContactModel::kHertz, DampingMode::kFormula);
        EXPECT_NEAR(r.e / expect, 1.0, 0.005) << e << " " << g << " " << v;
      }
    EXPECT_GT(expect, e);  // the clamp makes it bouncier than e
  }
}

INSTANTIATE_TEST_SUITE_P(DemContact, Restitution,
                         ::testing::Combine(::testing::Values(0.18, 0.5, 0.9), ::testing::Values(5e6, 1e9),
                                            ::testing::Values(0.1, 5.0), ::testing::Bool()));

// Chung & Ooi (2011) test 6 style: oblique impact on a plane at constant speed, several angles. In the
// gross-sliding regime (tan(theta) >= 7/2 mu (1+e)) rigid-body theory gives
//   v_t' = v_t - mu (1+e) v_n,   omega' = 5 mu (1+e) v_n / (2R).
// Below it the sphere leaves rolling (no tangential compliance): v_t' ~ 5/7 v_t within the Mindlin
// micro-slip correction; we require 0 < v_t' < v_t and omega' R <= 5/2 (v_t - v_t').
TEST(DemContact, ObliqueImpactChungOoi) {
  const double mu = 0.3, e = 0.5, speed = 3.9;
  Material m{"alumina", 380e9 / (2 * 1.23), 0.23, 4000};  // Chung & Ooi (2011) test 6: E = 380 GPa, nu = 0.23
  const double r = 2.55e-3;
  for (double theta_deg : {10.0, 20.0, 30.0, 45.0, 60.0, 75.0}) {
    const double th = theta_deg * std::numbers::pi / 180.0;
    const double vn = speed * std::cos(th), vt = speed * std::sin(th);
    const double mass = sphere_mass(r, m.density_kg_per_m3);
    const double y = PairTable::combine(m, m, {}).y_star;
    const double tc = hertz_contact_time(mass, r, y, vn);
    Simulation sim(quiet_settings(ContactModel::kHertzMindlin, tc / 300));
    const MaterialId a = sim.add_material(m);
    sim.set_interaction(a, a, {e, mu, 0.0, 0.0});
    sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), a, "plane"});
    sim.add_particle({{0, 0, r * 1.0001}, {vt, 0, -vn}, {}, r, a});
    bool touched = false;
    for (int k = 0; k < 20000; ++k) {
      sim.step();
      const bool contact = sim.particles().x[0].z < r;
      if (contact) touched = true;
      if (touched && !contact) break;
    }
    const auto& p = sim.particles();
    const double vt2 = p.v[0].x, w2 = p.w[0].y;
    if (std::tan(th) >= 3.5 * mu * (1 + e) * 1.05) {
      EXPECT_NEAR(vt2, vt - mu * (1 + e) * vn, 0.02 * vt) << theta_deg;
      EXPECT_NEAR(w2, 2.5 * mu * (1 + e) * vn / r, 0.02 * 2.5 * mu * (1 + e) * vn / r) << theta_deg;
    } else {
      EXPECT_GT(vt2, 0.0) << theta_deg;
      EXPECT_LT(vt2, vt) << theta_deg;
      EXPECT_LE(w2 * r, 2.5 * (vt - vt2) * 1.02) << theta_deg;
    }
    EXPECT_NEAR(p.v[0].z / vn, e, 0.03 * e) << theta_deg;
  }
}

// A sphere pushed along a plane slides at deceleration mu_s g until it rolls (v = 5/7 v0).
TEST(DemContact, SlidingDeceleratesAtMuG) {
  const double mu = 0.4, r = 1e-3, v0 = 0.5;
  SimulationSettings s;
  s.model = ContactModel::kHertzMindlin;
  s.health.check_energy = false;
  Simulation sim(s);
  const MaterialId a = sim.add_material({"m", 5e7, 0.3, 2500});
  sim.set_interaction(a, a, {0.3, mu, 0.0, 0.0});
  sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), a, "floor"});
  sim.add_particle({{0, 0, r}, {}, {}, r, a});
  sim.run(0.02);  // settle
  sim.particles_mutable().v[0].x = v0;
  const double t0 = sim.time();
  sim.run(t0 + 0.02);
  const double v1 = sim.particles().v[0].x;
  const double decel = (v0 - v1) / (sim.time() - t0);
  EXPECT_NEAR(decel / (mu * 9.81), 1.0, 0.02);
  sim.run(t0 + 0.2);
  EXPECT_NEAR(sim.particles().v[0].x / v0, 5.0 / 7.0, 0.01) << "rolls without slip after the sliding phase";
  EXPECT_NEAR(sim.particles().w[0].y * r, sim.particles().v[0].x, 1e-3 * v0);
}

// With EPSD a rolling sphere comes to rest; without rolling resistance it keeps rolling.
TEST(DemContact, EpsdRollingStops) {
  const double r = 1e-3;
  for (bool epsd : {true, false}) {
    SimulationSettings s;
    s.model = epsd ? ContactModel::kHertzMindlinEpsd : ContactModel::kHertzMindlin;
    s.health.check_energy = false;
    Simulation sim(s);
    const MaterialId a = sim.add_material({"m", 5e7, 0.3, 2500});
    sim.set_interaction(a, a, {0.3, 0.5, 0.3, 0.3});
    sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), a, "floor"});
    sim.add_particle({{0, 0, r}, {}, {}, r, a});
    sim.run(0.02);
    sim.particles_mutable().v[0].x = 0.1;
    sim.particles_mutable().w[0].y = 0.1 / r;
    sim.run(0.5);
    const double v = std::abs(sim.particles().v[0].x);
    if (epsd) {
      // The rolling torque mu_r R |F_n| decelerates at about (5/7) mu_r g: stop after ~v0^2 / (2 * 5/7 mu_r
      // g).
      EXPECT_LT(v, 1e-4);
      const double dist = sim.particles().x[0].x;
      const double expect = 0.1 * 0.1 / (2 * 5.0 / 7.0 * 0.3 * 9.81);
      EXPECT_NEAR(dist / expect, 1.0, 0.1);
    } else {
      EXPECT_GT(v, 0.09);
    }
  }
}

// CDT (constant directional torque): a sphere rolling on a plane feels mu_r R* k_n d against its spin, so it
// rolls without slip at the constant deceleration (5/7) mu_r g (m a = F_t, I a / r = -F_t r - mu_r r m g,
// I = 2/5 m r^2) and stops after v0^2 / (2 (5/7) mu_r g). Without the torque it keeps rolling
// (EpsdRollingStops).
TEST(DemContact, CdtRollingDeceleratesAtFiveSeventhsMuRG) {
  EXPECT_EQ(contact_model_from_string("hertz_mindlin_cdt"), ContactModel::kHertzMindlinCdt);
  const double r = 1e-3, mu_r = 0.3, v0 = 0.1, g = 9.81;
  SimulationSettings s;
  s.model = ContactModel::kHertzMindlinCdt;
  Simulation sim(s);
  const MaterialId a = sim.add_material({"m", 5e7, 0.3, 2500});
  sim.set_interaction(a, a, {0.3, 0.5, mu_r, 0.0});
  sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), a, "floor"});
  sim.add_particle({{0, 0, r}, {}, {}, r, a});
  sim.run(0.02);  // settle on the floor
  sim.particles_mutable().v[0].x = v0;
  sim.particles_mutable().w[0].y = v0 / r;
  const double t0 = sim.time(), x0 = sim.particles().x[0].x;
  const double decel = 5.0 / 7.0 * mu_r * g;
  sim.run(t0 + 0.5 * v0 / decel);  // half way to the stop
  const double measured = (v0 - sim.particles().v[0].x) / (sim.time() - t0);
  EXPECT_NEAR(measured / decel, 1.0, 0.01);
  EXPECT_NEAR(sim.particles().w[0].y * r / sim.particles().v[0].x, 1.0, 1e-3) << "rolls without slip";
  sim.run(t0 + 2.0 * v0 / decel);
  EXPECT_LT(std::abs(sim.particles().v[0].x), 1e-3 * v0) << "stopped";
  const double dist = sim.particles().x[0].x - x0;
  EXPECT_NEAR(dist / (v0 * v0 / (2.0 * decel)), 1.0, 0.01);
  EXPECT_TRUE(sim.summary().ok()) << sim.summary().message;
}

// CDT on a slope of angle theta (gravity tilted): the rolling torque mu_r r m g cos(theta) holds the sphere
// while tan(theta) < mu_r (up to the creep of the torque's step-to-step sign change); above, it rolls down at
// a = (5/7) g (sin(theta) - mu_r cos(theta)).
TEST(DemContact, CdtHoldsASphereBelowTheSlopeAtanMuR) {
  const double r = 1e-3, mu_r = 0.2, g = 9.81;
  for (const double factor : {0.5, 0.8, 1.5, 2.0}) {
    const double theta = factor * std::atan(mu_r);
    SimulationSettings s;
    s.model = ContactModel::kHertzMindlinCdt;
    s.gravity = {g * std::sin(theta), 0.0, -g * std::cos(theta)};
    Simulation sim(s);
    const MaterialId a = sim.add_material({"m", 5e7, 0.3, 2500});
    sim.set_interaction(a, a, {0.3, 0.8, mu_r, 0.0});
    sim.add_wall({PlaneWall{{0, 0, 0}, {0, 0, 1}}, Motion::fixed(), a, "slope"});
    sim.add_particle({{0, 0, r}, {}, {}, r, a});
    sim.run(0.02);
    const double t1 = sim.time(), x1 = sim.particles().x[0].x, v1 = sim.particles().v[0].x;
    sim.run(t1 + 0.1);
    const double dx = sim.particles().x[0].x - x1;
    if (factor < 1.0) {
      // Held: no acceleration. The torque follows the sign of w_r from step to step (CDT has no spring), so a
      // held sphere creeps at a constant speed of the order of one step's spin change times r,
      // 2.5 mu_r g cos(theta) dt (docs/physics.md).
      const double v_chatter = 2.5 * mu_r * g * std::cos(theta) * sim.dt();
      EXPECT_LT(std::abs(dx) / (sim.time() - t1), v_chatter) << "theta " << theta << " rad below atan(mu_r)";
      const double x2 = sim.particles().x[0].x;
      sim.run(t1 + 0.2);
      EXPECT_NEAR((sim.particles().x[0].x - x2) / dx, 1.0, 0.01)
          << "theta " << theta << ": does not accelerate";
    } else {
      const double a_expect = 5.0 / 7.0 * g * (std::sin(theta) - mu_r * std::cos(theta));
      const double dt = sim.time() - t1;
      const double a_measured = 2.0 * (dx - v1 * dt) / (dt * dt);
      EXPECT_NEAR(a_measured / a_expect, 1.0, 0.02) << "theta " << theta << " rad above atan(mu_r): rolls";
    }
  }
}

// The EPSD spring torque never exceeds mu_r R_r |F_n|, and with f = 0 neither does the total rolling torque
// once the spring is fully mobilised. Drives the law directly with random kinematics.
TEST(DemContact, RollingTorqueBounded) {
  using Law = HertzMindlinEpsdLaw;
  Material m{"m", 5e6, 0.22, 1000};
  const PairParams pp = PairTable::combine(m, m, {0.18, 0.57, 0.35, 0.32});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  Law::State st{};
  LawConstants lc;
  lc.rolling_f = 0.0;
  int mobilised = 0;
  for (int k = 0; k < 20000; ++k) {
    ContactInput in;
    in.n = normalized(Vec3{0.05 * u(rng), 0.05 * u(rng), 1.0});
    in.overlap = 1e-5 * (1.1 + u(rng));
    in.r_eff = 5e-4;
    in.m_eff = 2e-6;
    in.inertia_r = 1.4 * 4e-6 * 1e-6 / 2;
    in.arm_i = in.arm_j = 1e-3;
    in.v_rel = {0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng)};
    in.w_i = {50 * u(rng), 50 * u(rng), 50 * u(rng)};
    in.w_j = {};
    ContactOutput out;
    // Rolling torque = total torque on i minus the tangential-force part.
    Law::evaluate(pp, lc, in, 1e-6, st, out);
    const double limit = pp.mu_r * in.r_eff * out.normal_force;
    const double mk = norm(st.roll.spring_torque);
    EXPECT_LE(mk, limit * (1 + 1e-12));
    if (mk >= limit * (1 - 1e-12)) {
      ++mobilised;
      const Vec3 tangential_part = -(cross(in.n, out.force - in.n * dot(out.force, in.n)) * in.arm_i);
      EXPECT_LE(norm(out.torque_i - tangential_part), limit * (1 + 1e-9));
    }
  }
  EXPECT_GT(mobilised, 50);  // the limit was actually reached
}

// e = 1, no friction: total energy (kinetic + Hertz elastic) drifts by less than 1e-4 over 1e5 steps.
TEST(DemContact, ElasticEnergyDrift) {
  SimulationSettings s = quiet_settings(ContactModel::kHertz, 0.0);
  s.dt_fraction = 0.01;  // ~500 steps per contact at these speeds
  Simulation sim(s);
  const MaterialId a = sim.add_material({"m", 5e6, 0.3, 1000});
  sim.set_interaction(a, a, {1.0, 0.0, 0.0, 0.0});
  const double L = 0.012;
  for (Vec3 n : {Vec3{1, 0, 0}, Vec3{-1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, -1, 0}, Vec3{0, 0, 1}, Vec3{0, 0, -1}})
    sim.add_wall({PlaneWall{n * (-0.5 * L), n}, Motion::fixed(), a, "box"});
  const std::size_t got =
      sim.fill_region(BoxRegion{{-0.5 * L, -0.5 * L, -0.5 * L}, {0.5 * L, 0.5 * L, 0.5 * L}},
                      SizeDistribution::mono(1e-3), a, 20, 3);
  ASSERT_EQ(got, 20u);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& v : sim.particles_mutable().v) v = {u(rng), u(rng), u(rng)};
  sim.initialise();
  auto energy = [&] {
    sim.step();  // refresh the elastic energy of the last evaluation via max_overlap bookkeeping
    return sim.kinetic_energy();
  };
  (void)energy;
  // Kinetic + elastic: the elastic part is recomputed from the current overlaps.
  auto total = [&] {
    const auto& p = sim.particles();
    double e = sim.kinetic_energy();
    Material mm{"m", 5e6, 0.3, 1000};
    const double y = PairTable::combine(mm, mm, {}).y_star;
    for (std::size_t i = 0; i < p.size(); ++i) {
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        const double d = p.radius[i] + p.radius[j] - norm(p.x[i] - p.x[j]);
        if (d > 0) e += 0.4 * 4.0 / 3.0 * y * std::sqrt(0.5e-3) * std::pow(d, 2.5);
      }
      const Vec3 x = p.x[i];
      for (double c : {x.x, -x.x, x.y, -x.y, x.z, -x.z}) {
        const double d = p.radius[i] - (c + 0.5 * L);
        if (d > 0) e += 0.4 * 4.0 / 3.0 * y * std::sqrt(1e-3) * std::pow(d, 2.5);
      }
    }
    return e;
  };
  const double e0 = total();
  for (int k = 0; k < 100000; ++k) sim.step();
  const double e1 = total();
  EXPECT_LT(std::abs(e1 - e0) / e0, 1e-4) << "e0 " << e0 << " e1 " << e1 << " dt " << sim.dt();
  EXPECT_EQ(sim.step_count(), 100000);
}

// Linear and angular momentum are conserved in particle-particle contacts (friction and rolling on).
TEST(DemContact, MomentumConservation) {
  Simulation sim(quiet_settings(ContactModel::kHertzMindlinEpsd, 0.0));
  const MaterialId a = sim.add_material({"m", 5e6, 0.22, 1000});
  sim.set_interaction(a, a, {0.18, 0.57, 0.35, 0.32});
  sim.fill_region(BoxRegion{{0, 0, 0}, {0.02, 0.02, 0.02}}, SizeDistribution::coke_table2(), a, 150, 11);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  auto& pm = sim.particles_mutable();
  for (std::size_t i = 0; i < pm.size(); ++i) {
    pm.v[i] = Vec3{-pm.x[i].x + 0.01, -pm.x[i].y + 0.01, -pm.x[i].z + 0.01} * 40.0;  // implode
    pm.w[i] = {100 * u(rng), 100 * u(rng), 100 * u(rng)};
  }
  auto momenta = [&](Vec3& P, Vec3& Lm) {
    const auto& p = sim.particles();
    P = {};
    Lm = {};
    for (std::size_t i = 0; i < p.size(); ++i) {
      P += p.v[i] * p.mass[i];
      Lm += cross(p.x[i], p.v[i] * p.mass[i]) + p.w[i] * (0.4 * p.mass[i] * p.radius[i] * p.radius[i]);
    }
  };
  Vec3 p0, l0, p1, l1;
  momenta(p0, l0);
  std::size_t max_contacts = 0;
  for (int k = 0; k < 3000; ++k) {
    sim.step();
    max_contacts = std::max(max_contacts, sim.contact_count());
  }
  momenta(p1, l1);
  double pscale = 0, lscale = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i) {
    pscale += sim.particles().mass[i] * norm(sim.particles().v[i]);
    lscale += sim.particles().mass[i] * norm(sim.particles().v[i]) * 0.01;
  }
  EXPECT_GT(max_contacts, 20u);
  EXPECT_LT(norm(p1 - p0) / pscale, 1e-12);
  EXPECT_LT(norm(l1 - l0) / lscale, 1e-10);
}
