// stockline study: case sweeps (`study sweep`, below) and accuracy-versus-time studies
// (`study accuracy`, apps/study_accuracy.cpp).
//
// study sweep SWEEP.toml --out DIR: runs every case of a `kind = "sweep"` config into DIR/<case>.h5.
//  --set key=value applies to every case (after the sweep's own `set` list).
//  --case-index N runs only case N (0-based), e.g. from a cluster job array.
//  Under mpirun (OpenMPI; built when MPI is found) the cases are spread over the ranks round-robin
//  (case i on rank i % size); rank 0 prints the summary once every rank is done.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include "common.hpp"
#include "stockline/core/charging_result.hpp"
#include "study_accuracy.hpp"

#if STOCKLINE_HAVE_DEM
#include "stockline/dem/scenes/sweep.hpp"
#endif
#if STOCKLINE_HAVE_MPI
#include <mpi.h>
#endif

namespace stockline::app {

#if STOCKLINE_HAVE_DEM
// apps/cmd_simulate.cpp
nlohmann::json simulate_config(core::Config& cfg, const std::filesystem::path& out,
                               std::optional<std::uint64_t> seed);

namespace {
struct Ranks {
  int rank = 0, size = 1;
  bool mpi = false;
  Ranks() {
#if STOCKLINE_HAVE_MPI
    // Only when started by mpirun: a plain run never touches MPI.
    if (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE")) {
      int init = 0;
      MPI_Initialized(&init);
      if (!init) MPI_Init(nullptr, nullptr);
      MPI_Comm_rank(MPI_COMM_WORLD, &rank);
      MPI_Comm_size(MPI_COMM_WORLD, &size);
      mpi = true;
    }
#endif
  }
  // Element-wise maximum over ranks (codes are -1 where a rank did not run a case).
  void combine(std::vector<int>& codes) const {
#if STOCKLINE_HAVE_MPI
    if (mpi) {
      std::vector<int> out(codes.size());
      MPI_Allreduce(codes.data(), out.data(), static_cast<int>(codes.size()), MPI_INT, MPI_MAX,
                    MPI_COMM_WORLD);
      codes = out;
    }
#else
    (void)codes;
#endif
  }
  ~Ranks() {
#if STOCKLINE_HAVE_MPI
    if (mpi) MPI_Finalize();
#endif
  }
};

// A case whose result exists, came from the same config text (overrides included) and program, and ended
// with status ok: a rerun of the sweep skips it.
bool finished_case(const std::filesystem::path& out, const core::Config& cfg) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(out, ec)) return false;
  try {
    core::H5Reader h(out);
    return h.has_attr("/", "config_text") && h.attr_string("/", "config_text") == cfg.provenance_text() &&
           h.has_attr("/", "stockline_version") &&
           h.attr_string("/", "stockline_version") == core::version() && h.has_attr("/", "git_revision") &&
           h.attr_string("/", "git_revision") == core::git_revision() && h.has_attr("/", "status") &&
           h.attr_string("/", "status") == "ok";
  } catch (const core::InputError&) {
    return false;  // unreadable: run the case again
  }
}

// A charging result that holds fewer circles than its case asked for (the heap reached the chute tip, or a
// failed circle): one sentence for the sweep's summary, else empty (also for other kinds and no file).
std::string short_case(const std::filesystem::path& out) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(out, ec)) return "";
  try {
    {
      core::H5Reader h(out);
      if (!h.has_attr("/", "kind") || h.attr_string("/", "kind") != "charging") return "";
    }
    return core::read_charging(out).short_of_request();
  } catch (const core::InputError&) {
    return "";
  }
}

