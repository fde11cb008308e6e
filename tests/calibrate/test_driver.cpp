// The calibration driver on the noisy analytic objective (no DEM).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>

#include "stockline/calibrate/analytic_objective.hpp"
#include "stockline/calibrate/config.hpp"
#include "stockline/calibrate/driver.hpp"
#include "stockline/core/errors.hpp"

namespace fs = std::filesystem;
using namespace stockline;
using namespace stockline::calibrate;

namespace {

fs::path tmpdir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("stockline_calib_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

// angle(eta_r) = 30 + 8 tanh((eta_r - 0.4) / 0.3) (+ noise); 34 deg at eta_r* = 0.4 + 0.3 atanh(0.5).
// mu_r moves the angle strongly, eta_r_wall hardly at all (0.05 deg across its whole range).
const char* kAnalytic = R"(kind = "calibration"
objective = "analytic"
target_angle_deg = 34.0
replicates = 4
seed = 1
[analytic]
base_deg = 30.0
noise_deg = 0.4
common_noise_deg = 0.4
[[analytic.parameter]]
name = "eta_r"
nominal = 0.32
gain_deg = 8.0
center = 0.4
width = 0.3
[[analytic.parameter]]
name = "eta_r_wall"
nominal = 0.64
gain_deg = 0.05
center = 0.5
width = 0.3
[[analytic.parameter]]
name = "mu_r"
nominal = 0.35
gain_deg = 6.0
center = 0.35
width = 0.2
)";

const double kEtaStar = 0.4 + 0.3 * std::atanh(0.5);

CalibrationProblem problem(const std::string& extra, const std::vector<std::string>& sets = {}) {
  auto cfg = core::Config::parse(std::string(kAnalytic) + extra, "test.toml");
  for (const auto& s : sets) cfg.set(s);
  auto root = cfg.root();
  root.string("kind", "kind");
  return parse_calibration(root);
}

core::Provenance prov() { return {"test", "test.toml", "", 1}; }

// Counts the replicate runs of a wrapped objective; throws Interrupted after `kill_after` runs (a kill).
class Counting final : public Objective {
 public:
  explicit Counting(const Objective& o, int kill_after = -1) : o_(o), kill_after_(kill_after) {}
  std::string name() const override { return o_.name(); }
  const std::vector<ParameterSpec>& parameters() const override { return o_.parameters(); }
  ReplicateResult run(std::span<const double> v, std::uint64_t seed) const override {
    const int k = calls_.fetch_add(1);
    if (kill_after_ >= 0 && k >= kill_after_) throw Interrupted("simulated kill");
    return o_.run(v, seed);
  }
  std::vector<std::pair<std::string, std::string>> signature() const override { return o_.signature(); }
  int calls() const { return calls_.load(); }

 private:
  const Objective& o_;
  int kill_after_;
  mutable std::atomic<int> calls_{0};
};

}  // namespace

TEST(CalibrateDriver, ConvergesToKnownAnswerWithinNoise) {
  // Three independent seed sets: each must land on eta_r* within its own stated uncertainty (3 sigma).
  for (int base : {1, 101, 201}) {
    auto p = problem("", {"seed=" + std::to_string(base), "recheck_seed=" + std::to_string(base + 50)});
    const fs::path h = tmpdir() / ("converge_" + std::to_string(base) + ".h5");
    fs::remove(h);
    Driver d(*p.objective, p.settings, h, prov());
    const Summary s = d.run();
    ASSERT_EQ(s.status, "converged") << s.message;
    ASSERT_EQ(s.value.size(), 1u);
    ASSERT_TRUE(std::isfinite(s.uncertainty[0]));
    EXPECT_GT(s.uncertainty[0], 0.0);
    EXPECT_LT(s.uncertainty[0], 0.05) << s.message;  // noise 0.4/sqrt(4) deg over a slope of ~20 deg per unit
    EXPECT_NEAR(s.value[0], kEtaStar, 3.0 * s.uncertainty[0]) << s.message;
    EXPECT_TRUE(s.recheck_agrees) << s.message;
    // The scan identified eta_r and the target was reached within the noise floor in few evaluations.
    ASSERT_FALSE(s.scan.empty());
    EXPECT_TRUE(s.scan[0].identifiable);
    EXPECT_GT(s.evaluations_to_target, 0);
    EXPECT_LE(s.evaluations_to_target, 12) << s.message;
    EXPECT_NEAR(s.best_mean_deg, 34.0, s.noise_floor_deg * 1.0001) << s.message;
    // Common random numbers: every scan/optimise evaluation used the same seeds; the re-check others.
    for (const auto& e : d.history().evaluations()) {
      if (e.phase == kPhaseRecheck)
        EXPECT_NE(e.seeds, p.settings.seeds);
      else
        EXPECT_EQ(e.seeds, p.settings.seeds);
    }
  }
}

