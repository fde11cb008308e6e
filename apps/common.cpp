#include "common.hpp"

#include <H5Cpp.h>
#include <omp.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <new>

#include "stockline/core/progress.hpp"

namespace stockline::app {

namespace {
std::string g_command_line;
int g_exit_code = 0;
}  // namespace

void set_exit_code(int code) { g_exit_code = code; }
int exit_code() { return g_exit_code; }

void set_command_line(int argc, char** argv) {
  g_command_line.clear();
  for (int i = 0; i < argc; ++i) g_command_line += (i ? " " : "") + std::string(argv[i]);
}
const std::string& command_line() { return g_command_line; }

void announce_missing_folder(const std::string& out, bool is_folder) {
  if (out.empty()) return;
  const std::filesystem::path p(out);
  const std::filesystem::path dir = is_folder ? p : p.parent_path();
  std::error_code ec;
  if (dir.empty() || std::filesystem::exists(dir, ec)) return;
  std::cerr << "stockline: creating folder " << dir.string() << " for --out\n";
}

void add_common(CLI::App* sub, CommonOptions& o, const std::string& out_help, bool out_is_folder) {
  sub->add_option("--out,-o", o.out, out_help)->each([out_is_folder](const std::string& v) {
    announce_missing_folder(v, out_is_folder);
  });
  sub->add_option("--set", o.sets, "Override a config value: key.path=value (TOML value; repeatable)");
  sub->add_option("--threads", o.threads, "OpenMP threads (0: all cores)")->check(CLI::NonNegativeNumber);
  sub->add_flag("--json", o.json, "Print one JSON object summarising the result on stdout");
  sub->add_flag("--quiet,-q", o.quiet, "No progress lines on stderr");
}

core::Config load_config(const std::string& path, const CommonOptions& o) {
  core::Config cfg = core::Config::load_file(path);
  for (const auto& s : o.sets) cfg.set(s);
  return cfg;
}

core::Provenance provenance(const core::Config& cfg, std::uint64_t seed) {
  return {command_line(), cfg.source_name(), cfg.provenance_text(), seed};
}

int guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const core::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return static_cast<int>(core::ExitCode::kBadInput);
  } catch (const core::PhysicsFailure& e) {
    std::cerr << "run failed: " << e.what() << "\n";
    return static_cast<int>(core::ExitCode::kPhysicsFailed);
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the user gave that cannot be used (read-only filesystem, a file where a folder must be, a name
    // too long, ...).
    std::cerr << "error: " << e.what() << "\n";
    return static_cast<int>(core::ExitCode::kBadInput);
  } catch (const H5::Exception& e) {
    // The store maps HDF5 failures to InputError; this catches any that reach here another way.
    std::cerr << "error: HDF5: " << e.getFuncName() << ": " << e.getDetailMsg() << "\n";
    return static_cast<int>(core::ExitCode::kBadInput);
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory: the input asks for more memory than this machine has\n";
    return static_cast<int>(core::ExitCode::kBadInput);
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return static_cast<int>(core::ExitCode::kInternal);
  } catch (...) {
    std::cerr << "internal error: unknown exception\n";
    return static_cast<int>(core::ExitCode::kInternal);
  }
}

void note_inputs(const std::vector<std::string>& files) {
  for (const auto& f : files) core::note_input(f);
}

std::uint64_t parse_seed(const std::string& text) {
  // Digits only, at most 2^63 - 1: the seed is recorded as a signed 64-bit attribute.
  const bool digits = !text.empty() && text.size() <= 19 &&
                      std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
  if (digits) {
    const unsigned long long v = std::stoull(text);
    if (v <= static_cast<unsigned long long>(std::numeric_limits<std::int64_t>::max())) return v;
  }
  throw core::InputError("--seed " + text + ": expected an integer in [0, 9223372036854775807]");
}

void emit_json(const CommonOptions& o, const nlohmann::json& j) {
  if (o.json) std::cout << j.dump(2) << std::endl;
}

void apply_runtime(const CommonOptions& o) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  core::Progress::set_enabled(!o.quiet);
}

void not_built(const std::string& what, const std::string& module) {
  std::string option = module;
  for (char& c : option) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  throw core::NotBuilt(what + " is not part of this build: it needs the " + module +
                       "/ module, which was switched off (configure with -DSTOCKLINE_WITH_" + option +
                       "=ON)");
}

}  // namespace stockline::app
