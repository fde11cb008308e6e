// core's small contracts: random streams (reference values of SplitMix64), angle and speed conversions,
// number formatting, root finding and history signatures.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

#include "stockline/core/format.hpp"
#include "stockline/core/random.hpp"
#include "stockline/core/roots.hpp"
#include "stockline/core/signature.hpp"
#include "stockline/core/units.hpp"

using namespace stockline;

TEST(Random, SplitMix64MatchesTheReferenceSequence) {
  // The reference implementation (Vigna, splitmix64.c) from state 0: first outputs.
  core::SplitMix64 g(0);
  EXPECT_EQ(g.next_u64(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(g.next_u64(), 0x6E789E6AA1B965F4ull);
  EXPECT_EQ(g.next_u64(), 0x06C45D188009454Full);
  EXPECT_EQ(core::splitmix64(0), 0xE220A8397B1DCDAFull);
}

TEST(Random, StreamsArePureFunctionsOfSeedAndKey) {
  EXPECT_EQ(core::stream_seed(7, 3), core::stream_seed(7, 3));
  std::set<std::uint64_t> seen;
  for (std::uint64_t seed : {0ull, 1ull, 2ull})
    for (std::uint64_t key = 0; key < 100; ++key) seen.insert(core::stream_seed(seed, key));
  EXPECT_EQ(seen.size(), 300u);  // no two (seed, key) share a stream
  // Normal deviates: mean and variance of 20 000 draws within 4 standard errors.
  core::SplitMix64 g(core::stream_seed(42, 0));
  double s = 0.0, s2 = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double x = g.normal();
    s += x, s2 += x * x;
  }
  EXPECT_NEAR(s / n, 0.0, 4.0 / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, 4.0 * std::sqrt(2.0 / n));
  EXPECT_EQ(core::uniform_from_bits(0), 0.0);
  EXPECT_LT(core::uniform_from_bits(~0ull), 1.0);
}

TEST(Units, ConversionsRoundTrip) {
  EXPECT_EQ(core::deg_to_rad(180.0), std::numbers::pi);
  EXPECT_EQ(core::rad_to_deg(std::numbers::pi), 180.0);
  EXPECT_NEAR(core::rpm_to_rad_per_s(60.0), 2.0 * std::numbers::pi, 1e-15);
  EXPECT_NEAR(core::rad_per_s_to_rpm(core::rpm_to_rad_per_s(8.0)), 8.0, 1e-14);
  for (double d : {0.0, 10.0, 28.5, 35.0, 89.9}) EXPECT_NEAR(core::rad_to_deg(core::deg_to_rad(d)), d, 1e-13);
}

TEST(Format, SameTextAsPrintfAndShortestRoundTrip) {
  EXPECT_EQ(core::format_g(0.1 + 0.2), "0.3");
  EXPECT_EQ(core::format_g(0.1 + 0.2, 17), "0.30000000000000004");
  EXPECT_EQ(core::format_g(1234567.0), "1.23457e+06");
  EXPECT_EQ(core::format_fixed(2.0 / 3.0, 3), "0.667");
  EXPECT_EQ(core::format_shortest(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(core::format_toml_float(15.0), "15.0");
  EXPECT_EQ(core::format_toml_float(1e-5), "1e-05");
  EXPECT_EQ(core::format_toml_float(100.0, 15), "100.0");
  EXPECT_EQ(core::format_toml_float(std::nan("")), "nan");
  for (double v : {1.0 / 3.0, 1e-300, 6.02214076e23, -44.845})
    EXPECT_EQ(std::stod(core::format_shortest(v)), v);
}

TEST(Roots, BisectionAndBrentFindKnownRoots) {
  // sqrt(2) as the point where x^2 < 2 turns false.
  const core::Bracket b = core::bisect([](double x) { return x * x < 2.0; }, 0.0, 2.0, 200, 1e-14);
  EXPECT_LE(b.hi - b.lo, 1e-14);
  EXPECT_NEAR(b.mid(), std::sqrt(2.0), 1e-14);
  EXPECT_EQ(core::bisect([](double) { return true; }, 0.0, 1.0, 3).lo, 0.875);  // three halvings
  // Brent on cos(x) - x (Dottie number 0.739085133215160641...).
  auto f = [](double x) { return std::cos(x) - x; };
  const core::Root r = core::brent(f, 0.0, 1.0, f(0.0), f(1.0), 1e-14, 100);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.x, 0.7390851332151607, 1e-13);
  EXPECT_LT(r.iterations, 20);
  EXPECT_FALSE(core::brent(f, 0.0, 1.0, f(0.0), f(1.0), 1e-300, 3).converged);
}

TEST(Signature, FirstDifferenceNamesTheKeyAndBothValues) {
  const core::Signature stored = {{"scene.mass_kg", "0.04"}, {"scene.seed", "1"}};
  EXPECT_EQ(core::signature_difference(stored, stored), "");
  // Order does not matter, only the entries.
  EXPECT_EQ(core::signature_difference(stored, {{"scene.seed", "1"}, {"scene.mass_kg", "0.04"}}), "");
  EXPECT_EQ(core::signature_difference(stored, {{"scene.mass_kg", "0.05"}, {"scene.seed", "1"}}),
            "scene.mass_kg = 0.04 in the history, 0.05 now");
  EXPECT_EQ(core::signature_difference(stored, {{"scene.mass_kg", "0.04"}}),
            "scene.seed = 1 in the history, absent now");
  const core::Signature more = {{"scene.mass_kg", "0.04"}, {"scene.seed", "1"}, {"scene.new_key", "2"}};
  EXPECT_EQ(core::signature_difference(stored, more), "scene.new_key = 2 now, absent in the history");
  // A key the current config took from its default may be missing in an older history.
  EXPECT_EQ(core::signature_difference(stored, more, {"scene.new_key"}), "");
  // ... but not a key whose value the config set.
  EXPECT_EQ(core::signature_difference(stored, more, {"scene.other"}),
            "scene.new_key = 2 now, absent in the history");
}
