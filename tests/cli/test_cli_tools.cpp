// The CLI's user-facing edges: a mistyped subcommand, --out into a missing folder, `export --csv` of a
// charging result checked against the file it reads, and `plot` refusing what it cannot draw.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "run_cli.hpp"
#include "stockline/core/store.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kSrc = STOCKLINE_SOURCE_DIR;
const std::string kDem = kSrc + "/tests/golden/data/charging-periodic.h5";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("stockline_cli_tools_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<std::vector<std::string>> read_csv(const fs::path& f, std::vector<std::string>& comments) {
  std::ifstream in(f);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '#') {
      comments.push_back(line);
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}
}  // namespace

TEST(CliTools, MistypedSubcommandSuggestsTheNearestAndExits2) {
  const CliResult r = run_stockline("simulat tiny.toml");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown subcommand 'simulat'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("did you mean simulate?"), std::string::npos) << r.output;
  const CliResult v = run_stockline("valdate a.h5 b.h5");
  EXPECT_EQ(v.code, 2);
  EXPECT_NE(v.output.find("did you mean validate?"), std::string::npos) << v.output;
  const CliResult far = run_stockline("xyzzy");
  EXPECT_EQ(far.code, 2);
  EXPECT_EQ(far.output.find("did you mean"), std::string::npos) << far.output;
  EXPECT_NE(far.output.find("Subcommands:"), std::string::npos) << far.output;
}

