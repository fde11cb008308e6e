// The design module in-process: the variable map keeps every program ordered and in its bounds, the relaxed
// circles conserve mass, the objective is Eq. 14-17, recovery of a known four-ring program, identifiability,
// determinism and resuming a killed design from its history.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "design_test_util.hpp"
#include "stockline/design/designer.hpp"
#include "stockline/design/problem.hpp"
#include "stockline/growth/volume_error.hpp"

using namespace stockline;
using namespace stockline::design;
using namespace design_test;

namespace {

const fs::path& known_target() {
  static const fs::path f = [] {
    const fs::path p = temp_dir("lib") / "known-4-rings.h5";
    write_growth_file(p, known_rings());
    return p;
  }();
  return f;
}

Program known_program() { return {{37.0, 3, 0.25}, {33.0, 3, 0.25}, {29.0, 2, 0.25}, {25.0, 2, 0.25}}; }

}  // namespace

TEST(DesignMap, EveryPointOfTheCubeIsAnOrderedProgramInsideItsBounds) {
  for (const std::string order : {"descending", "ascending"}) {
    const DesignConfig cfg = parse(
        design_config(known_target(), "rings = 4\norder = \"" + order +
                                          "\"\nmin_angle_step_deg = 2.0\nchute_angle_deg = [20.0, 38.0]\n"
                                          "circles = [1, 5]\nmass_per_circle_bounds_kg = [0.1, 0.4]\n"));
    Problem p(cfg, 4);
    ASSERT_EQ(p.dimension(), 12u);  // 4 angles, 4 relaxed circles, 4 masses
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int trial = 0; trial < 2000; ++trial) {
      std::vector<double> x(12);
      for (auto& v : x) v = trial == 0 ? 0.0 : trial == 1 ? 1.0 : u(rng);
      const Program prog = p.program(x);
      for (std::size_t k = 0; k < 4; ++k) {
        EXPECT_GE(prog[k].chute_angle_deg, 20.0 - 1e-12);
        EXPECT_LE(prog[k].chute_angle_deg, 38.0 + 1e-12);
        EXPECT_GE(prog[k].circles, 1.0);
        EXPECT_LE(prog[k].circles, 5.0);
        EXPECT_GE(prog[k].mass_per_circle_kg, 0.1);
        EXPECT_LE(prog[k].mass_per_circle_kg, 0.4);
        if (k > 0) {
          const double step = order == "descending" ? prog[k - 1].chute_angle_deg - prog[k].chute_angle_deg
                                                    : prog[k].chute_angle_deg - prog[k - 1].chute_angle_deg;
          EXPECT_GE(step, 2.0 - 1e-9) << order << " trial " << trial;
        }
      }
    }
  }
}

TEST(DesignMap, RelaxedCirclesChargeTheirMassAsAPartialLastCircle) {
  const Program p{{36.0, 2.4, 0.25}, {30.0, 1.0, 0.3}};
  const auto circles = expand(p);
  ASSERT_EQ(circles.size(), 4u);  // 2 whole + 1 partial, then 1
  double m0 = 0.0, m1 = 0.0;
  for (const auto& c : circles) (c.ring == 0 ? m0 : m1) += c.mass_kg;
  EXPECT_NEAR(m0, 2.4 * 0.25, 1e-12);
  EXPECT_NEAR(m1, 0.3, 1e-12);
  EXPECT_NEAR(circles[2].mass_kg, 0.4 * 0.25, 1e-12);
}

TEST(DesignMap, BatchModeSplitsTheBatchEvenly) {
  const DesignConfig cfg = parse(design_config(
      known_target(), "rings = 2\nchute_angle_deg = [25.0, 37.0]\ncircles = [1, 6]\nbatch_mass_kg = 2.5\n"));
  Problem p(cfg, 2);
  const Program prog = p.program({0.3, 0.7, 0.2, 0.9});
  double total = 0.0;
  for (const auto& c : expand(prog)) total += c.mass_kg;
  EXPECT_NEAR(total, 2.5, 1e-12);
}

