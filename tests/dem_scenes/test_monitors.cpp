// Monitors on synthetic particle sets with known geometry: a cone of known slope gives its angle, a ring
// heap gives its flank angles and height, a Gaussian stream gives its analytic 3 % edges.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "stockline/dem/monitors/columns.hpp"
#include "stockline/dem/monitors/landing.hpp"
#include "stockline/dem/monitors/release_clearance.hpp"
#include "stockline/dem/monitors/surface.hpp"

using namespace stockline::dem::monitors;

namespace {
constexpr double kPi = std::numbers::pi;

struct Cloud {
  std::vector<double> x, y, z, r, m;
  ParticleView view() const { return {x, y, z, r, m}; }
  void add(double px, double py, double pz, double pr, double pm = 1.0) {
    x.push_back(px);
    y.push_back(py);
    z.push_back(pz);
    r.push_back(pr);
    m.push_back(pm);
  }
};

// Particles filling a cone z <= H - tan(phi) r (r <= R): random positions in the volume, particle tops
// at or below the surface, so the top particle of a bin sits within about one diameter of the surface.
Cloud cone(double phi_deg, double R, double rad, std::uint64_t seed, std::size_t n) {
  Cloud c;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double t = std::tan(phi_deg * kPi / 180.0), H = t * R;
  while (c.x.size() < n) {
    const double r = R * std::sqrt(u(rng)), th = 2 * kPi * u(rng);
    const double zs = H - t * r;               // surface height at r
    const double top = zs - 2 * rad * u(rng);  // top of the particle, up to one diameter below
    if (top - 2 * rad < 0) continue;
    c.add(r * std::cos(th), r * std::sin(th), top - rad, rad);
  }
  return c;
}
}  // namespace

TEST(FitLine, ExactLineAndResidual) {
  std::vector<double> r{0, 1, 2, 3}, z{1, 3, 5, 7};
  auto f = fit_line(r, z);
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.slope, 2.0, 1e-12);
  EXPECT_NEAR(f.intercept, 1.0, 1e-12);
  EXPECT_NEAR(f.rms, 0.0, 1e-12);
  z = {1, 3.5, 4.5, 7};  // residuals 0, 0.5, -0.5, 0 -> slope 2, rms sqrt(0.5/4)
  f = fit_line(r, z);
  EXPECT_NEAR(f.slope, 1.9, 1e-12);
  EXPECT_GT(f.rms, 0.2);
  EXPECT_FALSE(fit_line({1, 1, 1}, {0, 1, 2}).valid);
}

// A cone of known slope must give that angle within 1 deg, for several angles.
TEST(FreeSurface, ConeOfKnownSlopeGivesItsAngle) {
  for (double phi : {25.0, 34.0, 40.0}) {
    const double R = 0.1, rad = 0.0017;
    Cloud c = cone(phi, R, rad, 7, 60000);
    SurfaceGrid g;
    g.r_max = R;
    g.radial_bins = 20;
    g.sectors = 8;
    auto s = extract_free_surface(c.view(), g);
    EXPECT_GT(s.points.size(), 150u);
    auto m = measure_repose(s, 0.25 * R, 0.8 * R);
    EXPECT_EQ(m.valid_sectors, 8);
    EXPECT_NEAR(m.angle_deg, phi, 1.0) << "phi " << phi;
    EXPECT_LT(m.spread_deg, 1.5);
    EXPECT_LT(m.residual_m, 2 * rad);
    for (double a : m.sector_angles_deg) EXPECT_NEAR(a, phi, 3.0);
    // Foot: where the surface stands 4 radii above the base, R - 4 rad / tan(phi), within the roughness.
    const double t = std::tan(phi * kPi / 180.0);
    EXPECT_NEAR(heap_foot_radius(s, 0.0, 4 * rad), R - 4 * rad / t, 2.5 * rad / t);
  }
}

