// Self-adaption growth and the baselines: mass balance per circle, long programs, the heap at the wall and at
// the axis, landing outside the throat, laws that predict negative angles, and edges from DEM radii.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "stockline/core/errors.hpp"
#include "stockline/core/units.hpp"
#include "stockline/growth/growth_config.hpp"
#include "test_helpers.hpp"

using namespace stockline;
using namespace stockline::growth;
using growth_test::growth_config;

namespace {

using stockline::core::kRadPerDeg;

GrowthSetup setup_from(const std::string& text) {
  core::Config c = core::Config::parse(text, "test.toml");
  core::Section root = c.root();
  root.choice("kind", {"growth"}, "kind");
  return parse_growth_config(root).setup;
}

std::string ring(double angle, int circles, double mass) {
  return "[[charging.rings]]\nchute_angle_deg = " + std::to_string(angle) +
         "\ncircles = " + std::to_string(circles) + "\nmass_per_circle_kg = " + std::to_string(mass) + "\n";
}

void expect_mass_balance(const GrowthSetup& g, const ModelRun& run) {
  const StockLine initial = StockLine::flat(g.throat_radius_m, g.nodes);
  const StockLine* prev = &initial;
  for (std::size_t k = 0; k < run.circles.size(); ++k) {
    const CircleResult& c = run.circles[k];
    EXPECT_LT(std::abs(c.volume - c.set_volume) / c.set_volume, g.volume_tolerance)
        << run.model << " circle " << k + 1;
    // The stored line itself holds that volume (recomputed independently), and no node went down.
    EXPECT_NEAR(revolved_volume(c.line, *prev), c.volume, 1e-12 * c.volume);
    for (std::size_t i = 0; i < c.line.size(); ++i)
      ASSERT_GE(c.line.z[i], prev->z[i]) << run.model << " " << k + 1;
    prev = &c.line;
  }
}

}  // namespace

TEST(Growth, EveryCircleHoldsTheSetVolumeToTheTolerance) {
  const GrowthSetup g = setup_from(growth_config());
  const GrowthResult r = run_growth(g);
  ASSERT_EQ(r.runs.size(), 3u);
  for (const auto& run : r.runs) {
    ASSERT_EQ(run.circles.size(), 15u);
    expect_mass_balance(g, run);
  }
  // A tighter tolerance is honoured too.
  GrowthSetup t = g;
  t.volume_tolerance = 1e-6;
  t.models = {"self-adaption"};
  const GrowthResult tight = run_growth(t);
  for (const auto& c : tight.runs[0].circles)
    EXPECT_LT(std::abs(c.volume - c.set_volume) / c.set_volume, 1e-6);
}

TEST(Growth, CentroidPackingHeightIsTheMovedCentroidPoint) {
  GrowthSetup g = setup_from(growth_config());
  g.packing_height = PackingHeight::kAboveInitialLine;
  const ModelRun run = run_model(g, *make_self_adaption());
  for (const auto& c : run.circles) EXPECT_NEAR(c.packing_height, c.moved[1].z, 1e-12);
}

// Below min_law_height the angles are held at phi(min_law_height) instead of falling to phi(0) = 0.
TEST(Growth, AnglesHeldBelowTheLawsFittedRange) {
  GrowthSetup g = setup_from(growth_config());
  g.models = {"self-adaption"};
  const ModelRun free = run_model(g, *make_self_adaption());
  const double h_min = 2.0 * free.circles.front().packing_height_law;
  g.min_law_height = h_min;
  const ModelRun held = run_model(g, *make_self_adaption());
  const InOutLaws& l = g.ring_laws[0];
  int below = 0;
  for (const auto& c : held.circles) {
    if (c.packing_height_law < h_min) {
      ++below;
      EXPECT_NEAR(c.phi_in_deg, l.inner.angle_deg(h_min, 90.0), 1e-9);
      EXPECT_NEAR(c.phi_out_deg, l.outer.angle_deg(h_min, 90.0), 1e-9);
    } else {
      EXPECT_NEAR(c.phi_in_deg, l.inner.angle_deg(c.packing_height_law, 90.0), 1e-9);
    }
  }
  EXPECT_GE(below, 1);
  EXPECT_GT(held.circles.front().phi_in_deg, free.circles.front().phi_in_deg + 1.0);
}

