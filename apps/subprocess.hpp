#pragma once
// Running `stockline` itself as a child process: the demo and the studies chain subcommands this way, so
// each step is exactly what a user would run by hand, with its own result file and exit code.
#include <filesystem>
#include <string>
#include <vector>

namespace stockline::app {

struct ChildResult {
  int exit_code = -1;
  double wall_s = 0.0;
  std::string stdout_text;  // captured stdout (the --json summary when asked for)
};

// Path of the running executable.
std::filesystem::path self_executable();

// Run `stockline args...`; stdout is captured, stderr goes to `stderr_log` (appended) or is inherited when
// the path is empty.
ChildResult run_self(const std::vector<std::string>& args, const std::filesystem::path& stderr_log = {});

}  // namespace stockline::app
