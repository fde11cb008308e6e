#include "common.hpp"

#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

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
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return static_cast<int>(core::ExitCode::kInternal);
  }
}

void emit_json(const CommonOptions& o, const nlohmann::json& j) {
  if (o.json) std::cout << j.dump(2) << std::endl;
}

void apply_runtime(const CommonOptions& o) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  core::Progress::set_enabled(!o.quiet);
}

void not_built(const std::string& what, const std::string& issue) {
  throw core::NotBuilt(what + " is not part of this build yet (" + issue + ")");
}

}  // namespace stockline::app
