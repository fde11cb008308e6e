#pragma once
// The design driver: NLopt over the growth model finds the charging program whose predicted profile is
// closest to the target (docs/design.md).
//
//  0. Checks that some program can reach the target at all (InputError, exit 2, otherwise): the target's
//     volume within what the program's masses can charge, a chute angle in every ring's bounds whose stream
//     lands inside the throat, the target below the highest chute tip.
//  1. For each ring count: a global stage on the relaxed variables (multi-start local runs from seeded
//     points, or an NLopt GN_* algorithm whose best distinct points start the local runs).
//  2. Integer circles: integers = relax rounds each relaxed optimum to all floor/ceil combinations of its
//     circle counts, scores each at the optimum's angles and masses, and polishes the best `polish` of them
//     with a local run over the angles and masses; integers = enumerate runs a local optimisation for every
//     integer combination.
//  3. Identifiability: the polished programs within best + tolerance are clustered (same circles, angles
//     within angle_resolution_deg, masses within mass_resolution); more than one cluster means the target
//     does not fix the program, and the spread of the clusters is reported.
// Every evaluation is recorded (stage, point, error, status). With a history file the record is saved after
// every stage through core::H5Writer; a restart with the same set-up replays the recorded evaluations bit for
// bit and continues where the saved record ends (all algorithms used are deterministic for a given seed).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "stockline/core/signature.hpp"
#include "stockline/core/store.hpp"
#include "stockline/design/config.hpp"
#include "stockline/design/problem.hpp"

namespace stockline::design {

// One evaluation as recorded.
struct Record {
  int stage = 0;             // index into the stage names
  int rings = 0;             // K of the problem
  std::vector<double> x;     // the unit-cube point (its problem's dimension)
  std::vector<int> circles;  // fixed circles of the problem (empty: relaxed or not variable)
  double error = 0.0;        // what NLopt minimised (penalised when infeasible)
  double measure = 0.0;      // the measure (NaN when failed)
  int status = 0;            // EvalStatus
};

struct History {
  core::Signature signature;  // what the history belongs to (resolved config keys)
  std::vector<std::string> stages;
  std::vector<Record> records;
  bool finished = false;

  // InputError when the file is not a design history.
  static History load(const std::filesystem::path& path);
};

// A polished program.
struct Candidate {
  Program program;
  double error = 0.0;  // the measure when feasible, else the penalty
  double measure = 0.0;
  EvalStatus status = EvalStatus::kOk;
  std::string stage;
  int cluster = -1;  // identifiability cluster (-1: not within tolerance of the best)
};

struct Spread {
  std::vector<double> angle_min_deg, angle_max_deg;
  std::vector<double> circles_min, circles_max;
  std::vector<double> mass_min_kg, mass_max_kg;
};

struct Identifiability {
  int equivalent = 0;  // candidates within best + tolerance
  int distinct = 0;    // clusters among them
  bool unique = true;
  Spread spread;  // over the clusters' programs with the best's ring count
  std::string summary;
};

struct DesignResult {
  std::string status;   // "converged" (best <= accept), "not_reached", "unreachable"
  std::string message;  // plain words for the report
  std::vector<std::string> warnings;
  Program best;
  double best_error = 0.0, best_measure = 0.0;
  std::vector<Candidate> candidates;  // best first
  Identifiability identifiability;
  History history;
  std::size_t evaluations = 0;  // computed in this invocation
  std::size_t replayed = 0;     // answered from the history file
  bool stopped_by_time = false;
  growth::ModelRun prediction;  // the best program's circles
  growth::GrowthSetup best_setup;
  TargetGrid grid;
  double wall_s = 0.0;
};

struct DesignOptions {
  std::filesystem::path history_file;  // empty: no history is read or saved
  core::Provenance provenance;
  core::Signature signature;
  // Progress: stage name, evaluations so far, best error so far.
  std::function<void(const std::string&, std::size_t, double)> progress;
  // Called after each computed (not replayed) evaluation with their count; may throw (tests: a kill).
  std::function<void(std::size_t)> on_evaluation;
};

// Checks 0 of the header; throws InputError with a plain message. Returns warnings (e.g. part of an angle
// range throws the stream onto the wall).
std::vector<std::string> check_reachable(const DesignConfig& cfg);

DesignResult run_design(const DesignConfig& cfg, const DesignOptions& opt = {});

// Save the history (and, with `extra`, the results) to `path` atomically.
void save_history(const std::filesystem::path& path, const core::Provenance& prov, const History& h,
                  const std::function<void(core::H5Writer&)>& extra = {});

}  // namespace stockline::design
