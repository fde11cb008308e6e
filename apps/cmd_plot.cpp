// stockline plot FILE.h5...: figures (PNG) from any stockline result file, drawn by tools/plot.py
// (matplotlib + h5py from Debian packages). The script picks the figure from the file's `kind` attribute;
// anything else (a CSV file, a folder, a particle snapshot) is refused with exit 2 and a message saying what
// plot accepts.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "common.hpp"

#ifndef STOCKLINE_TOOLS_DIR
#define STOCKLINE_TOOLS_DIR ""
#endif

namespace stockline::app {

namespace {
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
}  // namespace

std::filesystem::path plot_script() {
  if (const char* env = std::getenv("STOCKLINE_TOOLS_DIR")) return std::filesystem::path(env) / "plot.py";
  return std::filesystem::path(STOCKLINE_TOOLS_DIR) / "plot.py";
}

int run_plot(const std::vector<std::string>& files, const std::string& out_dir) {
  const auto script = plot_script();
  if (!std::filesystem::exists(script)) throw core::InputError("plot script not found: " + script.string());
  std::error_code ec;
  for (const auto& f : files) {
    if (!std::filesystem::exists(f, ec)) throw core::InputError(f + ": no such file");
    if (!std::filesystem::is_regular_file(f, ec) && !std::filesystem::is_directory(f, ec))
      throw core::InputError(f + ": not a regular file (a device, FIFO or socket), expected an HDF5 result");
  }
  if (!out_dir.empty() && std::filesystem::exists(out_dir, ec) && !std::filesystem::is_directory(out_dir, ec))
    throw core::InputError("--out " + out_dir + ": exists and is not a folder");
  std::string cmd = "/usr/bin/python3 " + shell_quote(script.string());
  if (!out_dir.empty()) cmd += " --out " + shell_quote(out_dir);
  for (const auto& f : files) cmd += " " + shell_quote(f);
  std::string names;
  for (const auto& f : files) names += (names.empty() ? "" : ", ") + f;
  // `exec`: the shell becomes python, so a python killed by a signal is seen as that signal here.
  const int rc = std::system(("exec " + cmd).c_str());
  if (rc == -1) throw core::InputError("cannot start /usr/bin/python3 for plotting");
  if (WIFSIGNALED(rc))
    throw core::InputError("plotting " + names + " stopped by signal " + std::to_string(WTERMSIG(rc)) +
                           " inside " + script.string() + " (a damaged HDF5 file can crash the library)");
  if (WEXITSTATUS(rc) == 2)
    throw core::InputError("plot: not every input could be drawn (the lines above say which and why)");
  if (WEXITSTATUS(rc) != 0)
    throw core::InputError("plotting " + names + " failed (exit " + std::to_string(WEXITSTATUS(rc)) + " of " +
                           script.string() + "); the message above says why");
  return 0;
}

void register_plot(CLI::App& app) {
  struct Opts {
    std::vector<std::string> files;
    CommonOptions common;
  };
  auto o = std::make_shared<Opts>();
  auto* sub =
      app.add_subcommand("plot",
                         "Draw PNG figures from stockline HDF5 results (stock lines by circle, angle vs "
                         "height with fits, calibration convergence, accuracy-versus-time fronts).");
  sub->add_option("files", o->files, "HDF5 result files")->required();
  add_common(sub, o->common, "Folder for the PNGs (default: beside each input file)", true);
  sub->callback([o] { run(guarded([&] { return run_plot(o->files, o->common.out); })); });
}

}  // namespace stockline::app
