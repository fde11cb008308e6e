#pragma once
// `stockline study accuracy STUDY.toml`: what accuracy costs in time.
//
// A study varies fidelity knobs of one base config (a DEM scene or a growth-model config). Each setting is a
// list of `--set` overrides; every setting runs for every seed, as a child `stockline` process, and records
// its wall time and the error of the outputs that matter against the study's reference setting (the finest,
// run in the same study). Results: an HDF5 table (kind "accuracy-study"), a printed table with the Pareto
// front marked, and a figure of error against time (`stockline plot`).
//
// Runs are resumable: each finished run leaves its result file and a small JSON with its wall time in the
// study's work folder; a restarted study reuses them and runs only what is missing.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"

namespace stockline::app {

struct AccuracySetting {
  std::string knob;               // which knob this setting varies ("time step fraction")
  std::string label;              // its value as shown ("0.05")
  std::vector<std::string> sets;  // --set overrides applied to the base config
  bool reference = false;         // the finest setting; errors are measured against it
};

struct AccuracyStudy {
  std::string name;
  std::filesystem::path base_config;  // resolved against the study file's folder
  std::string command;                // "simulate" or "growth"
  std::string metric;                 // "scalar" or "stock-lines"
  std::string dataset;                // for "scalar": the dataset compared ("/angle")
  std::vector<std::uint64_t> seeds;   // replicates; seed passed as --set <seed_key>=<seed>
  std::string seed_key;               // config key of the seed ("seed")
  int threads = 1;                    // threads per run
  std::vector<AccuracySetting> settings;
};

AccuracyStudy parse_accuracy_study(core::Section& root, const std::filesystem::path& study_file);

void add_study_accuracy(CLI::App& study);

}  // namespace stockline::app