TEST(DesignObjective, IsZeroForTheTargetsOwnProgramAndEq14To17Otherwise) {
  const DesignConfig cfg = parse(design_config(known_target()));
  Problem p(cfg, 4);
  const Evaluation own = p.evaluate(known_program());
  ASSERT_EQ(own.status, EvalStatus::kOk) << own.message;
  EXPECT_LT(own.measure, 1e-9);  // the same model on the same nodes
  EXPECT_LT(own.error, 1e-12);   // and the mean square NLopt minimises
  // A different program: the error equals Eq. 14-17 between the lines over the target's volume, computed
  // here independently from the growth library's volume_ratio_error.
  Program other = known_program();
  other[1].chute_angle_deg = 31.0;
  const Evaluation e = p.evaluate(other, true);
  ASSERT_EQ(e.status, EvalStatus::kOk);
  const auto& fin = e.run.circles.back().line;
  const auto target = growth::read_growth_models(known_target()).at("self-adaption");
  const auto& t = target.circles.back();
  const double v_target = 10 * 0.25 / 600.0;  // 10 circles of 0.25 kg at 600 kg/m^3
  const auto ref = growth::volume_ratio_error(t.r, t.z, fin.r, fin.z, v_target);
  EXPECT_GT(e.measure, 0.01);
  EXPECT_NEAR(e.measure, ref.er, 2e-3 * ref.er);  // the target volume is the line's (1e-6 mass balance)
}

TEST(DesignObjective, AProgramThatThrowsTheStreamOntoTheWallIsInfeasible) {
  const DesignConfig cfg = parse(design_config(known_target()));
  Problem p(cfg, 1, {3});
  const Evaluation e = p.evaluate(Program{{45.0, 3, 0.25}});
  EXPECT_EQ(e.status, EvalStatus::kFailed);
  EXPECT_GE(e.error, kFailedPenalty);
  EXPECT_NE(e.message.find("throat wall"), std::string::npos) << e.message;
}

TEST(DesignRecovery, FindsAProgramWithin1PercentOfAKnownFourRingProfile) {
  const DesignConfig cfg = parse(design_config(known_target()));
  const DesignResult r = run_design(cfg);
  ASSERT_EQ(r.status, "converged") << r.message;
  EXPECT_LT(r.best_error, 0.01);
  // Independent check: the best program rerun by the growth model, Eq. 14-18 against the target's line.
  Problem p(cfg, 4);
  const Evaluation e = p.evaluate(r.best, true);
  const auto target = growth::read_growth_models(known_target()).at("self-adaption");
  const auto& t = target.circles.back();
  const auto& fin = e.run.circles.back().line;
  const auto ref = growth::volume_ratio_error(t.r, t.z, fin.r, fin.z, 10 * 0.25 / 600.0);
  EXPECT_LT(ref.er, 0.01 * 1.002);
  // The verdict on uniqueness is consistent with what was found: a unique answer is the original program;
  // otherwise at least two distinct programs lie within the tolerance, each verified here.
  const IdentifiabilitySpec& id = cfg.identifiability;
  auto same_as_known = [&](const Program& q) {
    if (q.size() != 4) return false;
    for (std::size_t k = 0; k < 4; ++k)
      if (std::abs(q[k].circles - known_program()[k].circles) > 1e-9 ||
          std::abs(q[k].chute_angle_deg - known_program()[k].chute_angle_deg) > id.angle_resolution_deg)
        return false;
    return true;
  };
  if (r.identifiability.unique) {
    EXPECT_TRUE(same_as_known(r.best)) << describe(r.best);
  } else {
    EXPECT_GE(r.identifiability.distinct, 2);
    int checked = 0;
    for (const auto& c : r.candidates) {
      if (c.cluster < 0) continue;
      const Evaluation ce = p.evaluate(c.program);
      EXPECT_LE(ce.measure, r.best_error + id.tolerance + 1e-12) << describe(c.program);
      ++checked;
    }
    EXPECT_GE(checked, 2);
  }
}

TEST(DesignRecovery, SameSeedSameResultAndAKilledDesignResumesFromItsHistory) {
  const DesignConfig cfg = parse(design_config(
      known_target(),
      "rings = 3\nchute_angle_deg = [22.0, 38.0]\ncircles = [1, 4]\nmass_per_circle_kg = 0.25\n",
      "[optimizer]\nstarts = 3\nlocal_evaluations = 60\npolish = 2\n"));
  const DesignResult a = run_design(cfg);
  const DesignResult b = run_design(cfg);
  ASSERT_EQ(a.history.records.size(), b.history.records.size());
  for (std::size_t i = 0; i < a.history.records.size(); ++i)
    ASSERT_EQ(a.history.records[i].error, b.history.records[i].error) << "evaluation " << i;
  ASSERT_EQ(describe(a.best), describe(b.best));

  const fs::path h = temp_dir("lib") / "killed.h5";
  fs::remove(h);
  DesignOptions opt;
  opt.history_file = h;
  opt.signature = {{"test", "resume"}};
  const std::size_t kill_at = a.history.records.size() / 2;
  opt.on_evaluation = [&](std::size_t n) {
    if (n == kill_at) throw std::runtime_error("simulated kill");
  };
  EXPECT_THROW(run_design(cfg, opt), std::runtime_error);
  ASSERT_TRUE(fs::exists(h)) << "no history was saved before the kill";
  const History saved = History::load(h);
  EXPECT_GT(saved.records.size(), 0u);
  EXPECT_LT(saved.records.size(), kill_at);
  opt.on_evaluation = {};
  const DesignResult c = run_design(cfg, opt);
  EXPECT_EQ(c.replayed, saved.records.size());
  EXPECT_EQ(c.evaluations + c.replayed, a.history.records.size());
  EXPECT_EQ(describe(c.best), describe(a.best));
  EXPECT_EQ(c.best_error, a.best_error);

  // A history of another set-up is refused.
  opt.signature = {{"test", "other"}};
  EXPECT_THROW(run_design(cfg, opt), core::InputError);
}

