// The validation's readings on hand-made line pairs: free run and one-step, V of this circle and cumulative,
// do-nothing, the floor from replica DEM runs (files written through the charging contract), the ensemble
// mean, and the one-step run's previous lines.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "stockline/core/charging_result.hpp"
#include "stockline/core/store.hpp"
#include "stockline/growth/validation.hpp"
#include "test_helpers.hpp"

using namespace stockline;
using namespace stockline::growth;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kA = 0.05, kB = 0.25;  // radial range of the hand-made lines [m]

// A constant gap c between two lines on [a, b] encloses V_n = pi c (b^2 - a^2) (Eq. 14-17; exact for a
// constant gap: the midpoint rule integrates 2 pi r exactly).
double gap_volume(double c) { return kPi * std::abs(c) * (kB * kB - kA * kA); }

CircleLine flat_line(double z, double mass = 0.0) {
  CircleLine l;
  for (int i = 0; i <= 40; ++i) l.r.push_back(kA + (kB - kA) * i / 40.0), l.z.push_back(z);
  l.mass_kg = mass;
  return l;
}

// A DEM run whose line after circle k is flat at heights[k], each circle charging `mass` at `rho`.
StockLineSet dem_run(const std::vector<double>& heights, double mass, double rho, const std::string& name) {
  StockLineSet s;
  s.kind = "charging";
  s.file = name;
  s.bulk_density = rho;
  const CircleLine i = flat_line(0.0);
  s.initial_r = i.r;
  s.initial_z = i.z;
  for (double h : heights) s.circles.push_back(flat_line(h, mass));
  return s;
}

// A DEM run of one case written through the charging contract (a 10 deg sector: masses x 36), flat lines at
// the given heights after each circle, each circle charging 1/36 kg at 500 kg/m^3.
void write_flat_charging(const fs::path& f, const std::vector<double>& h, double mass_kg = 1.0 / 36.0) {
  core::ChargingResultFile r;
  r.case_name = "synthetic";
  r.sector_deg = 10.0;
  r.bulk_density_kg_per_m3 = 500.0;
  const CircleLine i = flat_line(0.0);
  r.initial_r = i.r;
  r.initial_z = i.z;
  for (double z : h) {
    core::ChargingCircle c;
    const CircleLine l = flat_line(z);
    c.stock_line_r = l.r;
    c.stock_line_z = l.z;
    c.mass_charged_kg = mass_kg;
    r.circles.push_back(c);
  }
  core::H5Writer w(f);
  core::write_charging(w, r);
  w.commit();
}

StockLineSet model_run(const std::vector<double>& heights, double mass, double rho) {
  StockLineSet s = dem_run(heights, mass, rho, "model");
  s.kind = "growth";
  return s;
}

}  // namespace