TEST(Growth, SelfAdaptionAnglesFollowTheLawAtThePackingHeight) {
  const GrowthSetup g = setup_from(growth_config());
  const ModelRun run = run_model(g, *make_self_adaption());
  const InOutLaws& l = g.ring_laws[0];
  double last_h = 0.0;
  for (const auto& c : run.circles) {
    EXPECT_NEAR(c.packing_height_law, 15.0 * c.packing_height, 1e-15);
    EXPECT_NEAR(c.phi_in_deg, l.inner.angle_deg(c.packing_height_law, 90.0), 1e-9);
    EXPECT_NEAR(c.phi_out_deg, l.outer.angle_deg(c.packing_height_law, 90.0), 1e-9);
    // The packing height is the apex of the new stock line above the (flat) initial line, as the DEM
    // monitors measure it: the highest node of the line, which the heap's top points bound from above.
    EXPECT_NEAR(c.packing_height, *std::max_element(c.line.z.begin(), c.line.z.end()),
                g.throat_radius_m / static_cast<double>(g.nodes - 1));  // the apex may lie between nodes
    double top = 0.0;
    for (const auto& p : c.moved) top = std::max(top, p.z);
    EXPECT_NEAR(c.packing_height, std::max(top, last_h), 1e-12);
    EXPECT_NEAR(c.moved[1].z, c.landing[1].z + c.rise, 1e-12);
    EXPECT_GT(c.packing_height, last_h);  // the heap grows circle by circle
    last_h = c.packing_height;
  }
  // The seed: both angles grow with the circles, the outer one more slowly (Section 2.2.3, Fig. 7).
  EXPECT_GT(run.circles.back().phi_in_deg, run.circles.front().phi_in_deg);
  EXPECT_GT(run.circles.back().phi_out_deg, run.circles.front().phi_out_deg);
  EXPECT_GT(run.circles.back().phi_in_deg - run.circles.front().phi_in_deg,
            run.circles.back().phi_out_deg - run.circles.front().phi_out_deg);
  // Determinism: the same setup gives the same lines bit for bit.
  const ModelRun again = run_model(g, *make_self_adaption());
  EXPECT_EQ(again.circles.back().line.z, run.circles.back().line.z);
}

// Prescribed inputs replace one part of the model (a validation's oracle): the self-adaption model's angles
// for the circles given (a negative entry and circles past the end keep the law's), and a factor on each
// circle's set volume; the baselines keep phi0 but stack the factored volume.
TEST(Growth, PrescribedAnglesAndVolumeFactorReplaceTheLawsAndTheSetVolume) {
  const std::string angles =
      "coefficients = \"surfaces\"\nprescribed_phi_in_deg = [20.0, -1.0]\nprescribed_phi_out_deg = [10.0]\n";
  const GrowthSetup g =
      setup_from(growth_config("volume_factor = [0.5, 1.0, 2.0]\n" + ring(35.0, 4, 0.25), angles));
  ASSERT_EQ(g.prescribed_phi_in_deg.size(), 2u);
  EXPECT_TRUE(std::isnan(g.prescribed_phi_in_deg[1]));
  const ModelRun run = run_model(g, *make_self_adaption());
  ASSERT_EQ(run.circles.size(), 4u);
  expect_mass_balance(g, run);
  const InOutLaws& l = g.ring_laws[0];
  const auto& c = run.circles;
  EXPECT_EQ(c[0].phi_in_deg, 20.0);
  EXPECT_EQ(c[0].phi_out_deg, 10.0);
  EXPECT_NEAR(c[1].phi_in_deg, l.inner.angle_deg(c[1].packing_height_law, 90.0), 1e-9);
  for (std::size_t k = 1; k < 4; ++k)
    EXPECT_NEAR(c[k].phi_out_deg, l.outer.angle_deg(c[k].packing_height_law, 90.0), 1e-9) << k;
  // The law at circle 1's height is far from the prescribed angles: they were not the law's by chance.
  EXPECT_GT(std::abs(l.inner.angle_deg(c[0].packing_height_law, 90.0) - 20.0), 1.0);
  const double v = 0.25 / g.bulk_density;
  EXPECT_NEAR(c[0].set_volume, 0.5 * v, 1e-15 * v);
  EXPECT_NEAR(c[1].set_volume, v, 1e-15 * v);
  EXPECT_NEAR(c[2].set_volume, 2.0 * v, 1e-15 * v);
  EXPECT_NEAR(c[3].set_volume, v, 1e-15 * v);  // past the end of the factors
  // Against the same run without them, circle 1 differs in both angle and volume.
  const GrowthSetup plain = setup_from(growth_config(ring(35.0, 4, 0.25)));
  const CircleResult p0 = run_model(plain, *make_self_adaption()).circles[0];
  EXPECT_GT(std::abs(p0.phi_out_deg - 10.0), 1.0);
  EXPECT_NEAR(p0.set_volume, v, 1e-15 * v);
  // The one-line baseline keeps phi0 and stacks the factored volume.
  const ModelRun one = run_model(g, *make_one_line());
  EXPECT_EQ(one.circles[0].phi_in_deg, g.phi0_deg);
  EXPECT_NEAR(one.circles[0].set_volume, 0.5 * v, 1e-15 * v);
  expect_mass_balance(g, one);
  // An inner law that would be refused (negative angles) runs where every inner angle is prescribed.
  std::string bad = growth_config(ring(35.0, 2, 0.25),
                                  "coefficients = \"case\"\ncase = \"NA-3\"\n"
                                  "prescribed_phi_in_deg = [25.0, 30.0]\n");
  bad.replace(bad.find("b_in = 85.694"), 13, "b_in = -5.0");
  const ModelRun held = run_model(setup_from(bad), *make_self_adaption());
  EXPECT_EQ(held.circles[1].phi_in_deg, 30.0);
  // Out of range: the key is named.
  for (const std::string& wrong :
       {growth_config(ring(35.0, 2, 0.25), "coefficients = \"surfaces\"\nprescribed_phi_out_deg = [95.0]\n"),
        growth_config("volume_factor = [1.0, 0.0]\n" + ring(35.0, 2, 0.25))}) {
    try {
      setup_from(wrong);
      ADD_FAILURE() << "accepted: " << wrong;
    } catch (const core::ConfigError& e) {
      const std::string m = e.what();
      EXPECT_TRUE(m.find("prescribed_phi_out_deg") != std::string::npos ||
                  m.find("volume_factor") != std::string::npos)
          << m;
    }
  }
}