TEST(DesignIdentifiability, OneRingOfFixedCirclesAtOneAngleIsUnique) {
  // One ring, three circles, the angle the only free variable: the profile fixes it.
  const fs::path t = temp_dir("lib") / "one-ring.h5";
  write_growth_file(t,
                    "[[charging.rings]]\nchute_angle_deg = 32.0\ncircles = 3\nmass_per_circle_kg = 0.25\n");
  const DesignConfig cfg = parse(design_config(
      t, "rings = 1\nchute_angle_deg = [20.0, 38.0]\ncircles = [3, 3]\nmass_per_circle_kg = 0.25\n",
      "[optimizer]\nstarts = 3\nlocal_evaluations = 60\n"));
  const DesignResult r = run_design(cfg);
  ASSERT_EQ(r.status, "converged") << r.message;
  EXPECT_TRUE(r.identifiability.unique) << r.identifiability.summary;
  EXPECT_NEAR(r.best[0].chute_angle_deg, 32.0, 0.05);
}

namespace {
// A DEM-style `charging` file (a 90 deg sector, its masses a quarter of the ring's) holding the one-ring
// program's model lines as its stock lines.
fs::path charging_from_growth(const fs::path& growth_file) {
  const fs::path out = growth_file.parent_path() / (growth_file.stem().string() + "-charging.h5");
  core::H5Reader m(growth_file);
  core::H5Writer w(out);
  w.attr("/", "kind", std::string("charging"));
  w.attr("/", "sector_deg", 90.0);
  w.attr("/", "bulk_density_kg_per_m3", 600.0);
  w.write("/initial/stock_line_r", m.doubles("/initial/stock_line_r"), "m");
  w.write("/initial/stock_line_z", m.doubles("/initial/stock_line_z"), "m");
  for (const auto& c : m.list("/models/self-adaption/circles")) {
    const std::string b = "/models/self-adaption/circles/" + c + "/";
    w.write("/circles/" + c + "/stock_line_r", m.doubles(b + "stock_line_r"), "m");
    w.write("/circles/" + c + "/stock_line_z", m.doubles(b + "stock_line_z"), "m");
    w.write_scalar("/circles/" + c + "/mass_charged", 0.25 / 4.0, "kg");
  }
  w.commit();
  return out;
}
}  // namespace

TEST(DesignTargets, AThicknessProfileFromADemChargingFileIsRecoveredByEveryStrategy) {
  const fs::path g = temp_dir("lib") / "one-ring-b.h5";
  write_growth_file(g,
                    "[[charging.rings]]\nchute_angle_deg = 32.0\ncircles = 3\nmass_per_circle_kg = 0.25\n");
  const fs::path c = charging_from_growth(g);
  const std::string target = "source = \"charging\"\nprofile = \"thickness\"\n";
  const std::string program =
      "rings = 1\nchute_angle_deg = [20.0, 38.0]\ncircles = [2, 4]\nmass_per_circle_kg = 0.25\n";
  for (const std::string opt : {"[optimizer]\nstarts = 3\nlocal_evaluations = 60\n",
                                "[optimizer]\nintegers = \"enumerate\"\nlocal_evaluations = 60\n",
                                "[optimizer]\nglobal = \"GN_DIRECT_L\"\nglobal_evaluations = 80\nstarts = "
                                "2\nlocal_evaluations = 60\n",
                                "[optimizer]\nglobal = \"GN_CRS2_LM\"\nglobal_evaluations = 80\nstarts = "
                                "2\nlocal_evaluations = 60\n"}) {
    std::string text = design_config(c, program, opt);
    text.replace(text.find("source = \"growth\"\n"), 18, target);
    const DesignConfig cfg = parse(text);
    const DesignResult r = run_design(cfg);
    ASSERT_EQ(r.status, "converged") << opt << r.message;
    EXPECT_LT(r.best_error, 0.01) << opt;
    ASSERT_EQ(r.best.size(), 1u);
    EXPECT_EQ(r.best[0].circles, 3.0) << opt;
    EXPECT_NEAR(r.best[0].chute_angle_deg, 32.0, 0.1) << opt;
  }
}
