#pragma once
// Error types and process exit codes shared by every module and the CLI.
#include <stdexcept>
#include <string>

namespace stockline::core {

// Exit codes of the `stockline` binary (docs/cli.md).
enum class ExitCode : int {
  kOk = 0,
  kInternal = 1,       // a bug or an unexpected library failure
  kBadInput = 2,       // bad usage, bad config, bad input file
  kPhysicsFailed = 3,  // the run itself failed (diverged, escaped, timed out)
};

// Bad input from the user: a config value, a file, a command-line argument. Exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A config error with its location. what() is the full, formatted message.
class ConfigError : public InputError {
 public:
  ConfigError(std::string file, int line, int column, std::string key, std::string message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string key_;
};

// A module or feature that is not part of this build. Exit code 2, with a plain message.
class NotBuilt : public InputError {
 public:
  using InputError::InputError;
};

// A physical run that failed (diverged, escaped, timed out). Exit code 3.
class PhysicsFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace stockline::core
