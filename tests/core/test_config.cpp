// The strict config loader: every kind of bad input gives a ConfigError naming file, line and key.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "stockline/core/config.hpp"

using stockline::core::Config;
using stockline::core::ConfigError;
using stockline::core::Range;
using stockline::core::Section;

namespace {

// A small schema like the modules use.
struct Scene {
  double radius_mm;
  double speed_rpm;
  std::int64_t circles;
  std::string law;
  std::vector<double> fractions;
  bool periodic;
};

Scene read_scene(Config& cfg) {
  Scene s;
  Section root = cfg.root();
  Section p = root.table("particle", "particle properties");
  s.radius_mm = p.number("radius_mm", Range::positive(), "particle radius");
  s.fractions = p.numbers_or("fractions", {1.0}, Range::closed(0, 1), 1, 8, "mass fractions");
  p.finish();
  Section c = root.table_or_empty("chute", "chute");
  s.speed_rpm = c.number_or("speed_rpm", 8.0, Range::closed(0, 60), "chute speed");
  s.circles = c.integer_or("circles", 15, 1, 1000, "number of circles");
  s.law = c.choice_or("law", "hertz", {"hertz", "linear"}, "normal law");
  s.periodic = c.boolean_or("periodic", false, "periodic sector");
  c.finish();
  root.finish();
  return s;
}

ConfigError expect_error(const std::string& text, const std::string& name = "case.toml") {
  try {
    Config cfg = Config::parse(text, name);
    read_scene(cfg);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return ConfigError("", 0, 0, "", "");
}

}  // namespace

TEST(Config, ValidFileResolvesDefaults) {
  Config cfg = Config::parse("[particle]\nradius_mm = 1.7\n", "ok.toml");
  Scene s = read_scene(cfg);
  EXPECT_DOUBLE_EQ(s.radius_mm, 1.7);
  EXPECT_DOUBLE_EQ(s.speed_rpm, 8.0);
  EXPECT_EQ(s.circles, 15);
  const std::string r = cfg.resolved_toml();
  EXPECT_NE(r.find("speed_rpm = 8.0"), std::string::npos) << r;
  EXPECT_NE(r.find("(default)"), std::string::npos);
}

TEST(Config, IntegerAcceptedAsFloat) {
  Config cfg = Config::parse("[particle]\nradius_mm = 2\n", "ok.toml");
  EXPECT_DOUBLE_EQ(read_scene(cfg).radius_mm, 2.0);
}

TEST(Config, OverrideWithSet) {
  Config cfg = Config::parse("[particle]\nradius_mm = 1.7\n", "ok.toml");
  cfg.set("chute.speed_rpm=12");
  cfg.set("particle.radius_mm = 2.5");
  cfg.set("chute.law=linear");  // bare word taken as a string
  Scene s = read_scene(cfg);
  EXPECT_DOUBLE_EQ(s.speed_rpm, 12.0);
  EXPECT_DOUBLE_EQ(s.radius_mm, 2.5);
  EXPECT_EQ(s.law, "linear");
  EXPECT_NE(cfg.provenance_text().find("--set chute.speed_rpm=12"), std::string::npos);
}

TEST(Config, BadOverrideIsLocated) {
  Config cfg = Config::parse("[particle]\nradius_mm = 1.7\n", "ok.toml");
  cfg.set("chute.speed_rmp=12");
  try {
    read_scene(cfg);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "--set");
    EXPECT_EQ(e.key(), "chute.speed_rmp");
    EXPECT_NE(std::string(e.what()).find("did you mean 'speed_rpm'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(cfg.set("novalue"), ConfigError);
  EXPECT_THROW(cfg.set("particle.radius_mm.x=1"), ConfigError);
}

// ---- at least 20 kinds of bad input, each located by file, line and key ----

struct BadCase {
  const char* what;
  const char* text;
  const char* key;      // expected key path in the error ("" when the file itself is bad)
  int line;             // expected line (0: not checked)
  const char* message;  // a phrase the message must contain
};

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, GivesLocatedMessage) {
  const BadCase& c = GetParam();
  ConfigError e = expect_error(c.text);
  const std::string msg = e.what();
  EXPECT_EQ(e.file(), "case.toml") << msg;
  EXPECT_NE(msg.find("case.toml"), std::string::npos) << msg;
  EXPECT_EQ(e.key(), c.key) << msg;
  if (c.line) {
    EXPECT_EQ(e.line(), c.line) << msg;
  }
  EXPECT_NE(msg.find(c.message), std::string::npos) << c.what << ": " << msg;
  if (*c.key) {
    EXPECT_NE(msg.find(c.key), std::string::npos) << msg;
  }
}

const BadCase kBadCases[] = {
    {"misspelt key", "[particle]\nradius_mm = 1\n[chute]\nsped_rpm = 3\n", "chute.sped_rpm", 4,
     "did you mean 'speed_rpm'"},
    {"unknown top-level table", "[particle]\nradius_mm = 1\n[chutte]\n", "chutte", 3, "did you mean 'chute'"},
    {"wrong type string for number", "[particle]\nradius_mm = \"big\"\n", "particle.radius_mm", 2,
     "found a string"},
    {"wrong type bool for number", "[particle]\nradius_mm = true\n", "particle.radius_mm", 2,
     "found a boolean"},
    {"negative radius", "[particle]\nradius_mm = -1.0\n", "particle.radius_mm", 2, "> 0"},
    {"zero radius", "[particle]\nradius_mm = 0\n", "particle.radius_mm", 2, "> 0"},
    {"missing required key", "[particle]\n", "particle.radius_mm", 1, "missing required key"},
    {"missing required table", "[chute]\nspeed_rpm = 3\n", "particle", 0, "missing required table"},
    {"value out of range", "[particle]\nradius_mm = 1\n[chute]\nspeed_rpm = 600\n", "chute.speed_rpm", 4,
     "[0.0, 60.0]"},
    {"NaN", "[particle]\nradius_mm = nan\n", "particle.radius_mm", 2, "found nan"},
    {"infinity", "[particle]\nradius_mm = inf\n", "particle.radius_mm", 2, "found inf"},
    {"huge float", "[particle]\nradius_mm = 1e999\n", "", 2, "could not be interpreted"},
    {"float for integer", "[particle]\nradius_mm = 1\n[chute]\ncircles = 2.5\n", "chute.circles", 4,
     "expected an integer"},
    {"integer out of range", "[particle]\nradius_mm = 1\n[chute]\ncircles = 0\n", "chute.circles", 4,
     "[1, 1000]"},
    {"bad choice", "[particle]\nradius_mm = 1\n[chute]\nlaw = \"hertzz\"\n", "chute.law", 4,
     "did you mean \"hertz\""},
    {"array too long", "[particle]\nradius_mm = 1\nfractions = [0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1]\n",
     "particle.fractions", 3, "9 elements"},
    {"array element out of range", "[particle]\nradius_mm = 1\nfractions = [0.5, 1.5]\n",
     "particle.fractions", 3, "element 1"},
    {"array element wrong type", "[particle]\nradius_mm = 1\nfractions = [0.5, \"x\"]\n",
     "particle.fractions", 3, "element 1"},
    {"scalar where array expected", "[particle]\nradius_mm = 1\nfractions = 0.5\n", "particle.fractions", 3,
     "found a float"},
    {"table where value expected", "[particle]\nradius_mm = 1\n[chute.speed_rpm]\n", "chute.speed_rpm", 3,
     "found a table"},
    {"value where table expected", "particle = 3\n", "particle", 1, "expected a table"},
    {"bool as string", "[particle]\nradius_mm = 1\n[chute]\nperiodic = \"yes\"\n", "chute.periodic", 4,
     "expected true or false"},
    {"duplicated table", "[particle]\nradius_mm = 1\n[particle]\nradius_mm = 2\n", "", 3, "invalid TOML"},
    {"duplicated key", "[particle]\nradius_mm = 1\nradius_mm = 2\n", "", 3, "invalid TOML"},
    {"syntax error", "[particle]\nradius_mm = = 1\n", "", 2, "invalid TOML"},
    {"unterminated string", "[particle]\nname = \"abc\n", "", 2, "invalid TOML"},
    {"integer overflow", "[particle]\nradius_mm = 99999999999999999999999\n", "", 2, "invalid TOML"},
    {"empty file", "", "", 0, "empty"},
    {"whitespace only", "  \n\n\t\n", "", 0, "empty"},
    {"binary garbage",
     "\x7f"
     "ELF\x02\x01\x01\x00\x00\x00\xff\xfe",
     "", 0, "binary"},
};

INSTANTIATE_TEST_SUITE_P(Loader, BadInput, ::testing::ValuesIn(kBadCases));

TEST(Config, MissingFileAndDirectory) {
  try {
    Config::load_file("/nonexistent/dir/x.toml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.toml: no such file"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(Config::load_file(std::filesystem::temp_directory_path()), ConfigError);
}

TEST(Config, RangeDescribeAndContains) {
  EXPECT_TRUE(Range::positive().contains(1e-300));
  EXPECT_FALSE(Range::positive().contains(0.0));
  EXPECT_FALSE(Range::any().contains(std::nan("")));
  EXPECT_TRUE(Range::closed(0, 90).contains(90.0));
  EXPECT_FALSE(Range::closed(0, 90).contains(90.0000001));
  EXPECT_EQ(Range::closed(0, 90).describe(), "a finite number in [0.0, 90.0]");
}

TEST(Config, EditDistance) {
  EXPECT_EQ(stockline::core::edit_distance("speed_rpm", "sped_rpm"), 1u);
  EXPECT_EQ(stockline::core::edit_distance("", "abc"), 3u);
  EXPECT_EQ(stockline::core::edit_distance("kitten", "sitting"), 3u);
}

namespace {
std::string config_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, DeepNestingRefusedBeforeParsing) {
  // 100 000 dotted components overflowed the parser's stack; they are counted first.
  std::string key = "a";
  for (int i = 0; i < 100000; ++i) key += ".a";
  EXPECT_NE(config_error([&] { Config::parse(key + " = 1\n", "deep.toml"); }).find("levels deep"),
            std::string::npos);
  std::string header = "[k";
  for (int i = 0; i < 50000; ++i) header += ".k";
  EXPECT_NE(config_error([&] { Config::parse(header + "]\nx = 1\n", "hdr.toml"); }).find("hdr.toml"),
            std::string::npos);
  EXPECT_NE(config_error([&] {
              Config::parse("x = " + std::string(3000, '[') + std::string(3000, ']'), "arr.toml");
            }).find("levels deep"),
            std::string::npos);
  // Dots inside strings and floats do not count.
  EXPECT_NO_THROW(
      Config::parse("x = \"" + std::string(500, '.') + "\"\ny = [1.5, 2.5, 3.5]\na.b.c = 1\n", "ok.toml"));
  Config c = Config::parse("a = 1\n", "set.toml");
  EXPECT_NE(config_error([&] { c.set(key + "=1"); }).find("levels deep"), std::string::npos);
}

TEST(Config, OnlyRegularFilesOfBoundedSize) {
  const auto d = std::filesystem::temp_directory_path() / ("stockline_cfg_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  const auto fifo = d / "fifo.toml";
  std::filesystem::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_NE(config_error([&] { Config::load_file(fifo); }).find("not a regular file"), std::string::npos);
  EXPECT_NE(config_error([&] { Config::load_file("/dev/zero"); }).find("not a regular file"),
            std::string::npos);
  const auto big = d / "big.toml";
  {
    std::ofstream o(big);
    o << "a = 1\n" << std::string(Config::max_bytes(), '#') << "\n";
  }
  EXPECT_NE(config_error([&] { Config::load_file(big); }).find("STOCKLINE_MAX_CONFIG_BYTES"),
            std::string::npos);
}

TEST(Config, SetNumbersOutOfRangeAreSaidSo) {
  Config c = Config::parse("a = 1\n", "n.toml");
  EXPECT_NE(config_error([&] { c.set("a=1e400"); }).find("not a representable number"), std::string::npos);
  EXPECT_NE(config_error([&] { c.set("a=12345678901234567890123"); }).find("not a representable number"),
            std::string::npos);
  EXPECT_NO_THROW(c.set("name=coke"));  // a bare word is still a string
}

TEST(Config, MissingRequiredKeySuggestsTheMisspeltOne) {
  Config c = Config::parse("kidn = \"charging\"\n", "k.toml");
  Section root = c.root();
  const std::string m = config_error([&] { root.choice("kind", {"charging"}, "scene kind"); });
  EXPECT_NE(m.find("did you mean 'kind' where the file has 'kidn'"), std::string::npos) << m;
  EXPECT_NE(m.find("k.toml:1:"), std::string::npos) << m;
}