TEST(CalibrateDriver, EveryAlgorithmConvergesWithoutScanStart) {
  // Without the scan's interpolated start NLopt does the work from eta_r = 0.32.
  for (const char* alg : {"LN_BOBYQA", "LN_COBYLA", "LN_SBPLX", "GN_DIRECT_L"}) {
    auto p = problem("", {std::string("optimizer.algorithm=\"") + alg + "\"",
                          "optimizer.start_from_scan=false", "optimizer.max_evaluations=40"});
    const fs::path h = tmpdir() / (std::string("alg_") + alg + ".h5");
    fs::remove(h);
    Driver d(*p.objective, p.settings, h, prov());
    const Summary s = d.run();
    EXPECT_NE(s.status, "failed") << alg << ": " << s.message;
    ASSERT_EQ(s.value.size(), 1u) << alg;
    EXPECT_NEAR(s.best_mean_deg, 34.0, 3.0 * s.noise_floor_deg) << alg << ": " << s.message;
    EXPECT_NEAR(s.value[0], kEtaStar, 3.0 * s.uncertainty[0] + 0.02) << alg << ": " << s.message;
  }
}

TEST(CalibrateDriver, ResumesAfterKillWithoutRerunningFinishedEvaluations) {
  for (const char* alg : {"LN_BOBYQA", "LN_COBYLA", "LN_SBPLX", "GN_DIRECT_L"}) {
    // Tight stop so the optimiser takes several steps (the sequence of requested points must repeat).
    const std::vector<std::string> sets = {std::string("optimizer.algorithm=\"") + alg + "\"",
                                           "optimizer.start_from_scan=false",
                                           "optimizer.stop_within_noise=0.2", "optimizer.max_evaluations=15"};
    auto p = problem("", sets);
    const fs::path ref = tmpdir() / (std::string("ref_") + alg + ".h5");
    fs::remove(ref);
    Counting c_ref(*p.objective);
    Driver d_ref(c_ref, p.settings, ref, prov());
    const Summary s_ref = d_ref.run();
    const auto& href = d_ref.history().evaluations();
    const int R = static_cast<int>(p.settings.seeds.size());
    ASSERT_GE(href.size(), 6u) << alg;
    for (int k : {1, 3, static_cast<int>(href.size()) - 2}) {
      const fs::path h = tmpdir() / (std::string("kill_") + alg + "_" + std::to_string(k) + ".h5");
      fs::remove(h);
      {
        Counting killer(*p.objective, k * R);  // dies in the (k+1)-th evaluation
        Driver d(killer, p.settings, h, prov());
        EXPECT_THROW(d.run(), Interrupted);
      }
      ASSERT_TRUE(fs::exists(h));
      Counting c(*p.objective);
      Driver d(c, p.settings, h, prov());
      ASSERT_EQ(d.history().evaluations().size(), static_cast<std::size_t>(k)) << alg;
      const Summary s = d.run();
      // Only the missing evaluations were run, and the outcome equals the uninterrupted run.
      EXPECT_EQ(s.evaluations_run, static_cast<int>(href.size()) - k) << alg << " k=" << k;
      EXPECT_EQ(c.calls() + k * R, c_ref.calls()) << alg << " k=" << k;
      EXPECT_EQ(s.evaluations_total, s_ref.evaluations_total) << alg;
      ASSERT_EQ(d.history().evaluations().size(), href.size()) << alg;
      for (std::size_t i = 0; i < href.size(); ++i) {
        EXPECT_EQ(d.history().evaluations()[i].values, href[i].values) << alg << " evaluation " << i;
        EXPECT_EQ(d.history().evaluations()[i].angle_deg, href[i].angle_deg) << alg << " evaluation " << i;
      }
      ASSERT_EQ(s.value.size(), 1u);
      EXPECT_EQ(s.value[0], s_ref.value[0]) << alg;
      EXPECT_EQ(s.uncertainty[0], s_ref.uncertainty[0]) << alg;
      EXPECT_EQ(s.nlopt_result, s_ref.nlopt_result) << alg;
    }
    // A finished calibration rerun runs nothing at all.
    Counting again(*p.objective);
    Driver d2(again, p.settings, ref, prov());
    const Summary s2 = d2.run();
    EXPECT_EQ(again.calls(), 0) << alg;
    EXPECT_EQ(s2.value[0], s_ref.value[0]) << alg;
  }
}