TEST(Growth, OneLineBaselineIsATriangularHeapAtTheNaturalAngle) {
  const GrowthSetup g = setup_from(growth_config(ring(35.0, 1, 0.25)));
  const CircleResult c = run_model(g, *make_one_line()).circles[0];
  EXPECT_EQ(c.phi_in_deg, 34.5);
  EXPECT_EQ(c.phi_out_deg, 34.5);
  const double t = std::tan(34.5 * kRadPerDeg);
  // On a flat bed the heap is a ring with a triangular cross-section of height H and apex at r_a: check the
  // line.
  const double H = c.moved[1].z, ra = c.moved[1].r;
  for (std::size_t i = 0; i < c.line.size(); i += 7)
    EXPECT_NEAR(c.line.z[i], std::max(0.0, H - std::abs(c.line.r[i] - ra) * t), 1e-12);
}

TEST(Growth, HundredCirclesRunWithoutFailure) {
  const GrowthSetup g = setup_from(growth_config(ring(38.0, 25, 0.06) + ring(33.0, 25, 0.06) +
                                                 ring(28.0, 25, 0.06) + ring(23.0, 25, 0.06)));
  ASSERT_EQ(g.program.size(), 100u);
  const GrowthResult r = run_growth(g);
  for (const auto& run : r.runs) {
    ASSERT_EQ(run.circles.size(), 100u) << run.model;
    expect_mass_balance(g, run);
  }
}

TEST(Growth, HeapReachingTheWallIsCutThereByTheOuterFlank) {
  // A steep chute lands near the wall (38 deg: centroid at r ~ 258 mm of 276.5); a large mass piles the outer
  // flank against it.
  const GrowthSetup g = setup_from(growth_config(ring(38.0, 3, 0.8)));
  const ModelRun run = run_model(g, *make_self_adaption());
  expect_mass_balance(g, run);
  const CircleResult& c = run.circles.back();
  const double R = g.throat_radius_m;
  ASSERT_LT(c.moved[2].r, R);
  // Documented: the surface at the wall is the outer flank's height there (the heap rests against the wall).
  const double flank_at_wall = c.moved[2].z - (R - c.moved[2].r) * std::tan(c.phi_out_deg * kRadPerDeg);
  EXPECT_GT(flank_at_wall, run.circles[run.circles.size() - 2].line.z.back());  // the flank reaches the wall
  EXPECT_NEAR(c.line.z.back(), flank_at_wall, 1e-12);
}

TEST(Growth, HeapReachingTheAxisMeetsItsMirrorImageThere) {
  // A nearly vertical chute lands near the axis; the inner flank reaches r = 0.
  const GrowthSetup g = setup_from(growth_config(ring(12.0, 3, 0.4)));
  const ModelRun run = run_model(g, *make_self_adaption());
  expect_mass_balance(g, run);
  const CircleResult& c = run.circles.back();
  const double flank_at_axis = c.moved[0].z - c.moved[0].r * std::tan(c.phi_in_deg * kRadPerDeg);
  EXPECT_GT(flank_at_axis, run.circles[run.circles.size() - 2].line.z.front());
  EXPECT_NEAR(c.line.z.front(), flank_at_axis, 1e-12);
}