// A heap steeper on one side: the sectors see different angles and the spread says so.
TEST(FreeSurface, AsymmetricHeapShowsSpread) {
  Cloud c;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double R = 0.1, rad = 0.001;
  for (int k = 0; k < 40000; ++k) {
    const double r = R * std::sqrt(u(rng)), th = 2 * kPi * u(rng);
    const double phi = (std::cos(th) > 0 ? 40.0 : 30.0) * kPi / 180.0;
    const double zs = std::tan(phi) * (R - r);
    c.add(r * std::cos(th), r * std::sin(th), zs - rad, rad);
  }
  SurfaceGrid g;
  g.r_max = R;
  g.sectors = 4;
  g.theta0_rad = -kPi / 4;  // sectors centred on +x, +y, -x, -y
  auto m = measure_repose(extract_free_surface(c.view(), g), 0.25 * R, 0.8 * R);
  ASSERT_EQ(m.valid_sectors, 4);
  EXPECT_NEAR(m.sector_angles_deg[0], 40.0, 1.0);
  EXPECT_NEAR(m.sector_angles_deg[2], 30.0, 1.0);
  EXPECT_GT(m.spread_deg, 3.0);
}

TEST(FreeSurface, EmptySectorIsNaNNotZero) {
  Cloud c = cone(34, 0.1, 0.0017, 1, 20000);
  // Keep only x > 0: sectors on the -x side are empty.
  Cloud h;
  for (std::size_t k = 0; k < c.x.size(); ++k)
    if (c.x[k] > 0.02) h.add(c.x[k], c.y[k], c.z[k], c.r[k]);
  SurfaceGrid g;
  g.r_max = 0.1;
  g.sectors = 4;
  g.theta0_rad = -kPi / 4;
  auto m = measure_repose(extract_free_surface(h.view(), g), 0.025, 0.08);
  EXPECT_TRUE(std::isnan(m.sector_angles_deg[2]));
  EXPECT_TRUE(std::isfinite(m.sector_angles_deg[0]));
  EXPECT_NEAR(m.angle_deg, 34, 1.5);
}

// A ring heap (trapezoid cross-section) with inner slope 30 deg and outer slope 20 deg on a flat base
// inside a quarter sector; the cuboid monitors give the stock line and the flank fits recover the angles.
TEST(Columns, RingHeapStockLineAndFlankAngles) {
  const double rin = 0.08, rapex = 0.16, rout = 0.2765, base = 0.0;
  const double tin = std::tan(30 * kPi / 180), tout = std::tan(20 * kPi / 180);
  const double H = tin * (rapex - rin);
  auto zs = [&](double r) {
    if (r < rin) return base;
    if (r < rapex) return base + tin * (r - rin);
    return std::max(base, base + H - tout * (r - rapex));
  };
  Cloud c;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double rad = 0.0008;
  for (int k = 0; k < 200000; ++k) {
    const double r = rout * std::sqrt(u(rng)), th = 0.5 * kPi * u(rng);
    const double top = zs(r) - 0.5 * rad * u(rng);
    if (top - 2 * rad < base) continue;
    c.add(r * std::cos(th), r * std::sin(th), top - rad, rad, 1e-6);
  }
  ColumnGrid g;  // seed defaults: 64 x 15 over a quarter, r up to the throat radius
  auto s = sample_columns(c.view(), g);
  ASSERT_EQ(s.r.size(), 64u);
  ASSERT_EQ(s.height.size(), 64u);
  // Stock line follows the surface within a particle diameter away from the kinks.
  for (std::size_t i = 0; i < s.r.size(); ++i) {
    const double r = s.r[i];
    if (std::abs(r - rin) < 0.01 || std::abs(r - rapex) < 0.01 || r < 0.01) continue;
    EXPECT_NEAR(s.height[i], zs(r), 2 * rad + 0.5 * 0.0043 * tin) << "r " << r;
  }
  auto f = fit_flanks(s.r, s.height, base);
  EXPECT_NEAR(f.phi_in_deg, 30.0, 1.0);
  EXPECT_NEAR(f.phi_out_deg, 20.0, 1.0);
  EXPECT_NEAR(f.packing_height_m, H, 3 * rad);
  EXPECT_NEAR(f.r_apex_m, rapex, 0.01);
  // Mass fractions sum to 1 and are zero where there is no heap above the base.
  double sum = 0;
  for (double m : s.mass_fraction) sum += m;
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_EQ(s.mass_fraction[2], 0.0);
}

