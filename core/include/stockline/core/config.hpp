#pragma once
// Strict TOML configuration (toml++). Every key a module reads is declared by reading it through a
// Section, with its type, range, unit (in the key name) and a one-line description. After a module has
// read a table it calls finish(): any key it did not read is an error naming file, line, column and
// key path, with the nearest known key as a suggestion. The values actually used (defaults included)
// are recorded so that `stockline check-config` can print the resolved config.
#include <toml++/toml.h>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "stockline/core/errors.hpp"

namespace stockline::core {

// Allowed interval of a number; NaN and infinities are always refused.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;  // true: value must be > min
  bool max_open = false;  // true: value must be < max
  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range closed(double a, double b) { return {a, b, false, false}; }
  static Range open_closed(double a, double b) { return {a, b, true, false}; }
  static Range at_least(double a) { return {a, std::numeric_limits<double>::infinity(), false, false}; }
  bool contains(double v) const;
  std::string describe() const;
};

// One resolved entry, for check-config and the config reference.
struct ResolvedEntry {
  std::string path;         // full key path, e.g. "scene.base.diameter_mm"
  std::string value;        // TOML representation of the value used
  std::string description;  // what it means
  bool from_default = false;
};

class Config;

class Section {
 public:
  // Numbers. Integers in the file are accepted where a float is expected.
  double number(std::string_view key, Range range, std::string_view description);
  double number_or(std::string_view key, double fallback, Range range, std::string_view description);
  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max,
                       std::string_view description);
  std::int64_t integer_or(std::string_view key, std::int64_t fallback, std::int64_t min, std::int64_t max,
                          std::string_view description);
  bool boolean_or(std::string_view key, bool fallback, std::string_view description);
  std::string string(std::string_view key, std::string_view description);
  std::string string_or(std::string_view key, std::string_view fallback, std::string_view description);
  // A string that must be one of `choices`.
  std::string choice(std::string_view key, const std::vector<std::string>& choices,
                     std::string_view description);
  std::string choice_or(std::string_view key, std::string_view fallback,
                        const std::vector<std::string>& choices, std::string_view description);
  // Array of numbers, each in range, with a length between min_len and max_len.
  std::vector<double> numbers(std::string_view key, Range range, std::size_t min_len, std::size_t max_len,
                              std::string_view description);
  std::vector<double> numbers_or(std::string_view key, const std::vector<double>& fallback, Range range,
                                 std::size_t min_len, std::size_t max_len, std::string_view description);
  std::vector<std::string> strings_or(std::string_view key, const std::vector<std::string>& fallback,
                                      std::string_view description);

  bool has(std::string_view key) const;
  // Sub-table (required or optional). An optional absent table gives an empty section whose
  // *_or accessors all return their defaults.
  Section table(std::string_view key, std::string_view description);
  Section table_or_empty(std::string_view key, std::string_view description);
  // Array of tables ([[key]]); each element is a section.
  std::vector<Section> tables(std::string_view key, std::size_t min_len, std::string_view description);

  // Refuse every key in this table that was not read. Call after reading all keys of a table.
  void finish();

  // An error located at `key` of this table (or at the table when key is empty).
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;

  const std::string& path() const { return path_; }
  // Name of the file (or "--set") the config came from, for resolving relative paths.
  const std::string& source_name() const;
  // The config this section reads from (its resolved entries, or a clone() to vary a key).
  const Config& config() const { return *config_; }

 private:
  friend class Config;
  Section(Config* config, const toml::table* table, std::string path);
  const toml::node* find(std::string_view key) const;
  void mark(std::string_view key);
  std::string full(std::string_view key) const;
  void record(std::string_view key, std::string value, std::string_view description, bool from_default);
  [[noreturn]] void fail_at(const toml::node* node, std::string_view key, const std::string& message) const;

  Config* config_;
  const toml::table* table_;  // may be null (absent optional table)
  std::string path_;
  std::vector<std::string> used_;
};

class Config {
 public:
  // Parse a TOML file. Missing, unreadable, empty, binary or malformed files raise ConfigError.
  static Config load_file(const std::filesystem::path& file);
  static Config parse(std::string text, std::string source_name);
  // Limits checked before parsing (a config larger or deeper is refused with a ConfigError): 4 MiB and 64
  // levels, raised by the environment variables STOCKLINE_MAX_CONFIG_BYTES and STOCKLINE_MAX_CONFIG_DEPTH.
  // Only regular files are read (no FIFO, device or folder).
  static std::size_t max_bytes();
  static std::size_t max_depth();
  Config(Config&&) noexcept;
  Config& operator=(Config&&) noexcept;
  ~Config();

  // Apply a `--set key.path=value` override; value is a TOML value ("3", "1.5", "\"x\"", "[1,2]").
  void set(std::string_view assignment);
  // A fresh copy: the same text parsed again and the same overrides applied, nothing read or resolved
  // yet (so a caller can set() one more key and parse the result as the original was parsed).
  Config clone() const;

  Section root();
  const std::string& source_name() const { return source_name_; }
  // The text as read, followed by the overrides as comments; stored in every output's provenance.
  std::string provenance_text() const;
  const std::vector<ResolvedEntry>& resolved() const { return resolved_; }
  // The resolved config as TOML with descriptions as comments.
  std::string resolved_toml() const;
  // Top-level `kind` key, if any, without marking it used.
  std::optional<std::string> kind() const;

 private:
  friend class Section;
  Config();
  std::string source_name_;
  std::string text_;
  std::vector<std::string> overrides_;
  std::vector<std::string> override_keys_;
  bool overridden(const std::string& path) const;
  std::unique_ptr<toml::table> table_;
  std::vector<ResolvedEntry> resolved_;
};

// Edit distance used for "did you mean" suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace stockline::core