TEST(Validation, FreeRunAndOneStepUnderBothReadingsOfV) {
  const double m = 2.0, rho = 500.0, V = m / rho;
  ValidationInputs in;
  in.order = {"self-adaption"};
  // DEM: 10, 20, 30 mm; free-run model: 12, 24, 36 mm (its error accumulates: 2, 4, 6 mm).
  in.reference_runs = {dem_run({0.010, 0.020, 0.030}, m, rho, "dem")};
  in.free_run["self-adaption"] = model_run({0.012, 0.024, 0.036}, m, rho);
  // One-step: each circle grown on the DEM's previous line, 2 mm too high every time (line k-1 + 12 mm).
  ModelRun os;
  os.model = "self-adaption";
  for (double prev : {0.0, 0.010, 0.020}) {
    CircleResult c;
    const CircleLine l = flat_line(prev + 0.012);
    c.line.r = l.r;
    c.line.z = l.z;
    c.mass_kg = m;
    c.negative_rise = prev > 0.015;
    os.circles.push_back(c);
  }
  in.one_step["self-adaption"] = os;
  const Validation v = validate(in);
  ASSERT_EQ(v.circles, 3u);
  EXPECT_EQ(v.volume_source, "dem");
  EXPECT_FALSE(v.floor.has_value());  // no replica: no floor is known
  const auto& mv = v.per_model.at("self-adaption");
  const auto free_c = mv.free_run.er(v.volume(VolumeReading::kCircle));
  const auto free_cum = mv.free_run.er(v.volume(VolumeReading::kCumulative));
  const auto one_c = mv.one_step->er(v.volume(VolumeReading::kCircle));
  const auto one_cum = mv.one_step->er(v.volume(VolumeReading::kCumulative));
  for (std::size_t k = 0; k < 3; ++k) {
    const double n = static_cast<double>(k + 1);
    EXPECT_NEAR(v.cumulative_volume[k], n * V, 1e-15);
    EXPECT_NEAR(free_c[k], gap_volume(0.002 * n) / V, 1e-9) << k;
    EXPECT_NEAR(free_cum[k], gap_volume(0.002 * n) / (n * V), 1e-9) << k;
    EXPECT_NEAR(one_c[k], gap_volume(0.002) / V, 1e-9) << k;
    EXPECT_NEAR(one_cum[k], gap_volume(0.002) / (n * V), 1e-9) << k;
    // Do-nothing: line k-1 against line k, 10 mm apart every circle.
    EXPECT_NEAR(v.do_nothing.er(v.charged_volume)[k], gap_volume(0.010) / V, 1e-9) << k;
    // The reference's apparent volume: its 10 mm rise over [a, b].
    EXPECT_NEAR(v.apparent_volume[k], gap_volume(0.010), 1e-12) << k;
  }
  EXPECT_EQ(mv.one_step_flags[0], 0);
  EXPECT_EQ(mv.one_step_flags[2], 1);  // negative rise flagged
}

TEST(Validation, FloorFromTwoSyntheticDemFiles) {
  const fs::path d = growth_test::temp_dir("floor");
  // Two DEM runs of one case written through the charging contract (a 10 deg sector: masses x 36).
  write_flat_charging(d / "a.h5", {0.010, 0.020});
  write_flat_charging(d / "b.h5", {0.013, 0.021});
  ValidationInputs in;
  in.order = {"one-line"};
  in.reference_runs = {read_charging_lines(d / "a.h5")};
  in.replica_runs = {read_charging_lines(d / "b.h5")};
  in.free_run["one-line"] = model_run({0.010, 0.020}, 1.0, 500.0);
  const Validation v = validate(in);
  ASSERT_TRUE(v.floor.has_value());
  EXPECT_EQ(v.floor->replicas, 1u);
  const double V = 1.0 / 500.0;  // the sector's mass scaled to the full ring
  EXPECT_NEAR(v.charged_volume[0], V, 1e-15);
  const auto fr = v.floor->free_run.er(v.charged_volume);
  EXPECT_NEAR(fr[0], gap_volume(0.003) / V, 1e-9);
  EXPECT_NEAR(fr[1], gap_volume(0.001) / V, 1e-9);
  // One-step floor: a's line 1 (10 mm) plus b's increment of circle 2 (8 mm) against a's 20 mm: 2 mm.
  const auto os = v.floor->one_step.er(v.charged_volume);
  EXPECT_NEAR(os[0], gap_volume(0.003) / V, 1e-9);
  EXPECT_NEAR(os[1], gap_volume(0.002) / V, 1e-9);
  // Against the cumulative volume.
  EXPECT_NEAR(v.floor->free_run.er(v.cumulative_volume)[1], gap_volume(0.001) / (2 * V), 1e-9);
  // Two reference runs and two replicas: ensembles of two, compared as means.
  in.reference_runs = {read_charging_lines(d / "a.h5"), read_charging_lines(d / "b.h5")};
  in.replica_runs = {read_charging_lines(d / "b.h5"), read_charging_lines(d / "a.h5")};
  const Validation e = validate(in);
  ASSERT_TRUE(e.floor.has_value());
  EXPECT_NEAR(e.floor->free_run.enclosed[0], 0.0, 1e-15);  // the same two runs: the means agree
  EXPECT_NEAR(e.reference[0].z[7], 0.0115, 1e-15);
  // One replica for a reference of two: it cannot form an ensemble, no floor, and a warning.
  in.replica_runs = {read_charging_lines(d / "b.h5")};
  const Validation w = validate(in);
  EXPECT_FALSE(w.floor.has_value());
  EXPECT_FALSE(w.warnings.empty());
  fs::remove_all(d);
}

