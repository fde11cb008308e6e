// `stockline refit` end to end: the 16-case table (8 cases from Table 9, 8 synthetic from Eq. 10-13; see
// tests/fit/data/make_wu2024_16.py), the files it writes, --terms with a depth term, --json, bad input exit
// codes, and `stockline plot` on the report.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "run_cli.hpp"
#include "stockline/core/store.hpp"
#include "stockline/fit/angle_law.hpp"
#if STOCKLINE_HAVE_GROWTH
#include "stockline/growth/angle_laws.hpp"
#endif

namespace fs = std::filesystem;

namespace {
fs::path tmpdir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("stockline_fit_cli_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}
const std::string kData = std::string(STOCKLINE_SOURCE_DIR) + "/tests/fit/data/wu2024_16cases.csv";
}  // namespace

TEST(RefitCli, SixteenCasesEndToEnd) {
  const fs::path out = tmpdir() / "c16" / "coeffs.toml";
  auto r = run_stockline("refit " + kData + " --out " + out.string() + " --length-scale 15");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("Case No."), std::string::npos);
  EXPECT_NE(r.output.find("SL-3"), std::string::npos);
  EXPECT_NE(r.output.find("Joint fit"), std::string::npos);
  ASSERT_TRUE(fs::exists(out));
  const fs::path h5 = tmpdir() / "c16" / "coeffs.h5";
  ASSERT_TRUE(fs::exists(h5));
  const auto law = stockline::fit::load_angle_law(out);
  ASSERT_EQ(law.cases.size(), 16u);
  EXPECT_EQ(law.length_scale, 15.0);
  EXPECT_EQ(law.surfaces.size(), 4u);
#if STOCKLINE_HAVE_GROWTH
  const auto g = stockline::growth::read_angle_law_file(out);
  EXPECT_EQ(g.cases.size(), 16u);
  EXPECT_TRUE(g.surfaces.has_value());
#endif
  stockline::core::H5Reader rd(h5);
  EXPECT_EQ(rd.attr_string("/", "kind"), "refit");
  EXPECT_EQ(rd.list("/cases").size(), 16u);
  EXPECT_EQ(rd.doubles("/cases/001/inner/residual").size(), 15u);
  EXPECT_TRUE(rd.exists("/joint/outer/coef_b"));
  // The 8 Table 9 cases were sampled with 0.3 deg noise: their refitted a_in lies within 4 se of Table 9.
  const auto pub =
      stockline::fit::load_angle_law(std::string(STOCKLINE_SOURCE_DIR) + "/configs/published/wu2024.toml");
  for (std::size_t i = 0; i < pub.cases.size(); ++i) {
    const double se = rd.scalar("/cases/00" + std::to_string(i + 1) + "/inner/se_a");
    EXPECT_EQ(law.cases[i].name, pub.cases[i].name);
    EXPECT_LT(std::fabs(law.cases[i].a_in - pub.cases[i].a_in), 4 * se) << pub.cases[i].name;
  }
}