int run_sweep(const std::string& file, std::optional<int> case_index, const CommonOptions& o) {
  core::Config sweep_cfg = core::Config::load_file(file);
  core::Section root = sweep_cfg.root();
  root.choice("kind", {"sweep"}, "what this config describes");
  const dem::scenes::SweepConfig sweep = dem::scenes::parse_sweep_config(root);
  const std::size_t n = sweep.cases.size();
  if (case_index && (*case_index < 0 || static_cast<std::size_t>(*case_index) >= n))
    throw core::InputError("--case-index " + std::to_string(*case_index) + " is outside the sweep's " +
                           std::to_string(n) + " cases (0.." + std::to_string(n - 1) + ")");
  if (!o.sets.empty()) {
    // The command line's overrides too are checked on every case before the first case runs.
    std::vector<std::string> all = sweep.sets;
    all.insert(all.end(), o.sets.begin(), o.sets.end());
    for (const auto& c : sweep.cases) dem::scenes::validate_sweep_case(c, all);
  }
  const std::filesystem::path out_dir =
      o.out.empty() ? std::filesystem::path(sweep.name) : std::filesystem::path(o.out);
  {
    std::error_code ec;
    if (std::filesystem::exists(out_dir, ec) && !std::filesystem::is_directory(out_dir, ec))
      throw core::InputError("--out " + out_dir.string() + ": exists and is not a folder");
  }
  std::filesystem::create_directories(out_dir);
  Ranks ranks;
  std::vector<int> codes(n, -1);
  nlohmann::json cases = nlohmann::json::array();
  std::vector<std::string> short_cases;  // this rank's
  for (std::size_t i = 0; i < n; ++i) {
    if (case_index && static_cast<std::size_t>(*case_index) != i) continue;
    if (!case_index && static_cast<int>(i % static_cast<std::size_t>(ranks.size)) != ranks.rank) continue;
    const auto out = dem::scenes::sweep_output(sweep, i, out_dir);
    if (!o.quiet) {
      // One write per line: under mpirun the ranks share stderr, and piecewise writes interleave.
      std::ostringstream line;
      line << "[sweep " << sweep.name << "] case " << i << " (" << sweep.cases[i].filename().string()
           << ") on rank " << ranks.rank << " -> " << out.string() << "\n";
      std::cerr << line.str() << std::flush;
    }
    nlohmann::json j;
    try {
      core::Config cfg = core::Config::load_file(sweep.cases[i]);
      for (const auto& s : sweep.sets) cfg.set(s);
      for (const auto& s : o.sets) cfg.set(s);  // --set applies to every case, after the sweep's own `set`
      if (finished_case(out, cfg)) {
        if (!o.quiet)
          std::cerr << "[sweep " << sweep.name << "] case " << i << ": " << out.string()
                    << " is finished (same config, program and status ok); skipped\n";
        j = {{"out", out.string()}, {"status", "ok"}, {"skipped", true}};
      } else {
        j = simulate_config(cfg, out, std::nullopt);
      }
      codes[i] = 0;
    } catch (const core::InputError& e) {
      codes[i] = 2;
      j = {{"error", e.what()}};
      std::cerr << "error: " << e.what() << "\n";
    } catch (const core::PhysicsFailure& e) {
      codes[i] = 3;
      j = {{"error", e.what()}};
      std::cerr << "run failed: " << e.what() << "\n";
    }
    j["case_index"] = i;
    j["case_file"] = sweep.cases[i].string();
    // A case that stopped short still wrote its circles (charge.when_full): said here, and in the summary.
    if (const std::string shortfall = short_case(out); !shortfall.empty() && codes[i] != 2) {
      j["short"] = shortfall;
      short_cases.push_back("case " + std::to_string(i) + " (" + sweep.cases[i].filename().string() +
                            "): " + shortfall);
    }
    cases.push_back(j);
  }
  ranks.combine(codes);
  int worst = 0;
  for (int c : codes) worst = std::max(worst, c);
  if (ranks.rank == 0) {
    nlohmann::json j{{"sweep", sweep.name}, {"out_dir", out_dir.string()}, {"ranks", ranks.size}};
    j["codes"] = codes;
    if (!ranks.mpi) j["cases"] = cases;
    emit_json(o, j);
    if (!o.quiet) {
      std::size_t ran = 0;
      for (int c : codes) ran += c >= 0;
      std::cerr << "[sweep " << sweep.name << "] " << ran << " of " << n << " cases run on " << ranks.size
                << " rank(s); outputs in " << out_dir.string() << "\n";
    }
  }
  // Each rank names its own short cases (a warning: also under --quiet), one line each.
  for (const auto& c : short_cases) {
    std::ostringstream line;
    line << "warning: [sweep " << sweep.name << "] " << c << "\n";
    std::cerr << line.str() << std::flush;
  }
  return worst == 3 ? static_cast<int>(core::ExitCode::kPhysicsFailed)
                    : (worst == 2 ? static_cast<int>(core::ExitCode::kBadInput) : 0);
}
}  // namespace
#endif

void register_study(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "study", "Case sweeps (study sweep) and accuracy-versus-time studies (study accuracy).");
  sub->require_subcommand(1);

  // ---- study accuracy (apps/study_accuracy.cpp) ----
  add_study_accuracy(*sub);

  // ---- study sweep ----
  struct SweepOpts {
    std::string file;
    std::optional<int> case_index;
    CommonOptions common;
  };
  auto o = std::make_shared<SweepOpts>();
  auto* sweep =
      sub->add_subcommand("sweep",
                          "Run a set of scene cases (kind = \"sweep\" config) into one HDF5 file per case; "
                          "under mpirun the cases are spread over the ranks.");
  sweep->add_option("config", o->file, "sweep config (TOML, kind = \"sweep\")")->required();
  sweep->add_option("--case-index", o->case_index, "run only this case (0-based), e.g. from a job array");
  add_common(sweep, o->common, "folder for the per-case HDF5 files (default: the sweep's name)", true);
  sweep->callback([o] {
    run(guarded([&]() -> int {
#if STOCKLINE_HAVE_DEM
      apply_runtime(o->common);
      return run_sweep(o->file, o->case_index, o->common);
#else
      not_built("stockline study sweep", "dem");
#endif
    }));
  });
}

}  // namespace stockline::app