TEST(Columns, MaskSelectsTheCircle) {
  Cloud c;
  c.add(0.05, 0.01, 0.001, 0.001, 2.0);  // column near r = 0.05, not in this circle
  c.add(0.20, 0.02, 0.001, 0.001, 1.0);  // column near r = 0.20, in this circle
  c.add(0.20, 0.03, 0.003, 0.001, 3.0);  // same column, in this circle
  std::vector<std::uint8_t> mask{0, 1, 1};
  ColumnGrid g;
  g.radial = 10;
  g.circumferential = 1;
  g.cell_height = CellHeight::kTop;
  auto s = sample_columns(c.view(), g, mask);
  EXPECT_DOUBLE_EQ(s.total_mass, 4.0);
  const std::size_t i20 = static_cast<std::size_t>(0.20 / (g.r_max / 10));
  EXPECT_DOUBLE_EQ(s.mass_fraction[i20], 1.0);
  EXPECT_DOUBLE_EQ(s.height[i20], 0.004);
}

TEST(Flanks, NoHeapGivesNaNAngles) {
  std::vector<double> r{0.0, 0.1, 0.2}, z{0.0, 0.0, 0.0};
  auto f = fit_flanks(r, z, 0.0);
  EXPECT_TRUE(std::isnan(f.phi_in_deg));
  EXPECT_TRUE(std::isnan(f.phi_out_deg));
  EXPECT_EQ(f.packing_height_m, 0.0);
}

// Gaussian stream centred at mu with sigma: bin mass fraction = w pdf(r), so the 3 % edges lie at
// mu +- sigma sqrt(2 ln(w / (sigma sqrt(2 pi) 0.03))).
TEST(Landing, GaussianStreamEdgesAndCentroid) {
  const double mu = 0.31, sigma = 0.015;
  LandingOptions o;  // 64 bins over the throat radius, 3 %
  const double w = (o.r_max - o.r_min) / o.bins;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nd(mu, sigma);
  std::vector<double> r, m;
  o.r_max = 0.40;
  const double w2 = (o.r_max - o.r_min) / o.bins;
  (void)w;
  for (int k = 0; k < 400000; ++k) {
    r.push_back(nd(rng));
    m.push_back(1e-5);
  }
  auto s = landing_statistics(r, m, o);
  const double d = sigma * std::sqrt(2 * std::log(w2 / (sigma * std::sqrt(2 * kPi) * 0.03)));
  EXPECT_NEAR(s.r_centroid, mu, 0.25 * w2);
  EXPECT_NEAR(s.r_lower, mu - d, 0.25 * w2);
  EXPECT_NEAR(s.r_upper, mu + d, 0.25 * w2);
  EXPECT_EQ(s.count, 400000);
  o.method = "cumulative";
  auto q = landing_statistics(r, m, o);
  EXPECT_NEAR(q.r_centroid, mu, 2e-4);
  EXPECT_NEAR(q.r_lower, mu - 1.8808 * sigma, 5e-4);  // 3 % quantile of the normal: -1.8808 sigma
  EXPECT_NEAR(q.r_upper, mu + 1.8808 * sigma, 5e-4);
}

TEST(Landing, NoMassGivesNaN) {
  auto s = landing_statistics({}, {}, LandingOptions{});
  EXPECT_TRUE(std::isnan(s.r_centroid));
  EXPECT_EQ(s.total_mass, 0.0);
}

TEST(CapturePlane, RecordsCrossingRadiusOnce) {
  CapturePlane plane(-0.1);
  std::vector<std::uint64_t> ids{1, 2};
  std::vector<double> x{0.30, 0.0}, y{0.0, 0.0}, z{-0.11, 0.5}, r{0.001, 0.001}, m{2e-6, 1e-6};
  std::vector<double> vx{1.0, 0.0}, vy{0.5, 0.0}, vz{-2.0, -1.0};
  ParticleView v{x, y, z, r, m};
  auto hit = plane.observe(ids, v, vx, vy, vz, 1.0);
  ASSERT_EQ(hit.size(), 1u);
  EXPECT_EQ(hit[0], 0u);
  // Crossed 0.005 s ago at x = 0.295, y = -0.0025.
  EXPECT_NEAR(plane.radii()[0], std::hypot(0.295, -0.0025), 1e-12);
  EXPECT_NEAR(plane.times()[0], 0.995, 1e-12);
  // Seen again below the plane: not recorded twice.
  hit = plane.observe(ids, v, vx, vy, vz, 1.1);
  EXPECT_TRUE(hit.empty());
  EXPECT_EQ(plane.radii().size(), 1u);
}