// The reference of an ensemble is the mean of its runs' lines; the floor of an ensemble of two comes from a
// disjoint ensemble of two (the replicas), compared as means.
TEST(Validation, EnsembleReferenceIsTheMeanAndItsFloorComesFromADisjointEnsemble) {
  const fs::path d = growth_test::temp_dir("ensemble");
  write_flat_charging(d / "a.h5", {0.010, 0.020}, 1.0 / 36.0);
  write_flat_charging(d / "b.h5", {0.014, 0.022}, 3.0 / 36.0);
  write_flat_charging(d / "c.h5", {0.011, 0.019});
  write_flat_charging(d / "d.h5", {0.015, 0.025});
  ValidationInputs in;
  in.order = {"one-line"};
  in.reference_runs = {read_charging_lines(d / "a.h5"), read_charging_lines(d / "b.h5")};
  in.replica_runs = {read_charging_lines(d / "c.h5"), read_charging_lines(d / "d.h5")};
  in.free_run["one-line"] = model_run({0.012, 0.021}, 2.0, 500.0);
  const Validation v = validate(in);
  // The mean of two files: 12 and 21 mm; V the mean of the runs' volumes (1 and 3 kg over the ring).
  ASSERT_EQ(v.reference.size(), 2u);
  for (double z : v.reference[0].z) EXPECT_NEAR(z, 0.012, 1e-15);
  for (double z : v.reference[1].z) EXPECT_NEAR(z, 0.021, 1e-15);
  EXPECT_NEAR(v.charged_volume[0], 2.0 / 500.0, 1e-15);
  EXPECT_NEAR(v.per_model.at("one-line").free_run.enclosed[1], 0.0, 1e-15);
  ASSERT_TRUE(v.floor.has_value());
  EXPECT_EQ(v.floor->replicas, 1u);
  // Replica ensemble: 13 and 22 mm, 1 mm from the reference in both circles.
  EXPECT_NEAR(v.floor->free_run.enclosed[0], gap_volume(0.001), 1e-12);
  EXPECT_NEAR(v.floor->free_run.enclosed[1], gap_volume(0.001), 1e-12);
  // One-step: 12 + (22 - 13) = 21 mm against 21: no error; circle 1 from the initial line: 13 against 12.
  EXPECT_NEAR(v.floor->one_step.enclosed[0], gap_volume(0.001), 1e-12);
  EXPECT_NEAR(v.floor->one_step.enclosed[1], 0.0, 1e-12);
  EXPECT_FALSE(v.split_floor.has_value());  // not asked for
  fs::remove_all(d);
}