TEST(RefitCli, DepthTermAndJsonAndJointSurfaces) {
  const fs::path out = tmpdir() / "depth.toml";
  auto r = run_stockline("refit " + kData + " --out " + out.string() +
                         " --terms b_out=phi0^2,phi0,depth,1 --write-surfaces joint --json --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["cases"].size(), 16u);
  EXPECT_EQ(j["surfaces"]["b_out"]["terms"].size(), 4u);
  EXPECT_EQ(j["surfaces"]["b_out"]["terms"][2], "depth");
  const auto law = stockline::fit::load_angle_law(out);
  EXPECT_EQ(law.surfaces.at("b_out").terms[2], "depth");
  // joint coefficients were written
  EXPECT_DOUBLE_EQ(law.surfaces.at("b_out").coefficients[2], j["joint"]["outer"]["coef_b"][2].get<double>());
}

TEST(RefitCli, BadInputExitsTwoWithLocation) {
  const fs::path f = tmpdir() / "bad.csv";
  std::ofstream(f) << "case,phi0_deg,theta_ch_deg,h_m,phi_in_deg,phi_out_deg\nA,30,35,0.1,nan,3\n";
  auto r = run_stockline("refit " + f.string() + " --out " + (tmpdir() / "x.toml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(f.string() + ":2: column 'phi_in_deg'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(tmpdir() / "x.toml"));
  r = run_stockline("refit " + kData + " --terms a_in=phi0,foo --out " + (tmpdir() / "y.toml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown variable 'foo'"), std::string::npos) << r.output;
  r = run_stockline("refit " + (tmpdir() / "missing.csv").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no such file"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("terminate"), std::string::npos) << r.output;
}

TEST(RefitCli, PlotDrawsTheReport) {
  const fs::path out = tmpdir() / "plot" / "coeffs.toml";
  ASSERT_EQ(run_stockline("refit " + kData + " --out " + out.string() + " --quiet > /dev/null").code, 0);
  const fs::path png = tmpdir() / "plot" / "png";
  auto r = run_stockline("plot " + (tmpdir() / "plot" / "coeffs.h5").string() + " --out " + png.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(png / "coeffs_inner.png"));
  EXPECT_TRUE(fs::exists(png / "coeffs_outer.png"));
  EXPECT_GT(fs::file_size(png / "coeffs_inner.png"), 10000u);
}

TEST(RefitCli, ChargingHdf5InputsCarryTheirLengthScale) {
  // Six charging files (model-scale heights, length_scale 15) on exact Eq. 9 curves from Eq. 10-13.
  std::string args;
  const std::pair<double, double> pts[] = {{28.5, 30}, {31.5, 35}, {34.5, 40},
                                           {37.5, 45}, {30, 45},   {36, 30}};
  int k = 0;
  for (auto [p, t] : pts) {
    ++k;
    const fs::path f = tmpdir() / std::string("case").append(std::to_string(k)).append(".h5");
    stockline::core::H5Writer w(f);
    w.attr("/", "kind", std::string("charging"));
    w.attr("/", "case_name", std::string("H").append(std::to_string(k)));
    w.attr("/", "phi0_deg", p);
    w.attr("/", "theta_ch_deg", t);
    w.attr("/", "stock_line_depth_m", 1.8);
    w.attr("/", "length_scale", 15.0);
    const double ai = 0.27 * p * p - 18.13 * p - 1.61 * t + 310.36,
                 bi = -0.26 * p * p + 19.45 * p + 1.23 * t - 323.76;
    const double ao = 0.15 * p * p - 11.63 * p + 203.28, bo = -0.12 * p * p + 9.4 * p - 143.47;
    for (int c = 1; c <= 8; ++c) {
      char g[32];
      std::snprintf(g, sizeof g, "/circles/%03d", c);
      const double hm = 0.005 * c * (1.0 + 0.02 * k), h = 15.0 * hm;
      w.write_scalar(std::string(g) + "/packing_height", hm, "m");
      w.write_scalar(std::string(g) + "/phi_in", ai * h * h + bi * h + 0.01 * ((c * 7 + k) % 5 - 2), "deg");
      w.write_scalar(std::string(g) + "/phi_out", ao * h * h + bo * h + 0.01 * ((c * 3 + k) % 5 - 2), "deg");
    }
    w.commit();
    args.append(" ").append(f.string());
  }
  const fs::path out = tmpdir() / "h5" / "law.toml";
  auto r = run_stockline("refit" + args + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto law = stockline::fit::load_angle_law(out);
  EXPECT_EQ(law.length_scale, 15.0);
  ASSERT_EQ(law.cases.size(), 6u);
  EXPECT_EQ(law.cases[0].name, "H1");
  // Nearly exact data: the surfaces come back close to Eq. 10 (a_in: 0.27, -18.13, -1.61, 310.36).
  const auto& a = law.surfaces.at("a_in").coefficients;
  EXPECT_NEAR(a[2], -1.61, 0.05);
  EXPECT_NEAR(a[0], 0.27, 0.05);
  // A different --length-scale contradicts the files: exit 2.
  r = run_stockline("refit" + args + " --out " + out.string() + " --length-scale 10");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("differs"), std::string::npos) << r.output;
}