// The heap under a release region: the highest top of the slow particles centred in its footprint, against
// the region's bottom; a particle outside the footprint, or a fast one (the stream), does not count; the
// region that comes closest decides; in a periodic sector a particle near one side counts through its
// image for a region at the other side.
TEST(ReleaseClearance, HighestSlowParticleInTheFootprintAgainstTheBottom) {
  Cloud c;
  c.add(0.150, 0.000, 0.010, 0.004);  // 0: in region 0's footprint, top 14 mm
  c.add(0.150, 0.004, 0.014, 0.003);  // 1: in it, top 17 mm
  c.add(0.160, 0.000, 0.030, 0.004);  // 2: 10 mm off the axis, outside the 6 mm footprint
  c.add(0.149, 0.000, 0.020, 0.004);  // 3: in it, top 24 mm, but fast (the stream)
  std::vector<double> speed = {0.0, 0.01, 0.0, 1.5};
  const std::vector<ReleaseRegion> one = {{0.150, 0.0, 0.006, 0.018, 0.034}};
  ReleaseClearance k = release_clearance(c.view(), speed, one, 0.5, 0.0);
  EXPECT_NEAR(k.heap_top_z, 0.017, 1e-12);
  EXPECT_NEAR(k.heap_r, std::hypot(0.150, 0.004), 1e-12);
  EXPECT_NEAR(k.clearance_m, 0.001, 1e-12);
  EXPECT_FALSE(k.reached());
  // Without the speed filter the stream's particle is taken for the heap and reaches the bottom.
  k = release_clearance(c.view(), {}, one, 0.5, 0.0);
  EXPECT_NEAR(k.heap_top_z, 0.024, 1e-12);
  EXPECT_TRUE(k.reached());
  // Particle 1 slightly higher: its top above the bottom has reached it.
  c.z[1] = 0.0151;
  EXPECT_TRUE(release_clearance(c.view(), speed, one, 0.5, 0.0).reached());
  c.z[1] = 0.014;
  // Two regions: the second, over particle 2 with a lower bottom, comes closest.
  const std::vector<ReleaseRegion> two = {one[0], {0.160, 0.0, 0.006, 0.030, 0.046}};
  k = release_clearance(c.view(), speed, two, 0.5, 0.0);
  EXPECT_EQ(k.region, 1u);
  EXPECT_NEAR(k.clearance_m, -0.004, 1e-12);
  EXPECT_TRUE(k.reached());
  // An empty footprint: the heap is the base level.
  const std::vector<ReleaseRegion> bare = {{0.100, 0.050, 0.006, 0.018, 0.034}};
  k = release_clearance(c.view(), speed, bare, 0.5, 0.002);
  EXPECT_NEAR(k.heap_top_z, 0.002, 1e-15);
  EXPECT_NEAR(k.clearance_m, 0.016, 1e-15);
  EXPECT_FALSE(k.found);
  // The bare base is never the heap, even at or above a region's bottom.
  EXPECT_FALSE(release_clearance(c.view(), speed, bare, 0.5, 0.020).reached());
}

TEST(ReleaseClearance, PeriodicImagesCountAcrossTheSides) {
  // A 10 deg periodic sector; a region at 0.5 deg, a particle at 9.7 deg: its image at -0.3 deg is 2.1 mm
  // from the region's axis at r = 150 mm.
  const double span = 10.0 * kPi / 180.0, r = 0.150, a_reg = 0.5 * kPi / 180.0, a_p = 9.7 * kPi / 180.0;
  Cloud c;
  c.add(r * std::cos(a_p), r * std::sin(a_p), 0.020, 0.004);
  const std::vector<ReleaseRegion> g = {{r * std::cos(a_reg), r * std::sin(a_reg), 0.003, 0.018, 0.034}};
  EXPECT_FALSE(release_clearance(c.view(), {}, g, 0.5, 0.0).reached());
  const ReleaseClearance k = release_clearance(c.view(), {}, g, 0.5, 0.0, span);
  EXPECT_TRUE(k.reached());
  EXPECT_NEAR(k.heap_top_z, 0.024, 1e-12);
  EXPECT_NEAR(k.heap_r, r, 1e-12);
}
