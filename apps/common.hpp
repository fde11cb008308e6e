#pragma once
// Shared plumbing of the `stockline` subcommands: common options, config loading with --set, error
// handling that maps exceptions to exit codes, JSON output.
#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stockline/core/config.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/store.hpp"

namespace stockline::app {

struct CommonOptions {
  std::string out;                // --out PATH
  std::vector<std::string> sets;  // --set key.path=value (repeatable)
  int threads = 0;                // --threads N (0: OpenMP default)
  bool json = false;              // --json: one JSON object on stdout
  bool quiet = false;             // --quiet: no progress lines
};

// Adds --out, --set, --threads, --json, --quiet to a subcommand. `out_help` says what --out names;
// `out_is_folder`: --out names a folder (else a file).
void add_common(CLI::App* sub, CommonOptions& o, const std::string& out_help, bool out_is_folder = false);

// --out into a folder that does not exist: the folder is created, and this says so on stderr first
// ("stockline: creating folder F for --out"). `is_folder`: `out` is the folder itself, else a file in it.
void announce_missing_folder(const std::string& out, bool is_folder);

// Load a config file and apply the --set overrides in order.
core::Config load_config(const std::string& path, const CommonOptions& o);

// Provenance for an output file made by this command.
core::Provenance provenance(const core::Config& cfg, std::uint64_t seed);

// The command line as typed (for provenance).
void set_command_line(int argc, char** argv);
const std::string& command_line();

// Run a subcommand body; maps exceptions to exit codes and prints the message on stderr:
// InputError/ConfigError, filesystem errors, HDF5 errors and out-of-memory -> 2, PhysicsFailure -> 3,
// anything else -> 1.
int guarded(const std::function<int()>& body);

// Note files a command reads (besides its configs, which Config::load_file notes): no writer of this
// process replaces them (core::note_input).
void note_inputs(const std::vector<std::string>& files);

// --seed: an integer in [0, 2^63 - 1] (InputError otherwise; CLI11 would take -1 as 2^64 - 1).
std::uint64_t parse_seed(const std::string& text);

// Subcommand callbacks store their exit code here; main returns it.
void set_exit_code(int code);
int exit_code();
// The usual callback body: sub->callback([&] { run(guarded([&] { ...; return 0; })); });
inline void run(int code) { set_exit_code(code); }

// Print `j` on stdout when --json is given.
void emit_json(const CommonOptions& o, const nlohmann::json& j);

// Apply --threads (OpenMP) and --quiet.
void apply_runtime(const CommonOptions& o);

// A subcommand whose module is not part of this build: says which module is missing and how to build it,
// exit 2. `module` is the module's folder name: "dem", "calibrate", "fit" or "growth".
[[noreturn]] void not_built(const std::string& what, const std::string& module);

// Registration of each subcommand (one file per subcommand in apps/).
void register_check_config(CLI::App& app);
void register_simulate(CLI::App& app);
void register_calibrate(CLI::App& app);
void register_refit(CLI::App& app);
void register_growth(CLI::App& app);
void register_design(CLI::App& app);
void register_validate(CLI::App& app);
void register_study(CLI::App& app);
void register_plot(CLI::App& app);
void register_demo(CLI::App& app);
void register_bench(CLI::App& app);
void register_export(CLI::App& app);

}  // namespace stockline::app
