#pragma once
// Run the stockline binary from a test and capture its exit code and output.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

struct CliResult {
  int code = -1;
  std::string output;  // stdout and stderr together
};

inline CliResult run_stockline(const std::string& args) {
  CliResult r;
  const std::string cmd = std::string(STOCKLINE_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}