TEST(CliTools, OutIntoAMissingFolderIsAnnouncedAndCreated) {
  const fs::path d = scratch("out");
  const fs::path out = d / "new" / "deeper" / "growth.h5";
  const CliResult r =
      run_stockline("growth " + kSrc + "/configs/growth/wu2024-scaled-furnace.toml -q --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("creating folder " + (d / "new" / "deeper").string() + " for --out"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(out));
  // An existing folder: nothing said.
  const CliResult again =
      run_stockline("growth " + kSrc + "/configs/growth/wu2024-scaled-furnace.toml -q --out " + out.string());
  ASSERT_EQ(again.code, 0);
  EXPECT_EQ(again.output.find("creating folder"), std::string::npos) << again.output;
}

TEST(CliTools, ExportCsvMatchesTheChargingResult) {
  const fs::path d = scratch("export") / "csv";
  const CliResult r = run_stockline("export " + kDem + " --csv " + d.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const stockline::core::H5Reader h(kDem);
  std::vector<std::string> comments;
  const auto circles = read_csv(d / "charging-periodic_circles.csv", comments);
  ASSERT_FALSE(comments.empty());
  EXPECT_NE(comments[0].find("charging-periodic.h5"), std::string::npos);
  ASSERT_EQ(circles.size(), 1 + h.list("/circles").size());
  const auto& head = circles[0];
  auto col = [&](const std::string& name) {
    const auto it = std::find(head.begin(), head.end(), name);
    EXPECT_NE(it, head.end()) << name;
    return static_cast<std::size_t>(it - head.begin());
  };
  const std::size_t pin = col("phi_in_deg"), hh = col("packing_height_m"), mass = col("mass_charged_kg");
  const std::size_t low = col("landing_r_lower_m");
  for (std::size_t k = 1; k < circles.size(); ++k) {
    char g[32];
    std::snprintf(g, sizeof g, "/circles/%03zu/", k);
    EXPECT_EQ(std::stoi(circles[k][0]), static_cast<int>(k));
    // Shortest round-trip text: the same double.
    const double phi = h.scalar(std::string(g) + "phi_in");  // NaN where the flank fit failed: "nan"
    if (std::isnan(phi))
      EXPECT_EQ(circles[k][pin], "nan");
    else
      EXPECT_EQ(std::stod(circles[k][pin]), phi);
    EXPECT_EQ(std::stod(circles[k][hh]), h.scalar(std::string(g) + "packing_height"));
    EXPECT_EQ(std::stod(circles[k][mass]), h.scalar(std::string(g) + "mass_charged"));
    EXPECT_EQ(std::stod(circles[k][low]), h.scalar(std::string(g) + "landing_r_lower"));
  }
  comments.clear();
  const auto lines = read_csv(d / "charging-periodic_stock_lines.csv", comments);
  ASSERT_EQ(lines[0], (std::vector<std::string>{"circle", "r_m", "z_m", "mass_fraction"}));
  const auto z2 = h.doubles("/circles/002/stock_line_z"), f2 = h.doubles("/circles/002/mass_fraction");
  const auto r0 = h.doubles("/initial/stock_line_r");
  std::size_t n2 = 0, n0 = 0;
  for (std::size_t k = 1; k < lines.size(); ++k) {
    if (lines[k][0] == "0") ++n0;
    if (lines[k][0] != "2") continue;
    EXPECT_EQ(std::stod(lines[k][2]), z2[n2]);
    EXPECT_EQ(std::stod(lines[k][3]), f2[n2]);
    ++n2;
  }
  EXPECT_EQ(n2, z2.size());
  EXPECT_EQ(n0, r0.size());
  // Not a charging result: exit 2, naming what it reads.
  const CliResult bad = run_stockline("export " + kSrc + "/tests/golden/data/growth.h5 --csv " + d.string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("reads DEM charging results"), std::string::npos) << bad.output;
}

TEST(CliTools, PlotRefusesCsvFoldersAndSnapshotsWithExit2) {
  const fs::path d = scratch("plot");
  { std::ofstream(d / "table.csv") << "a,b\n1,2\n"; }
  fs::create_directories(d / "folder");
  const std::string snap = kSrc + "/tests/golden/data/charging-periodic_particles_000.h5";
  for (const std::string& f : {(d / "table.csv").string(), (d / "folder").string(), snap}) {
    const CliResult r = run_stockline("plot " + f + " --out " + (d / "png").string());
    EXPECT_EQ(r.code, 2) << f << "\n" << r.output;
    EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("plot draws stockline HDF5 result files"), std::string::npos) << r.output;
  }
}

// A damaged or wrong-schema result: exit 2 naming the file and what is wrong, no traceback, no figure.
TEST(CliTools, PlotOnDamagedOrWrongSchemaResultsExits2WithoutFigures) {
  const fs::path d = scratch("plot-damaged");
  std::vector<std::pair<fs::path, std::string>> cases;  // file, text the message must hold
  {
    // A charging-like file that says it is a calibration history: it has no evaluations to draw.
    stockline::core::H5Writer w(d / "not_a_history.h5");
    w.attr("/", "kind", std::string("calibration"));
    const std::vector<double> x = {1.0, 2.0};
    w.write("/circles/x", x, "m", "positions");
    w.commit();
    cases.emplace_back(d / "not_a_history.h5", "/evaluations/phase");
  }
  {
    // A refit report whose /cases is a dataset instead of a group of cases.
    stockline::core::H5Writer w(d / "cases_dataset.h5");
    w.attr("/", "kind", std::string("refit"));
    const std::vector<double> x = {1.0, 2.0, 3.0};
    w.write("/cases", x, "1", "not a group");
    w.commit();
    cases.emplace_back(d / "cases_dataset.h5", "cases");
  }
  {
    // The stored refit report cut to its first 3 000 bytes.
    std::ifstream in(kSrc + "/tests/golden/data/refit.h5", std::ios::binary);
    std::string head(3000, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    std::ofstream(d / "truncated.h5", std::ios::binary) << head;
    cases.emplace_back(d / "truncated.h5", "truncated.h5");
  }
  for (const auto& [f, what] : cases) {
    const fs::path png = d / ("png_" + f.stem().string());
    const CliResult r = run_stockline("plot " + f.string() + " --out " + png.string());
    EXPECT_EQ(r.code, 2) << f << "\n" << r.output;
    EXPECT_NE(r.output.find(f.string()), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(what), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << r.output;
    std::size_t figures = 0;
    if (fs::exists(png))
      for (const auto& e : fs::recursive_directory_iterator(png)) figures += e.path().extension() == ".png";
    EXPECT_EQ(figures, 0u) << f;
  }
}