TEST(Growth, LandingOutsideTheThroatIsAnErrorOrADocumentedClip) {
  // At 52 deg (the seed's largest inclination) from a deep stock line the stream flies to the wall.
  std::string text = growth_config(ring(52.0, 3, 0.25));
  text.replace(text.find("stock_line_depth_mm = 120.0"), 27, "stock_line_depth_mm = 600.0");
  GrowthSetup g = setup_from(text);
  try {
    run_model(g, *make_self_adaption());
    ADD_FAILURE() << "no error";
  } catch (const core::PhysicsFailure& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("circle 1"), std::string::npos) << m;
    EXPECT_NE(m.find("throat wall"), std::string::npos) << m;
    EXPECT_NE(m.find("landing_outside"), std::string::npos) << m;
  }
  g.landing_outside = LandingOutside::kClip;
  const ModelRun run = run_model(g, *make_self_adaption());
  expect_mass_balance(g, run);
  const CircleResult& c = run.circles.front();
  EXPECT_TRUE(c.clipped[2]);
  EXPECT_NEAR(c.landing[2].r, g.throat_radius_m, 1e-15);  // put at the wall on the stock line
  EXPECT_NEAR(c.landing[2].z, 0.0, 1e-15);
  EXPECT_LE(c.moved[2].r, g.throat_radius_m);  // and it rises along the wall
}

TEST(Growth, LawsGivingNegativeAnglesAtTheHeightsReachedAreRefused) {
  // b_in < 0: the inner angle is negative for every positive height.
  std::string text = growth_config(ring(35.0, 3, 0.25), "coefficients = \"case\"\ncase = \"NA-3\"\n");
  text.replace(text.find("b_in = 85.694"), 13, "b_in = -5.0");
  const GrowthSetup g = setup_from(text);
  try {
    run_model(g, *make_self_adaption());
    ADD_FAILURE() << "no error";
  } catch (const core::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("inner angle law"), std::string::npos) << m;
    EXPECT_NE(m.find("non-positive"), std::string::npos) << m;
  }
  // The baselines do not use the laws and still run.
  EXPECT_NO_THROW(run_model(g, *make_one_line()));
}

TEST(Growth, EdgesFromDemRadiiLandWhereTheDemSays) {
  GrowthSetup g = setup_from(growth_config(ring(35.0, 2, 0.25)));
  g.edges = EdgeSource::kDem;
  g.dem_landing = {{0.20, 0.225, 0.25}, {0.195, 0.22, 0.245}};
  const ModelRun run = run_model(g, *make_self_adaption());
  expect_mass_balance(g, run);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(run.circles[k].landing[0].r, g.dem_landing[k].lower, 1e-6);
    EXPECT_NEAR(run.circles[k].landing[1].r, g.dem_landing[k].centroid, 1e-6);
    EXPECT_NEAR(run.circles[k].landing[2].r, g.dem_landing[k].upper, 1e-6);
  }
  // Edges beyond what a speed change reaches (the fastest line is nearly the straight continuation of the
  // chute, r ~ 260 mm here; the slowest falls close below the tip at 149 mm) are reached by a radial shift.
  g.dem_landing = {{0.12, 0.225, 0.272}};
  const CircleResult c = run_model(g, *make_self_adaption()).circles[0];
  EXPECT_NEAR(c.landing[0].r, 0.12, 1e-6);
  EXPECT_NEAR(c.landing[2].r, 0.272, 1e-6);
  EXPECT_LT(std::abs(c.volume - c.set_volume) / c.set_volume, 1e-3);
}

TEST(Growth, LandingRadiiFromAMassFraction) {
  // A Gaussian stream of width s on 64 bins: maximum at the centre, the 3 % points at
  // mu +- s sqrt(2 ln(peak / 0.03)).
  const double mu = 0.2, s = 0.02, dr = 0.2765 / 64;
  std::vector<double> r, f;
  double sum = 0.0;
  for (int i = 0; i < 64; ++i)
    r.push_back((i + 0.5) * dr), f.push_back(std::exp(-0.5 * std::pow((r.back() - mu) / s, 2)));
  for (double x : f) sum += x;
  for (double& x : f) x /= sum;
  const double peak = 1.0 / sum;  // the Gaussian's value at mu, normalised like the bins
  const LandingRadii l = landing_from_mass_fraction(r, f, 0.03);
  EXPECT_NEAR(l.centroid, mu, 0.05 * dr);
  const double half = s * std::sqrt(2.0 * std::log(peak / 0.03));
  EXPECT_NEAR(l.lower, mu - half, 0.15 * dr);
  EXPECT_NEAR(l.upper, mu + half, 0.15 * dr);
  EXPECT_THROW(landing_from_mass_fraction(r, std::vector<double>(64, 1.0 / 64), 0.03), core::InputError);
}
