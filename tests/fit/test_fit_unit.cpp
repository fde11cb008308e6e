// fit/ unit tests: statistics helpers, terms, identifiability, bad inputs (CSV and HDF5), the angle-law
// writer round trip (through growth/'s reader when it is built), robust loss and weights.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "stockline/core/config.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/store.hpp"
#include "stockline/fit/angle_law.hpp"
#include "stockline/fit/models.hpp"
#include "stockline/fit/refit.hpp"
#include "stockline/fit/stats.hpp"
#include "stockline/fit/synthetic.hpp"
#if STOCKLINE_HAVE_GROWTH
#include "stockline/growth/angle_laws.hpp"
#endif

namespace fs = std::filesystem;
using namespace stockline;
using namespace stockline::fit;

namespace {

fs::path tmpdir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("stockline_fit_unit_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

fs::path write_file(const std::string& name, const std::string& text) {
  const fs::path p = tmpdir() / name;
  std::ofstream(p) << text;
  return p;
}

// The message of the InputError thrown by f (empty if none).
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

const RefitOptions& default_options() {
  static const RefitOptions o;
  return o;
}

const char* kHeader = "case,phi0_deg,theta_ch_deg,depth_m,h_m,phi_in_deg,phi_out_deg\n";

// A CSV of n_cases synthetic cases at the given (phi0, theta) pairs, 6 points each, exact Eq. 9 curves.
std::string csv_cases(const std::vector<std::pair<double, double>>& pt, int points = 6) {
  std::ostringstream s;
  s << kHeader;
  int k = 0;
  for (auto [phi0, th] : pt) {
    ++k;
    for (int i = 1; i <= points; ++i) {
      const double h = 0.1 * i;
      s << "C" << k << "," << phi0 << "," << th << ",1.8," << h << ","
        << (-50 * h * h + 80 * h + 0.01 * k * i * i) << "," << (-20 * h * h + 45 * h + 0.01 * k * i) << "\n";
    }
  }
  return s.str();
}

}  // namespace

TEST(Stats, StudentTQuantilesMatchTables) {
  // Standard tables: t_{0.975, 13} = 2.160369, t_{0.975, 1} = 12.7062, t_{0.95, 5} = 2.015048.
  EXPECT_NEAR(student_t_quantile(0.975, 13), 2.160369, 1e-6);
  EXPECT_NEAR(student_t_quantile(0.975, 1), 12.706205, 1e-5);
  EXPECT_NEAR(student_t_quantile(0.95, 5), 2.015048, 1e-6);
  EXPECT_NEAR(student_t_quantile(0.5, 7), 0.0, 1e-6);
  EXPECT_NEAR(student_t_cdf(-2.160369, 13), 0.025, 1e-7);
}

TEST(Stats, RSquaredIsAboutTheMeanAndCanBeNegative) {
  const std::vector<double> y = {1, 2, 3}, good = {1, 2, 3}, flat = {2, 2, 2}, bad = {3, 2, 1};
  EXPECT_DOUBLE_EQ(r_squared(y, good), 1.0);
  EXPECT_DOUBLE_EQ(r_squared(y, flat), 0.0);
  EXPECT_DOUBLE_EQ(r_squared(y, bad), 1.0 - 8.0 / 2.0);
  const std::vector<double> w = {1, 1, 2};  // weighted mean 2.25
  EXPECT_NEAR(r_squared(y, flat, w), 1.0 - (1 + 0 + 2 * 1) / (1.5625 + 0.0625 + 2 * 0.5625), 1e-12);
}

TEST(Terms, ParseCanonicaliseAndRefuse) {
  EXPECT_EQ(Term::parse("theta_ch*phi0").text(), "phi0*theta_ch");
  EXPECT_EQ(Term::parse(" phi0 ^ 2 ").text(), "phi0^2");
  EXPECT_EQ(Term::parse("depth").text(), "depth");
  EXPECT_DOUBLE_EQ(Term::parse("phi0*theta_ch").eval({30, 40, 1.8}), 1200.0);
  EXPECT_DOUBLE_EQ(Term::parse("depth^2").eval({30, 40, 1.5}), 2.25);
  EXPECT_THROW(Term::parse("phi"), std::invalid_argument);
  EXPECT_THROW(Term::parse("phi0^3"), std::invalid_argument);  // not in the angle-law format
  EXPECT_THROW(Term::parse("phi0*depth"), std::invalid_argument);
  EXPECT_THROW(parse_terms({"phi0^2", "phi0*phi0"}), std::invalid_argument);  // same term twice
  EXPECT_THROW(parse_terms({}), std::invalid_argument);
}

TEST(Identifiability, NamesTheCollinearColumns) {
  Eigen::MatrixXd X(4, 3);
  X << 1, 2, 5, 1, 3, 5, 1, 4, 5, 1, 5, 5;  // column 2 = 5 * column 0
  const Identifiability id = check_design(X);
  EXPECT_FALSE(id.ok());
  EXPECT_EQ(id.rank, 2u);
  ASSERT_EQ(id.null_directions.size(), 1u);
  EXPECT_EQ(id.null_directions[0].columns, (std::vector<std::size_t>{0, 2}));
  const std::string msg = explain_unidentifiable("test", {"1", "phi0", "theta_ch"}, id);
  EXPECT_NE(msg.find("1, theta_ch cannot be separated"), std::string::npos) << msg;
  Eigen::MatrixXd Y(4, 2);
  Y << 1, 0, 1, 1, 1, 2, 1, 3;
  EXPECT_TRUE(check_design(Y).ok());
  EXPECT_LT(check_design(Y).condition, 10.0);
}

TEST(BadInput, CaseWithFewerPointsThanParameters) {
  const auto f = write_file("few.csv", std::string(kHeader) + "A,30,35,1.8,0.1,5,3\nA,30,35,1.8,0.2,9,6\n");
  const std::string msg = input_error([&] { refit(read_inputs({f.string()}), default_options()); });
  EXPECT_NE(msg.find("case A"), std::string::npos) << msg;
  EXPECT_NE(msg.find(f.string() + ":2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at least 3 points"), std::string::npos) << msg;
}

TEST(BadInput, NaNNamesFileLineAndColumn) {
  const auto f = write_file("nan.csv", std::string(kHeader) + "A,30,35,1.8,0.1,5,3\nA,30,35,1.8,0.2,NaN,6\n");
  const std::string msg = input_error([&] { read_csv(f); });
  EXPECT_NE(msg.find(f.string() + ":3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("phi_in_deg"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a finite number"), std::string::npos) << msg;
}

TEST(BadInput, HeightsNotInMetres) {
  const auto f = write_file(
      "mm.csv", "case,phi0_deg,theta_ch_deg,h,h_unit,phi_in_deg,phi_out_deg\nA,30,35,100,mm,5,3\n");
  std::string msg = input_error([&] { read_csv(f); });
  EXPECT_NE(msg.find(f.string() + ":2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("h_unit"), std::string::npos) << msg;
  EXPECT_NE(msg.find("metres"), std::string::npos) << msg;
  const auto g =
      write_file("hmm.csv", "case,phi0_deg,theta_ch_deg,h_mm,phi_in_deg,phi_out_deg\nA,30,35,100,5,3\n");
  msg = input_error([&] { read_csv(g); });
  EXPECT_NE(msg.find("unknown column 'h_mm'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("metres"), std::string::npos) << msg;
  const auto u =
      write_file("nounit.csv", "case,phi0_deg,theta_ch_deg,h,phi_in_deg,phi_out_deg\nA,30,35,0.1,5,3\n");
  msg = input_error([&] { read_csv(u); });
  EXPECT_NE(msg.find("needs a unit"), std::string::npos) << msg;
}

TEST(BadInput, UnknownColumnSuggestsNearest) {
  const auto f = write_file("typo.csv", "case,phi0_deg,theta_deg,h_m,phi_in_deg,phi_out_deg\n");
  const std::string msg = input_error([&] { read_csv(f); });
  EXPECT_NE(msg.find("did you mean 'theta_ch_deg'"), std::string::npos) << msg;
}

TEST(BadInput, InconsistentCaseParametersAndDuplicateNames) {
  const auto f =
      write_file("incons.csv", std::string(kHeader) + "A,30,35,1.8,0.1,5,3\nA,31,35,1.8,0.2,9,6\n");
  std::string msg = input_error([&] { read_csv(f); });
  EXPECT_NE(msg.find("different parameters"), std::string::npos) << msg;
  const auto g1 = write_file("dup1.csv", std::string(kHeader) + "A,30,35,1.8,0.1,5,3\n");
  const auto g2 = write_file("dup2.csv", std::string(kHeader) + "A,30,35,1.8,0.1,5,3\n");
  msg = input_error([&] { read_inputs({g1.string(), g2.string()}); });
  EXPECT_NE(msg.find("unique"), std::string::npos) << msg;
}

TEST(BadInput, CollinearCasesMakeTheSurfaceUnidentifiable) {
  // Four cases, all at theta_ch = 35: theta_ch and 1 cannot be separated in a_in, b_in.
  const auto f =
      write_file("collinear.csv", csv_cases({{28.5, 35}, {31.5, 35}, {34.5, 35}, {37.5, 35}, {40.5, 35}}));
  const std::string msg = input_error([&] { refit(read_inputs({f.string()}), default_options()); });
  EXPECT_NE(msg.find("surface a_in"), std::string::npos) << msg;
  EXPECT_NE(msg.find("theta_ch, 1 cannot be separated"), std::string::npos) << msg;
  EXPECT_NE(msg.find("theta_ch = 35 in every case"), std::string::npos) << msg;
  // Dropping theta_ch makes it identifiable.
  RefitOptions o;
  o.terms[0] = parse_terms({"phi0^2", "phi0", "1"});
  o.terms[1] = parse_terms({"phi0^2", "phi0", "1"});
  EXPECT_NO_THROW(refit(read_inputs({f.string()}), o));
}

TEST(BadInput, FewerCasesThanTerms) {
  const auto f = write_file("three.csv", csv_cases({{28.5, 30}, {31.5, 35}, {34.5, 40}}));
  RefitOptions on;
  on.surfaces = "on";
  const std::string msg = input_error([&] { refit(read_inputs({f.string()}), on); });
  EXPECT_NE(msg.find("4 terms but only 3 case(s)"), std::string::npos) << msg;
  // "auto" (the default) skips the surfaces and says why; "off" does not try.
  const RefitResult a = refit(read_inputs({f.string()}), default_options());
  EXPECT_FALSE(a.have_surfaces);
  EXPECT_NE(a.surfaces_note.find("needs at least 5"), std::string::npos) << a.surfaces_note;
  EXPECT_NE(format_report(a).find("surfaces skipped"), std::string::npos);
  RefitOptions off;
  off.surfaces = "off";
  EXPECT_FALSE(refit(read_inputs({f.string()}), off).have_surfaces);
}

TEST(BadInput, DepthTermNeedsDepth) {
  std::ostringstream s;
  s << "case,phi0_deg,theta_ch_deg,h_m,phi_in_deg,phi_out_deg\n";
  for (int k = 0; k < 5; ++k)
    for (int i = 1; i <= 4; ++i)
      s << "C" << k << "," << 30 + k << ",35," << 0.1 * i << "," << 5 * i + 0.1 * k * i * i << ",3\n";
  const auto f = write_file("nodepth.csv", s.str());
  RefitOptions o;
  o.terms[3] = parse_terms({"phi0", "depth", "1"});
  o.terms[0] = o.terms[1] = parse_terms({"phi0", "1"});
  const std::string msg = input_error([&] { refit(read_inputs({f.string()}), o); });
  EXPECT_NE(msg.find("needs the stock-line depth"), std::string::npos) << msg;
}

TEST(BadInput, SameHeightEverywhereCannotSeparateAandB) {
  const auto f =
      write_file("sameh.csv", std::string(kHeader) +
                                  "A,30,35,1.8,0.3,5,3\nA,30,35,1.8,0.3,5.1,3\nA,30,35,1.8,0.3,4.9,3\n");
  const std::string msg = input_error([&] { fit_flank(read_csv(f)[0], kInner); });
  EXPECT_NE(msg.find("1 distinct non-zero value"), std::string::npos) << msg;
}

namespace {
void write_charging(const fs::path& p, const std::string& h_units, double phi_last, double ls = 15.0) {
  core::H5Writer w(p);
  w.attr("/", "kind", std::string("charging"));
  w.attr("/", "case_name", std::string("H5-case"));
  w.attr("/", "phi0_deg", 34.5);
  w.attr("/", "theta_ch_deg", 35.0);
  w.attr("/", "stock_line_depth_m", 1.8);
  w.attr("/", "length_scale", ls);
  for (int k = 1; k <= 5; ++k) {
    char g[32];
    std::snprintf(g, sizeof g, "/circles/%03d", k);
    const double h = 0.01 * k;  // model scale
    const double hl = ls * h;
    w.write_scalar(std::string(g) + "/packing_height", h, h_units);
    w.write_scalar(std::string(g) + "/phi_in", k == 5 ? phi_last : -53.514 * hl * hl + 85.694 * hl, "deg");
    w.write_scalar(std::string(g) + "/phi_out", -21.035 * hl * hl + 46.447 * hl, "deg");
  }
  w.commit();
}
}  // namespace

TEST(Inputs, ChargingHdf5IsReadAtTheLawScale) {
  const fs::path p = tmpdir() / "good.h5";
  const double hl = 15 * 0.05;
  write_charging(p, "m", -53.514 * hl * hl + 85.694 * hl);
  const CaseData c = read_charging_h5(p);
  EXPECT_EQ(c.name, "H5-case");
  ASSERT_EQ(c.flank[kInner].size(), 5u);
  EXPECT_NEAR(c.flank[kInner][4].h_m, 0.75, 1e-12);
  const FlankFit f = fit_flank(c, kInner);
  EXPECT_NEAR(f.a, -53.514, 1e-6);
  EXPECT_NEAR(f.b, 85.694, 1e-6);
  EXPECT_DOUBLE_EQ(resolve_length_scale({c}, std::nan("")), 15.0);
  EXPECT_NE(input_error([&] { resolve_length_scale({c}, 10.0); }).find("differs"), std::string::npos);
}

TEST(BadInput, ChargingHdf5WrongUnitsAndNaN) {
  const fs::path p = tmpdir() / "mm.h5";
  write_charging(p, "mm", 30.0);
  std::string msg = input_error([&] { read_charging_h5(p); });
  EXPECT_NE(msg.find("/circles/001/packing_height has units 'mm'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("metres"), std::string::npos) << msg;
  const fs::path q = tmpdir() / "nan.h5";
  write_charging(q, "m", std::nan(""));
  msg = input_error([&] { read_charging_h5(q); });
  EXPECT_NE(msg.find(q.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("/circles/005/phi_in is not finite"), std::string::npos) << msg;
  const CaseData skipped = read_charging_h5(q, true);
  EXPECT_EQ(skipped.skipped, 1);
  EXPECT_EQ(skipped.flank[kInner].size(), 4u);
  EXPECT_EQ(skipped.flank[kOuter].size(), 5u);
}

TEST(Fits, WeightsAndRobustLoss) {
  // One gross outlier: plain LSQ is pulled away, Huber and Cauchy much less; weight 1e-6 removes it.
  CaseData c = synthetic_case("R", {34.5, 35, 1.8}, {-53.514, 85.694, -21.035, 46.447},
                              even_heights(15, 0.05, 0.75), 0.2, 7);
  c.flank[kInner][7].phi_deg += 15.0;
  const FlankFit plain = fit_flank(c, kInner);
  const FlankFit huber = fit_flank(c, kInner, {"huber", 0.5});
  const FlankFit cauchy = fit_flank(c, kInner, {"cauchy", 0.5});
  EXPECT_GT(std::fabs(plain.b - 85.694), 3.0 * std::fabs(huber.b - 85.694));
  EXPECT_GT(std::fabs(plain.b - 85.694), 3.0 * std::fabs(cauchy.b - 85.694));
  c.flank[kInner][7].weight = 1e-6;
  const FlankFit weighted = fit_flank(c, kInner);
  EXPECT_LT(std::fabs(weighted.b - 85.694), 3.0 * weighted.se_b);
  EXPECT_LT(std::fabs(weighted.b - 85.694), std::fabs(plain.b - 85.694) / 3.0);
}

TEST(Fits, JointEqualsTwoStageWhenEveryCaseHasTheSameHeights) {
  // With identical heights in every case, equal weights and the same terms for a and b, the joint
  // least-squares estimate equals the two-stage one (seemingly unrelated regressions with identical
  // regressors); with different heights per case they differ.
  std::vector<CaseData> cases;
  const std::pair<double, double> pts[] = {{28.5, 30}, {31.5, 35}, {34.5, 40},
                                           {37.5, 45}, {30, 45},   {36, 30}};
  int k = 0;
  for (auto [p, t] : pts) {
    const CaseParams cp{p, t, 1.8};
    LawCoefficients lc{0.27 * p * p - 18.13 * p - 1.61 * t + 310.36,
                       -0.26 * p * p + 19.45 * p + 1.23 * t - 323.76, 0.15 * p * p - 11.63 * p + 203.28,
                       -0.12 * p * p + 9.4 * p - 143.47};
    cases.push_back(synthetic_case(std::string("J").append(std::to_string(k)), cp, lc,
                                   even_heights(10, 0.05, 0.75), 0.5, 100 + k));
    ++k;
  }
  RefitResult same = refit(cases, default_options());
  for (Eigen::Index i = 0; i < same.joint[0].coef_a.size(); ++i)
    EXPECT_NEAR(same.joint[0].coef_a(i), same.surfaces[0].coefficients(i),
                1e-6 * (1 + std::fabs(same.surfaces[0].coefficients(i))));
  for (auto& c : cases)
    for (std::size_t i = 0; i < c.flank[kInner].size(); ++i)
      c.flank[kInner][i].h_m *= 1.0 + 0.05 * (&c - &cases[0]);
  RefitResult diff = refit(cases, default_options());
  EXPECT_GT((diff.joint[0].coef_a - diff.surfaces[0].coefficients).norm(), 1e-3);
  // The joint fit minimises the point residuals, so it is never worse than two-stage on them.
  EXPECT_LE(diff.joint[0].rms, diff.two_stage_rms[0] + 1e-12);
}

TEST(AngleLaw, WriterRoundTripsThroughTheReaders) {
  std::vector<CaseData> cases;
  const std::pair<double, double> pts[] = {{28.5, 30}, {31.5, 35}, {34.5, 40},
                                           {37.5, 45}, {30, 45},   {36, 30}};
  int k = 0;
  for (auto [p, t] : pts) {
    ++k;
    cases.push_back(synthetic_case(std::string("RT-").append(std::to_string(k)), {p, t, 1.6 + 0.1 * k},
                                   {-50, 80, -20, 45}, even_heights(8, 0.05, 0.75), 0.3,
                                   static_cast<std::uint64_t>(50 + k)));
  }
  RefitOptions o;
  o.terms[3] = parse_terms({"phi0^2", "phi0", "depth", "1"});
  o.length_scale = 15.0;
  const RefitResult r = refit(cases, o);
  const AngleLaw law = to_angle_law(r, "round \"trip\" test");
  const std::string text = angle_law_toml(law);
  core::Config cfg = core::Config::parse(text, "roundtrip.toml");
  core::Section root = cfg.root();
  root.choice("kind", {"angle-law"}, "kind");
  const AngleLaw back = read_angle_law(root);
  ASSERT_EQ(back.cases.size(), law.cases.size());
  EXPECT_EQ(back.source, law.source);
  EXPECT_EQ(back.length_scale, 15.0);
  for (std::size_t i = 0; i < law.cases.size(); ++i) {
    EXPECT_EQ(back.cases[i].name, law.cases[i].name);
    EXPECT_EQ(back.cases[i].a_in, law.cases[i].a_in);  // bitwise: shortest round-trip formatting
    EXPECT_EQ(back.cases[i].b_out, law.cases[i].b_out);
    EXPECT_EQ(back.cases[i].stock_line_depth_m, law.cases[i].stock_line_depth_m);
  }
  EXPECT_EQ(back.surfaces.at("b_out").terms, (std::vector<std::string>{"phi0^2", "phi0", "depth", "1"}));
  EXPECT_EQ(back.surfaces.at("b_out").coefficients, law.surfaces.at("b_out").coefficients);
#if STOCKLINE_HAVE_GROWTH
  core::Config cfg2 = core::Config::parse(text, "roundtrip.toml");
  core::Section root2 = cfg2.root();
  root2.choice("kind", {"angle-law"}, "kind");
  const growth::AngleLawFile g = growth::parse_angle_law(root2);
  ASSERT_EQ(g.cases.size(), law.cases.size());
  EXPECT_EQ(g.length_scale, 15.0);
  for (std::size_t i = 0; i < law.cases.size(); ++i) {
    EXPECT_EQ(g.cases[i].laws.inner.a, law.cases[i].a_in);
    EXPECT_EQ(g.cases[i].laws.inner.b, law.cases[i].b_in);
    EXPECT_EQ(g.cases[i].laws.outer.a, law.cases[i].a_out);
    EXPECT_EQ(g.cases[i].laws.outer.b, law.cases[i].b_out);
  }
  ASSERT_TRUE(g.surfaces.has_value());
  EXPECT_EQ(g.surfaces->b_out.coefficients, law.surfaces.at("b_out").coefficients);
  // The surfaces evaluate to the same a, b in growth/ as in fit/.
  const growth::CaseParameters gp{33.0, 38.0, 1.7};
  const CaseParams fp{33.0, 38.0, 1.7};
  EXPECT_NEAR(g.surfaces->b_out.evaluate(gp),
              eval_surface(r.surfaces[3].terms, r.surfaces[3].coefficients, fp), 1e-9);
#else
  GTEST_SKIP() << "growth/ not built: round trip checked with fit's reader only";
#endif
}

TEST(AngleLaw, ReaderRefusesBadFiles) {
  auto bad = [](const std::string& text) {
    return input_error([&] {
      core::Config cfg = core::Config::parse(text, "bad.toml");
      core::Section root = cfg.root();
      root.choice("kind", {"angle-law"}, "kind");
      read_angle_law(root);
    });
  };
  const std::string head = "kind = \"angle-law\"\n";
  EXPECT_NE(bad(head).find("needs [[cases]] or [surfaces]"), std::string::npos);
  EXPECT_NE(bad(head + "[surfaces.a_in]\nterms = [\"phi0\"]\ncoefficients = [1.0]\n").find("all four"),
            std::string::npos);
  EXPECT_NE(bad(head + "[surfaces.a_in]\nterms = [\"theta_ch*phi0\"]\ncoefficients = [1.0]\n")
                .find("must be spelt"),
            std::string::npos);
  EXPECT_NE(bad(head + "[[cases]]\nname = \"x\"\nphi0_deg = 30\ntheta_ch_deg = 35\na_in = 1\nb_in = 1\na_out "
                       "= 1\nb_out = 1\nc = 1\n")
                .find("unknown key"),
            std::string::npos);
}