TEST(CalibrateDriver, HistoryRoundTripIsBitExact) {
  auto p = problem("");
  const fs::path h = tmpdir() / "roundtrip.h5";
  fs::remove(h);
  Driver d(*p.objective, p.settings, h, prov());
  d.run();
  const History back = History::load(h);
  ASSERT_EQ(back.evaluations().size(), d.history().evaluations().size());
  for (std::size_t i = 0; i < back.evaluations().size(); ++i) {
    const auto& a = back.evaluations()[i];
    const auto& b = d.history().evaluations()[i];
    EXPECT_EQ(a.phase, b.phase);
    EXPECT_EQ(a.values, b.values);
    EXPECT_EQ(a.seeds, b.seeds);
    EXPECT_EQ(a.angle_deg, b.angle_deg);
    EXPECT_EQ(a.status, b.status);
  }
}

TEST(CalibrateDriver, HistoryOfAnotherSetupIsNotResumed) {
  auto p = problem("");
  const fs::path h = tmpdir() / "other.h5";
  fs::remove(h);
  Driver(*p.objective, p.settings, h, prov()).run();
  auto q = problem("", {"analytic.base_deg=31.0"});
  try {
    Driver d(*q.objective, q.settings, h, prov());
    FAIL() << "resumed a history of another set-up";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("analytic.base_deg"), std::string::npos) << e.what();
  }
}