TEST(Validation, SplitFloorScalesHalfAgainstHalfToTwoEnsemblesOfTheFullSize) {
  EXPECT_NEAR(split_floor_scale(2), std::sqrt(0.5), 1e-15);  // 1 against 1 -> 2 against 2
  EXPECT_NEAR(split_floor_scale(3), 2.0 / 3.0, 1e-15);       // 1 against 2 -> 3 against 3
  EXPECT_NEAR(split_floor_scale(8), std::sqrt(0.5), 1e-15);  // 4 against 4 -> 8 against 8
  EXPECT_THROW(split_floor_scale(1), core::InputError);
  const fs::path d = growth_test::temp_dir("split");
  write_flat_charging(d / "a.h5", {0.010, 0.020});
  write_flat_charging(d / "b.h5", {0.014, 0.022});
  write_flat_charging(d / "c.h5", {0.011, 0.019});
  write_flat_charging(d / "d.h5", {0.015, 0.025});
  ValidationInputs in;
  in.order = {"one-line"};
  in.free_run["one-line"] = model_run({0.012, 0.021}, 1.0, 500.0);
  in.split_floor = true;
  // Two runs: one split, a against b (4 and 2 mm apart), scaled by sqrt(1/2).
  in.reference_runs = {read_charging_lines(d / "a.h5"), read_charging_lines(d / "b.h5")};
  Validation v = validate(in);
  ASSERT_TRUE(v.split_floor.has_value());
  EXPECT_FALSE(v.floor.has_value());
  EXPECT_EQ(v.split_floor->replicas, 1u);
  EXPECT_NEAR(v.split_floor->free_run.enclosed[0], std::sqrt(0.5) * gap_volume(0.004), 1e-12);
  EXPECT_NEAR(v.split_floor->free_run.enclosed[1], std::sqrt(0.5) * gap_volume(0.002), 1e-12);
  // One-step: a's 10 mm plus b's increment of 8 mm against a's 20 mm.
  EXPECT_NEAR(v.split_floor->one_step.enclosed[1], std::sqrt(0.5) * gap_volume(0.002), 1e-12);
  // Four runs: splits {a, b} | {c, d} (12 | 13 mm, 21 | 22 mm) and {b, c} | {d, a} (12.5 | 12.5 mm,
  // 20.5 | 22.5 mm); the mean over the two, scaled by sqrt((2/4) / (1/2 + 1/2)).
  in.reference_runs.push_back(read_charging_lines(d / "c.h5"));
  in.reference_runs.push_back(read_charging_lines(d / "d.h5"));
  v = validate(in);
  ASSERT_TRUE(v.split_floor.has_value());
  EXPECT_EQ(v.split_floor->replicas, 2u);
  EXPECT_NEAR(v.split_floor->scale, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(v.split_floor->free_run.enclosed[0], std::sqrt(0.5) * gap_volume(0.0005), 1e-12);
  EXPECT_NEAR(v.split_floor->free_run.enclosed[1], std::sqrt(0.5) * gap_volume(0.0015), 1e-12);
  // One-step: 0 + 13 against 12 and 0 + 12.5 against 12.5 (circle 1); 12 + 9 against 21 and 12.5 + 10
  // against 20.5 (circle 2).
  EXPECT_NEAR(v.split_floor->one_step.enclosed[0], std::sqrt(0.5) * gap_volume(0.0005), 1e-12);
  EXPECT_NEAR(v.split_floor->one_step.enclosed[1], std::sqrt(0.5) * gap_volume(0.001), 1e-12);
  ASSERT_EQ(v.split_floor->groups.size(), 2u);
  EXPECT_NE(v.split_floor->groups[1].find(" | "), std::string::npos);
  // One run: no split floor, and a warning says why.
  in.reference_runs = {read_charging_lines(d / "a.h5")};
  v = validate(in);
  EXPECT_FALSE(v.split_floor.has_value());
  EXPECT_FALSE(v.warnings.empty());
  fs::remove_all(d);
}

TEST(Validation, OneStepPreviousLinesAreTheReferencesShiftedByOneCircle) {
  const StockLineSet ref = dem_run({0.010, 0.020, 0.030}, 1.0, 500.0, "dem");
  const auto prev = one_step_previous(ref, 0.2765, 101);
  ASSERT_EQ(prev.size(), 3u);
  EXPECT_NEAR(prev[0].height_at(0.1), 0.0, 1e-15);
  EXPECT_NEAR(prev[1].height_at(0.1), 0.010, 1e-15);
  EXPECT_NEAR(prev[2].height_at(0.1), 0.020, 1e-15);
  EXPECT_NEAR(prev[2].r.back(), 0.2765, 1e-15);
}
