#include "subprocess.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <stdexcept>

#include "stockline/core/errors.hpp"

namespace stockline::app {

std::filesystem::path self_executable() { return std::filesystem::read_symlink("/proc/self/exe"); }

ChildResult run_self(const std::vector<std::string>& args, const std::filesystem::path& stderr_log) {
  const std::string exe = self_executable().string();
  std::vector<std::string> all = {exe};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);

  int out_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  int err_fd = -1;
  if (!stderr_log.empty()) {
    err_fd = ::open(stderr_log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (err_fd < 0) {
      close(out_pipe[0]);
      close(out_pipe[1]);
      throw core::InputError("cannot open the log " + stderr_log.string());
    }
  }
  const pid_t parent = getpid();
  const auto t0 = std::chrono::steady_clock::now();
  // fork + exec rather than posix_spawn: the child asks to be killed when this process dies
  // (PR_SET_PDEATHSIG), so a killed study or demo never leaves a run behind. Only async-signal-safe calls
  // between fork and exec.
  const pid_t pid = fork();
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // the parent died before prctl
    dup2(out_pipe[1], STDOUT_FILENO);
    if (err_fd >= 0) dup2(err_fd, STDERR_FILENO);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  close(out_pipe[1]);
  if (err_fd >= 0) close(err_fd);
  if (pid < 0) {
    close(out_pipe[0]);
    throw std::runtime_error("cannot start " + exe);
  }
  ChildResult r;
  char buf[4096];
  ssize_t n;
  while ((n = read(out_pipe[0], buf, sizeof buf)) > 0) r.stdout_text.append(buf, static_cast<std::size_t>(n));
  close(out_pipe[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

}  // namespace stockline::app