TEST(CalibrateDriver, NotIdentifiableStopsAndNamesTheParameterThatIs) {
  auto p = problem("", {"calibrate=[\"eta_r_wall\"]"});
  const fs::path h = tmpdir() / "notid.h5";
  fs::remove(h);
  Driver d(*p.objective, p.settings, h, prov());
  const Summary s = d.run();
  EXPECT_EQ(s.status, "not_identifiable") << s.message;
  // Both other candidates are identifiable; eta_r moves the angle most over its bounds (about 15 deg vs 11).
  EXPECT_EQ(s.suggestion, "eta_r") << s.message;
  EXPECT_NE(s.message.find("eta_r_wall is not identifiable"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("--force"), std::string::npos) << s.message;
  for (const auto& e : d.history().evaluations()) EXPECT_NE(e.phase, kPhaseOptimise);
  // Both other candidates were scanned and found identifiable.
  int identifiable = 0;
  for (const auto& l : s.scan)
    if (!l.calibrated && l.identifiable) ++identifiable;
  EXPECT_EQ(identifiable, 2);

  // --force optimises anyway (and says the answer is set by the noise).
  auto f = problem("", {"calibrate=[\"eta_r_wall\"]"});
  f.settings.force = true;
  const fs::path h2 = tmpdir() / "notid_force.h5";
  fs::remove(h2);
  const Summary s2 = Driver(*f.objective, f.settings, h2, prov()).run();
  EXPECT_NE(s2.status, "not_identifiable");
  EXPECT_NE(s2.message.find("--force"), std::string::npos) << s2.message;
}

// Identifiable but out of reach: eta_r in [0.05, 0.25] gives 23.4-26.3 deg (noise-free), so a 30 deg target
// is ~3.7 deg beyond the scan, far more than the noise floor. The run stops after the scans and names mu_r,
// whose line from the start point (25.3 deg at eta_r = 0.2) spans ~19.9-31.2 deg and so reaches 30.
TEST(CalibrateDriver, TargetOutOfReachStopsAndNamesTheParameterThatReachesIt) {
  const std::vector<std::string> sets{"target_angle_deg=30.0", "parameter.eta_r.lower=0.05",
                                      "parameter.eta_r.upper=0.25", "parameter.eta_r.start=0.2"};
  auto p = problem("", sets);
  const fs::path h = tmpdir() / "reach.h5";
  fs::remove(h);
  Driver d(*p.objective, p.settings, h, prov());
  const Summary s = d.run();
  EXPECT_EQ(s.status, "out_of_reach") << s.message;
  EXPECT_EQ(s.suggestion, "mu_r") << s.message;
  ASSERT_FALSE(s.scan.empty());
  EXPECT_TRUE(s.scan[0].identifiable);
  EXPECT_LT(*std::max_element(s.scan[0].angle_deg.begin(), s.scan[0].angle_deg.end()),
            30.0 - s.noise_floor_deg);
  EXPECT_NE(s.message.find("out of its reach"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("reaches the target"), std::string::npos) << s.message;
  for (const auto& e : d.history().evaluations()) EXPECT_NE(e.phase, kPhaseOptimise);

  // In reach (the default bounds): no such stop.
  auto q = problem("", {"target_angle_deg=30.0"});
  const fs::path h1 = tmpdir() / "reach_ok.h5";
  fs::remove(h1);
  EXPECT_EQ(Driver(*q.objective, q.settings, h1, prov()).run().status, "converged");

  // --force optimises anyway; the optimum then sits on the upper bound and the target is not reached.
  auto f = problem("", sets);
  f.settings.force = true;
  const fs::path h2 = tmpdir() / "reach_force.h5";
  fs::remove(h2);
  const Summary s2 = Driver(*f.objective, f.settings, h2, prov()).run();
  EXPECT_EQ(s2.status, "not_reached") << s2.message;
  ASSERT_EQ(s2.value.size(), 1u);
  EXPECT_GT(s2.value[0], 0.2);
}

TEST(CalibrateDriver, IdentifiableParameterIsNotFlagged) {
  // The reverse check: with the same noise, eta_r (8 deg effect) passes.
  auto p = problem("");
  const fs::path h = tmpdir() / "id.h5";
  fs::remove(h);
  const Summary s = Driver(*p.objective, p.settings, h, prov()).run();
  ASSERT_FALSE(s.scan.empty());
  EXPECT_TRUE(s.scan[0].identifiable);
  EXPECT_GT(s.scan[0].effect_deg, 10.0);
  EXPECT_TRUE(s.suggestion.empty());
}

TEST(CalibrateDriver, FailedRunsBecomePenaltiesNotAborts) {
  // Replicates fail for eta_r >= 0.9 (the scan's upper bound is 1.0): recorded, penalised, calibration goes
  // on.
  std::string text = kAnalytic;
  const std::string anchor = "name = \"eta_r\"\nnominal = 0.32\n";
  text.replace(text.find(anchor), anchor.size(), anchor + "fail_interval = [0.9, 1.0]\n");
  auto cfg = core::Config::parse(text, "test.toml");
  auto root = cfg.root();
  root.string("kind", "kind");
  auto p = parse_calibration(root);
  const fs::path h = tmpdir() / "fail.h5";
  fs::remove(h);
  Driver d(*p.objective, p.settings, h, prov());
  const Summary s = d.run();
  EXPECT_GE(s.failed_evaluations, 1);
  EXPECT_EQ(s.status, "converged") << s.message;
  EXPECT_NEAR(s.value[0], kEtaStar, 3.0 * s.uncertainty[0]);
  bool found = false;
  for (const auto& e : d.history().evaluations())
    if (!e.ok()) {
      found = true;
      EXPECT_NE(e.messages[0].find("failure interval"), std::string::npos) << e.messages[0];
    }
  EXPECT_TRUE(found);
}

TEST(CalibrateDriver, ObjectiveExceptionsArePenaltiesInsideNlopt) {
  class Throwing final : public Objective {
   public:
    explicit Throwing(const Objective& o) : o_(o) {}
    std::string name() const override { return o_.name(); }
    const std::vector<ParameterSpec>& parameters() const override { return o_.parameters(); }
    ReplicateResult run(std::span<const double> v, std::uint64_t seed) const override {
      if (v[0] >= 0.40 && v[0] <= 0.45) throw std::runtime_error("engine exploded");
      return o_.run(v, seed);
    }
    std::vector<std::pair<std::string, std::string>> signature() const override { return o_.signature(); }

   private:
    const Objective& o_;
  };
  // From eta_r = 0.32 with a first step of 0.1, NLopt's second point is 0.42: inside the throwing region.
  auto p = problem(
      "", {"optimizer.start_from_scan=false", "optimizer.max_evaluations=20", "optimizer.initial_step=0.1"});
  Throwing t(*p.objective);
  const fs::path h = tmpdir() / "throw.h5";
  fs::remove(h);
  Driver d(t, p.settings, h, prov());
  Summary s;
  ASSERT_NO_THROW(s = d.run());
  EXPECT_NE(s.status, "failed") << s.message;
  bool seen = false;
  for (const auto& e : d.history().evaluations())
    if (!e.ok() && e.phase == kPhaseOptimise)
      seen = seen || e.messages[0].find("engine exploded") != std::string::npos;
  EXPECT_TRUE(seen) << "no optimise evaluation hit the throwing region";
  EXPECT_NEAR(s.value[0], kEtaStar, 3.0 * s.uncertainty[0]) << s.message;
}

TEST(CalibrateConfig, BadInputIsRefusedBeforeAnySimulation) {
  struct Case {
    std::string extra;
    std::vector<std::string> sets;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"", {"parameter.eta_r.lower=0.9", "parameter.eta_r.upper=0.1"}, "bounds reversed"},
      {"", {"target_angle_deg=95.0"}, "target_angle_deg"},
      {"", {"optimizer.algorithm=\"LN_NELDERMEAD_X\""}, "LN_BOBYQA"},
      {"", {"calibrate=[\"eta_rr\"]"}, "did you mean \"eta_r\""},
      {"", {"optimizer.max_evaluations=0"}, "max_evaluations"},
      {"[optimizer]\nmax_evaluations = 0\n", {}, "test.toml:29"},
      {"", {"calibrate=[\"eta_r\", \"mu_rr\"]"}, "did you mean \"mu_r\""},
      {"", {"parameter.eta_r.start=2.0"}, "start"},
      {"", {"recheck_seed=3"}, "fresh seeds"},
      {"", {"scan.candidates=[\"mu_q\"]"}, "unknown parameter 'mu_q'"},
  };
  for (const auto& c : cases) {
    try {
      problem(c.extra, c.sets);
      ADD_FAILURE() << "accepted: " << c.extra << (c.sets.empty() ? "" : c.sets[0]);
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.sets.empty() ? "test.toml" : "--set"), std::string::npos)
          << e.what();
    }
  }
  // The driver's own checks (settings built in code).
  auto p = problem("");
  Counting c(*p.objective);
  Settings s = p.settings;
  s.free[0].lower = 0.8, s.free[0].upper = 0.2;
  EXPECT_THROW(Driver(c, s, tmpdir() / "bad1.h5", prov()).run(), core::InputError);
  s = p.settings;
  s.target_deg = 91.0;
  EXPECT_THROW(Driver(c, s, tmpdir() / "bad2.h5", prov()).run(), core::InputError);
  s = p.settings;
  s.algorithm = "GN_NOPE";
  EXPECT_THROW(Driver(c, s, tmpdir() / "bad3.h5", prov()).run(), core::InputError);
  s = p.settings;
  s.max_evaluations = 0;
  EXPECT_THROW(Driver(c, s, tmpdir() / "bad4.h5", prov()).run(), core::InputError);
  EXPECT_EQ(c.calls(), 0);
  EXPECT_FALSE(fs::exists(tmpdir() / "bad1.h5"));
}
