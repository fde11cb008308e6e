#pragma once
// The `kind = "design"` config: the furnace, material, chute, trajectory, angles, stock-line grid and solver
// of a growth config (read by growth::parse_growth_setup), a target profile, the space of charging programs
// (rings, chute angles, circles, masses), the objective, the constraints and the optimiser. Every key is
// documented in docs/design.md and printed with its meaning and default by `stockline check-config`.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"
#include "stockline/growth/growth_config.hpp"

namespace stockline::design {

// What the target describes.
enum class Profile {
  kStockLine,  // the stock line z(r) after charging [m above z = 0]
  kThickness,  // the layer thickness z(r) - z_initial(r) charged by the program [m]
};

// The target profile, resampled later onto the design's nodes within [r_min, r_max].
struct Target {
  std::string source;  // "csv", "growth" or "charging"
  std::filesystem::path file;
  Profile profile = Profile::kStockLine;
  std::string description;    // where the numbers come from, for reports
  std::vector<double> r;      // [m], strictly increasing
  std::vector<double> value;  // z or thickness [m]
  // The initial line the file's thickness refers to (growth and charging files); empty for CSV.
  std::vector<double> initial_r, initial_z;
  double r_min_m = 0.0, r_max_m = 0.0;  // radius range the objective covers
};

// Chute-angle bounds of one ring.
struct AngleBounds {
  double lo_deg = 0.0, hi_deg = 0.0;
};

enum class RingOrder {
  kDescending,  // ring 1 at the largest angle, then inwards (the usual practice: from the wall to the centre)
  kAscending,   // from the centre to the wall
  kFree,        // no order between rings
};

enum class MassMode {
  kFixed,    // the same given mass per circle in every ring
  kPerRing,  // a mass per circle for each ring within bounds (decision variables)
  kBatch,    // a total batch, split evenly over all circles of the program
};

struct ProgramSpace {
  int rings_min = 1, rings_max = 1;
  RingOrder order = RingOrder::kDescending;
  std::vector<AngleBounds> angle_bounds;  // one per ring (rings_max entries)
  double min_angle_step_deg = 0.0;        // consecutive rings at least this far apart (ordered modes)
  int circles_min = 1, circles_max = 1;   // integer circles per ring
  MassMode mass = MassMode::kFixed;
  double mass_per_circle_kg = 0.0;            // kFixed
  double mass_lo_kg = 0.0, mass_hi_kg = 0.0;  // kPerRing
  double batch_mass_kg = 0.0;                 // kBatch
};

enum class Measure {
  kVolume,     // revolved volume between predicted and target line (Eq. 14-17) / target volume [1]
  kThickness,  // area-weighted RMS of the thickness difference [m] (reported in mm)
};

// What NLopt minimises.
enum class Search {
  kMeanSquare,  // the area-weighted mean square of the profile difference over that of the target (smooth)
  kMeasure,     // the measure itself
};

struct ObjectiveSpec {
  Measure measure = Measure::kVolume;  // judges the programs: acceptance, ranking, identifiability
  Search search = Search::kMeanSquare;
  double accept = 0.01;            // a program matches the target below this error
  double unreachable_above = 0.5;  // best error above this: the target is unreachable (exit 2)
};

struct ConstraintSpec {
  double chute_clearance_m = 0.0;  // the bed stays this far below the lowest chute tip of the program
  bool inside_throat = true;       // every flow line lands inside the throat (no clipped line)
};

enum class Integers {
  kRelax,  // circles relaxed to reals (a partial last circle), optimum rounded to its floor/ceil neighbours
  kEnumerate,  // every integer combination, each with its own continuous optimisation
};

struct OptimizerSpec {
  std::string global = "multistart";  // "multistart", "GN_DIRECT_L", "GN_CRS2_LM", "GN_ISRES", "none"
  std::string local = "LN_BOBYQA";    // "LN_BOBYQA", "LN_NELDERMEAD", "LN_SBPLX", "LN_COBYLA"
  int starts = 6;                     // local runs of the global stage
  int global_evaluations = 400;       // GN_* algorithms: budget of the global run
  int local_evaluations = 120;        // budget of each local run
  int polish = 3;                     // rounded integer candidates polished by a local run
  double xtol = 1e-4;                 // on the unit-cube variables
  Integers integers = Integers::kRelax;
  int max_combinations = 256;  // kEnumerate: refuse larger integer spaces
  double max_time_s = 0.0;     // wall time of one invocation (0: none)
  std::uint64_t seed = 1;
};

struct IdentifiabilitySpec {
  double tolerance = 0.01;            // programs within best + tolerance count as giving the same profile
  double angle_resolution_deg = 0.5;  // programs closer than this in every angle are the same program
  double mass_resolution = 0.05;      // relative, for masses per circle
};

struct DesignConfig {
  std::string name;
  growth::GrowthConfig growth;  // setup.program and ring_laws are filled per candidate program
  std::string model = "self-adaption";
  Target target;
  ProgramSpace program;
  ObjectiveSpec objective;
  ConstraintSpec constraints;
  OptimizerSpec optimizer;
  IdentifiabilitySpec identifiability;
};

// The growth sections a design config shares with a growth config (for the generated growth config).
const std::vector<std::string>& growth_sections();

// Parse (and thereby validate) a design config from its root section; reads the target file. ConfigError
// with file:line:key on any bad key or value; InputError naming the target file for a bad target.
DesignConfig parse_design_config(core::Section& root);

}  // namespace stockline::design
