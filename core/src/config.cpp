#include "stockline/core/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <vector>

#include "stockline/core/format.hpp"
#include "stockline/core/store.hpp"

namespace stockline::core {

namespace {

std::string format_location(const std::string& file, int line, int column, const std::string& key,
                            const std::string& message) {
  std::ostringstream os;
  os << file;
  if (line > 0) os << ":" << line << ":" << column;
  os << ": ";
  if (!key.empty()) os << "key '" << key << "': ";
  os << message;
  return os.str();
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

std::string show(const toml::node& n) {
  std::ostringstream os;
  if (auto s = n.as_string()) {
    os << std::quoted(s->get());
  } else if (n.is_table()) {
    os << "a table";
  } else if (n.is_array()) {
    os << "an array of " << n.as_array()->size();
  } else {
    n.visit([&](auto&& v) { os << v; });
  }
  return os.str();
}

std::string fmt_double(double v) { return format_toml_float(v, 15); }

std::string quote(std::string_view s) {
  std::ostringstream os;
  os << std::quoted(std::string(s));
  return os.str();
}

// A value that was meant as a number (so a parse failure is not taken as a bare string).
bool looks_numeric(const std::string& v) {
  // [+-] digits [. digits] [e [+-] digits], underscores allowed between digits, surrounding blanks ignored.
  std::size_t i = 0, n = v.size();
  auto blank = [&](std::size_t k) { return k < n && std::isspace(static_cast<unsigned char>(v[k])); };
  auto digits = [&]() {
    std::size_t start = i;
    while (i < n && (std::isdigit(static_cast<unsigned char>(v[i])) || v[i] == '_')) ++i;
    return i > start;
  };
  while (blank(i)) ++i;
  if (i < n && (v[i] == '+' || v[i] == '-')) ++i;
  bool any = digits();
  if (i < n && v[i] == '.') {
    ++i;
    any = digits() || any;
  }
  if (!any) return false;
  if (i < n && (v[i] == 'e' || v[i] == 'E')) {
    ++i;
    if (i < n && (v[i] == '+' || v[i] == '-')) ++i;
    if (!digits()) return false;
  }
  while (blank(i)) ++i;
  return i == n;
}

bool looks_binary(const std::string& text) {
  std::size_t bad = 0;
  for (unsigned char c : text) {
    if (c == 0) return true;
    if (c < 0x09 || (c > 0x0d && c < 0x20)) ++bad;
  }
  return bad > 0;
}

}  // namespace

ConfigError::ConfigError(std::string file, int line, int column, std::string key, std::string message)
    : InputError(format_location(file, line, column, key, message)),
      file_(std::move(file)),
      line_(line),
      column_(column),
      key_(std::move(key)) {}

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (min_open ? !(v > min) : !(v >= min)) return false;
  if (max_open ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string Range::describe() const {
  const bool lo = std::isfinite(min), hi = std::isfinite(max);
  std::ostringstream os;
  os << "a finite number";
  if (lo && hi) {
    os << " in " << (min_open ? "(" : "[") << fmt_double(min) << ", " << fmt_double(max)
       << (max_open ? ")" : "]");
  } else if (lo) {
    os << (min_open ? " > " : " >= ") << fmt_double(min);
  } else if (hi) {
    os << (max_open ? " < " : " <= ") << fmt_double(max);
  }
  return os.str();
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// ---------------------------------------------------------------- Config

Config::Config() : table_(std::make_unique<toml::table>()) {}
Config::Config(Config&&) noexcept = default;
Config& Config::operator=(Config&&) noexcept = default;
Config::~Config() = default;

namespace {

std::size_t env_limit(const char* name, std::size_t fallback) {
  if (const char* e = std::getenv(name)) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(e, &end, 10);
    if (end && end != e && *end == '\0' && v > 0) return static_cast<std::size_t>(v);
  }
  return fallback;
}

// Deepest nesting of a TOML text, counted before parsing (the parser recurses on dotted keys and nested
// tables, and a key of 100 000 components would overflow its stack): components of a dotted key or table
// header plus the open arrays and inline tables around it. Strings and comments are skipped.
std::size_t toml_nesting(std::string_view t) {
  std::vector<char> stack;  // '[' array, '{' inline table
  std::size_t deepest = 0, components = 0;
  bool key = true, header = false, line_start = true;
  std::size_t i = 0;
  const std::size_t n = t.size();
  auto skip_string = [&]() {
    const char q = t[i];
    const bool multi = i + 2 < n && t[i + 1] == q && t[i + 2] == q;
    if (multi) {
      i += 3;
      while (i < n) {
        if (q == '"' && t[i] == '\\') {
          i += 2;
          continue;
        }
        if (i + 2 < n && t[i] == q && t[i + 1] == q && t[i + 2] == q) {
          i += 3;
          while (i < n && t[i] == q) ++i;
          return;
        }
        ++i;
      }
      return;
    }
    ++i;
    while (i < n && t[i] != q && t[i] != '\n') {
      if (q == '"' && t[i] == '\\') ++i;
      ++i;
    }
    if (i < n && t[i] == q) ++i;
  };
  while (i < n) {
    const char c = t[i];
    if (c == '#') {
      while (i < n && t[i] != '\n') ++i;
      continue;
    }
    if (c == '\n') {
      if (stack.empty()) key = true, header = false, line_start = true, components = 0;
      ++i;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
      continue;
    }
    if (line_start && stack.empty() && c == '[') {
      header = true, key = true, line_start = false, components = 1;
      while (i < n && t[i] == '[') ++i;
      continue;
    }
    line_start = false;
    if (c == '"' || c == '\'') {
      skip_string();
      continue;
    }
    if (key) {
      if (c == '.') {
        ++components;
        deepest = std::max(deepest, stack.size() + components + 1);
      } else if (c == '=' && !header) {
        key = false;
        deepest = std::max(deepest, stack.size() + components + 1);
      } else if (c == ']' && header) {
        header = false, key = false;
      }
      ++i;
      continue;
    }
    if (c == '[' || c == '{') {
      stack.push_back(c);
      deepest = std::max(deepest, stack.size() + components + 1);
      if (c == '{') key = true;
    } else if ((c == ']' || c == '}') && !stack.empty()) {
      stack.pop_back();
    } else if (c == ',' && !stack.empty() && stack.back() == '{') {
      key = true;
    }
    ++i;
  }
  return deepest;
}

void check_nesting(std::string_view text, const std::string& source) {
  const std::size_t depth = toml_nesting(text), limit = Config::max_depth();
  if (depth > limit)
    throw ConfigError(source, 0, 0, "",
                      "nests " + std::to_string(depth) +
                          " levels deep (dotted keys, tables, arrays), above the "
                          "limit of " +
                          std::to_string(limit) +
                          " (raise it with the environment variable STOCKLINE_MAX_CONFIG_DEPTH)");
}

}  // namespace

std::size_t Config::max_bytes() { return env_limit("STOCKLINE_MAX_CONFIG_BYTES", std::size_t{4} << 20); }
std::size_t Config::max_depth() { return env_limit("STOCKLINE_MAX_CONFIG_DEPTH", 64); }

Config Config::load_file(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  const auto st = std::filesystem::status(file, ec);
  if (st.type() == std::filesystem::file_type::not_found) throw ConfigError(name, 0, 0, "", "no such file");
  if (ec) throw ConfigError(name, 0, 0, "", "cannot be read: " + ec.message());
  if (st.type() == std::filesystem::file_type::directory)
    throw ConfigError(name, 0, 0, "", "is a directory, expected a TOML file");
  if (st.type() != std::filesystem::file_type::regular)
    throw ConfigError(name, 0, 0, "",
                      "is not a regular file (a device, FIFO or socket), expected a TOML file");
  const std::size_t limit = max_bytes();
  const auto size = std::filesystem::file_size(file, ec);
  if (!ec && size > limit)
    throw ConfigError(name, 0, 0, "",
                      "is " + std::to_string(size) + " bytes, above the limit of " + std::to_string(limit) +
                          " bytes for a config (raise it with the environment variable "
                          "STOCKLINE_MAX_CONFIG_BYTES)");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(name, 0, 0, "", "cannot be opened for reading");
  // Read at most limit + 1 bytes: a file that grows while being read is still bounded.
  std::string text(limit + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw ConfigError(name, 0, 0, "", "read error");
  if (text.size() > limit)
    throw ConfigError(name, 0, 0, "",
                      "is above the limit of " + std::to_string(limit) +
                          " bytes for a config (raise it with STOCKLINE_MAX_CONFIG_BYTES)");
  note_input(file);
  return parse(std::move(text), name);
}

Config Config::parse(std::string text, std::string source_name) {
  Config c;
  c.source_name_ = std::move(source_name);
  bool blank = std::all_of(text.begin(), text.end(), [](unsigned char ch) { return std::isspace(ch); });
  if (blank) throw ConfigError(c.source_name_, 0, 0, "", "the file is empty, expected a TOML config");
  if (looks_binary(text))
    throw ConfigError(c.source_name_, 0, 0, "",
                      "the file holds binary data (control bytes), expected TOML text");
  if (text.size() > max_bytes())
    throw ConfigError(c.source_name_, 0, 0, "",
                      "is " + std::to_string(text.size()) + " bytes, above the limit of " +
                          std::to_string(max_bytes()) + " bytes (raise it with STOCKLINE_MAX_CONFIG_BYTES)");
  check_nesting(text, c.source_name_);
  try {
    *c.table_ = toml::parse(std::string_view(text), std::string_view(c.source_name_));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(c.source_name_, static_cast<int>(b.line), static_cast<int>(b.column), "",
                      std::string("invalid TOML: ") + std::string(e.description()));
  }
  c.text_ = std::move(text);
  return c;
}

void Config::set(std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw ConfigError("--set", 0, 0, std::string(assignment), "expected key.path=value");
  std::string key(assignment.substr(0, eq));
  std::string value(assignment.substr(eq + 1));
  while (!key.empty() && std::isspace(static_cast<unsigned char>(key.back()))) key.pop_back();
  check_nesting(key + " = " + value, "--set " + key);
  toml::table parsed;
  try {
    parsed = toml::parse(std::string_view(std::string("v = ") + value), std::string_view("--set"));
  } catch (const toml::parse_error& e) {
    if (looks_numeric(value))
      throw ConfigError("--set", 0, 0, key,
                        "value " + value + " is not a representable number (" + std::string(e.description()) +
                            "); a float must lie within +-1.8e308 and an integer within +-9.2e18");
    // Bare words are taken as strings, so --set material.name=coke works without quotes.
    try {
      parsed = toml::parse(std::string_view("v = " + quote(value)), std::string_view("--set"));
    } catch (const toml::parse_error& e) {
      throw ConfigError("--set", 0, 0, key, "value is not valid TOML: " + std::string(e.description()));
    }
  }
  toml::table* t = table_.get();
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw ConfigError("--set", 0, 0, key, "empty component in key path");
    if (dot == std::string::npos) {
      t->insert_or_assign(part, *parsed.get("v"));
      break;
    }
    auto* child = t->get(part);
    if (!child) {
      t->insert(part, toml::table{});
      child = t->get(part);
    }
    if (!child->is_table())
      throw ConfigError("--set", 0, 0, key,
                        "'" + key.substr(0, dot) + "' is " + type_name(*child) + ", not a table");
    t = child->as_table();
    start = dot + 1;
  }
  overrides_.emplace_back(assignment);
  override_keys_.push_back(key);
}

Config Config::clone() const {
  Config c = parse(text_, source_name_);
  for (const auto& o : overrides_) c.set(o);
  return c;
}

bool Config::overridden(const std::string& path) const {
  for (const auto& k : override_keys_)
    if (path == k || (path.size() > k.size() && path.compare(0, k.size(), k) == 0 && path[k.size()] == '.'))
      return true;
  return false;
}

Section Config::root() { return Section(this, table_.get(), ""); }

std::string Config::provenance_text() const {
  std::string s = text_;
  for (const auto& o : overrides_) s += "\n# --set " + o;
  return s;
}

std::optional<std::string> Config::kind() const {
  if (auto k = (*table_)["kind"].value<std::string>()) return *k;
  return std::nullopt;
}

std::string Config::resolved_toml() const {
  // Group entries by their table path, preserving first-seen order.
  std::vector<std::string> order;
  std::map<std::string, std::vector<const ResolvedEntry*>> groups;
  for (const auto& e : resolved_) {
    const auto dot = e.path.rfind('.');
    std::string group = dot == std::string::npos ? "" : e.path.substr(0, dot);
    if (!groups.count(group)) order.push_back(group);
    groups[group].push_back(&e);
  }
  std::ostringstream os;
  os << "# resolved config of " << source_name_ << " (defaults filled in)\n";
  for (const auto& g : order) {
    if (!g.empty()) {
      // Elements of an array of tables are recorded as "a.b[3]": print them as [[a.b]].
      const auto br = g.rfind('[');
      if (g.back() == ']' && br != std::string::npos)
        os << "\n[[" << g.substr(0, br) << "]]\n";
      else
        os << "\n[" << g << "]\n";
    }
    for (const auto* e : groups[g]) {
      const auto dot = e->path.rfind('.');
      std::string leaf = dot == std::string::npos ? e->path : e->path.substr(dot + 1);
      os << leaf << " = " << e->value << "  # " << e->description << (e->from_default ? " (default)" : "")
         << "\n";
    }
  }
  return os.str();
}

// ---------------------------------------------------------------- Section

Section::Section(Config* config, const toml::table* table, std::string path)
    : config_(config), table_(table), path_(std::move(path)) {}

std::string Section::full(std::string_view key) const {
  if (path_.empty()) return std::string(key);
  if (key.empty()) return path_;
  return path_ + "." + std::string(key);
}

const toml::node* Section::find(std::string_view key) const { return table_ ? table_->get(key) : nullptr; }

const std::string& Section::source_name() const { return config_->source_name_; }

bool Section::has(std::string_view key) const { return find(key) != nullptr; }

void Section::mark(std::string_view key) {
  if (std::find(used_.begin(), used_.end(), key) == used_.end()) used_.emplace_back(key);
}

void Section::record(std::string_view key, std::string value, std::string_view description,
                     bool from_default) {
  config_->resolved_.push_back({full(key), std::move(value), std::string(description), from_default});
}

void Section::fail_at(const toml::node* node, std::string_view key, const std::string& message) const {
  int line = 0, col = 0;
  if (node && node->source().begin.line > 0) {
    line = static_cast<int>(node->source().begin.line);
    col = static_cast<int>(node->source().begin.column);
  } else if (table_ && table_->source().begin.line > 0) {
    line = static_cast<int>(table_->source().begin.line);
    col = static_cast<int>(table_->source().begin.column);
  }
  std::string text = message;
  if (!node && table_ && message.rfind("missing required", 0) == 0) {
    // A required key that is absent is often a misspelt one: name the nearest key of this table that is
    // not a known key.
    std::string hint;
    const toml::node* hint_node = nullptr;
    std::size_t best = std::max<std::size_t>(2, key.size() / 3) + 1;
    for (const auto& [k, n] : *table_) {
      if (std::find(used_.begin(), used_.end(), k.str()) != used_.end()) continue;
      const auto d = edit_distance(k.str(), key);
      if (d < best) best = d, hint = std::string(k.str()), hint_node = &n;
    }
    if (!hint.empty()) {
      text += " (did you mean '" + std::string(key) + "' where the file has '" + hint + "'?)";
      if (hint_node->source().begin.line > 0) {
        line = static_cast<int>(hint_node->source().begin.line);
        col = static_cast<int>(hint_node->source().begin.column);
      }
    }
  }
  const bool from_set = config_->overridden(full(key));
  throw ConfigError(from_set ? "--set" : config_->source_name_, from_set ? 0 : line, from_set ? 0 : col,
                    full(key), text);
}

void Section::fail(std::string_view key, const std::string& message) const {
  fail_at(find(key), key, message);
}

double Section::number(std::string_view key, Range range, std::string_view description) {
  mark(key);
  const toml::node* n = find(key);
  if (!n)
    fail_at(nullptr, key,
            "missing required key (" + std::string(description) + "), expected " + range.describe());
  double v;
  if (auto f = n->as_floating_point()) {
    v = f->get();
  } else if (auto i = n->as_integer()) {
    v = static_cast<double>(i->get());
  } else {
    fail_at(n, key, "expected " + range.describe() + ", found " + type_name(*n) + " (" + show(*n) + ")");
  }
  if (!range.contains(v)) fail_at(n, key, "expected " + range.describe() + ", found " + fmt_double(v));
  record(key, fmt_double(v), description, false);
  return v;
}

double Section::number_or(std::string_view key, double fallback, Range range, std::string_view description) {
  if (!has(key)) {
    mark(key);
    record(key, fmt_double(fallback), description, true);
    return fallback;
  }
  return number(key, range, description);
}

std::int64_t Section::integer(std::string_view key, std::int64_t min, std::int64_t max,
                              std::string_view description) {
  mark(key);
  const toml::node* n = find(key);
  const std::string expect = "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!n)
    fail_at(nullptr, key, "missing required key (" + std::string(description) + "), expected " + expect);
  auto i = n->as_integer();
  if (!i) fail_at(n, key, "expected " + expect + ", found " + type_name(*n) + " (" + show(*n) + ")");
  const std::int64_t v = i->get();
  if (v < min || v > max) fail_at(n, key, "expected " + expect + ", found " + std::to_string(v));
  record(key, std::to_string(v), description, false);
  return v;
}

std::int64_t Section::integer_or(std::string_view key, std::int64_t fallback, std::int64_t min,
                                 std::int64_t max, std::string_view description) {
  if (!has(key)) {
    mark(key);
    record(key, std::to_string(fallback), description, true);
    return fallback;
  }
  return integer(key, min, max, description);
}

bool Section::boolean_or(std::string_view key, bool fallback, std::string_view description) {
  mark(key);
  const toml::node* n = find(key);
  if (!n) {
    record(key, fallback ? "true" : "false", description, true);
    return fallback;
  }
  auto b = n->as_boolean();
  if (!b) fail_at(n, key, "expected true or false, found " + type_name(*n) + " (" + show(*n) + ")");
  record(key, b->get() ? "true" : "false", description, false);
  return b->get();
}

std::string Section::string(std::string_view key, std::string_view description) {
  mark(key);
  const toml::node* n = find(key);
  if (!n) fail_at(nullptr, key, "missing required key (" + std::string(description) + "), expected a string");
  auto s = n->as_string();
  if (!s) fail_at(n, key, "expected a string, found " + type_name(*n) + " (" + show(*n) + ")");
  record(key, quote(s->get()), description, false);
  return s->get();
}

std::string Section::string_or(std::string_view key, std::string_view fallback,
                               std::string_view description) {
  if (!has(key)) {
    mark(key);
    record(key, quote(fallback), description, true);
    return std::string(fallback);
  }
  return string(key, description);
}

namespace {
std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + quote(v[i]);
  return s;
}
}  // namespace

std::string Section::choice(std::string_view key, const std::vector<std::string>& choices,
                            std::string_view description) {
  std::string v = string(key, description);
  if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
    std::string hint;
    std::size_t best = 4;
    for (const auto& c : choices) {
      auto d = edit_distance(v, c);
      if (d < best) best = d, hint = c;
    }
    fail(key, "expected one of " + join(choices) + ", found " + quote(v) +
                  (hint.empty() ? "" : " (did you mean " + quote(hint) + "?)"));
  }
  return v;
}

std::string Section::choice_or(std::string_view key, std::string_view fallback,
                               const std::vector<std::string>& choices, std::string_view description) {
  if (!has(key)) {
    mark(key);
    record(key, quote(fallback), description, true);
    return std::string(fallback);
  }
  return choice(key, choices, description);
}

std::vector<double> Section::numbers(std::string_view key, Range range, std::size_t min_len,
                                     std::size_t max_len, std::string_view description) {
  mark(key);
  const toml::node* n = find(key);
  const std::string expect = "an array of " + std::to_string(min_len) +
                             (max_len == min_len ? "" : " to " + std::to_string(max_len)) +
                             " numbers, each " + range.describe();
  if (!n)
    fail_at(nullptr, key, "missing required key (" + std::string(description) + "), expected " + expect);
  auto a = n->as_array();
  if (!a) fail_at(n, key, "expected " + expect + ", found " + type_name(*n) + " (" + show(*n) + ")");
  if (a->size() < min_len || a->size() > max_len)
    fail_at(n, key, "expected " + expect + ", found " + std::to_string(a->size()) + " elements");
  std::vector<double> out;
  std::string repr = "[";
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    double v;
    if (auto f = e.as_floating_point()) {
      v = f->get();
    } else if (auto in = e.as_integer()) {
      v = static_cast<double>(in->get());
    } else {
      fail_at(&e, key, "element " + std::to_string(i) + ": expected a number, found " + type_name(e));
    }
    if (!range.contains(v))
      fail_at(&e, key,
              "element " + std::to_string(i) + ": expected " + range.describe() + ", found " + fmt_double(v));
    out.push_back(v);
    repr += (i ? ", " : "") + fmt_double(v);
  }
  record(key, repr + "]", description, false);
  return out;
}

std::vector<double> Section::numbers_or(std::string_view key, const std::vector<double>& fallback,
                                        Range range, std::size_t min_len, std::size_t max_len,
                                        std::string_view description) {
  if (!has(key)) {
    mark(key);
    std::string repr = "[";
    for (std::size_t i = 0; i < fallback.size(); ++i) repr += (i ? ", " : "") + fmt_double(fallback[i]);
    record(key, repr + "]", description, true);
    return fallback;
  }
  return numbers(key, range, min_len, max_len, description);
}

std::vector<std::string> Section::strings_or(std::string_view key, const std::vector<std::string>& fallback,
                                             std::string_view description) {
  mark(key);
  const toml::node* n = find(key);
  if (!n) {
    record(key, "[" + join(fallback) + "]", description, true);
    return fallback;
  }
  auto a = n->as_array();
  if (!a) fail_at(n, key, "expected an array of strings, found " + type_name(*n));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    auto s = a->get(i)->as_string();
    if (!s)
      fail_at(a->get(i), key,
              "element " + std::to_string(i) + ": expected a string, found " + type_name(*a->get(i)));
    out.push_back(s->get());
  }
  record(key, "[" + join(out) + "]", description, false);
  return out;
}

Section Section::table(std::string_view key, std::string_view description) {
  mark(key);
  const toml::node* n = find(key);
  if (!n) fail_at(nullptr, key, "missing required table (" + std::string(description) + ")");
  if (!n->is_table()) fail_at(n, key, "expected a table, found " + type_name(*n) + " (" + show(*n) + ")");
  return Section(config_, n->as_table(), full(key));
}

Section Section::table_or_empty(std::string_view key, std::string_view description) {
  if (!has(key)) {
    mark(key);
    return Section(config_, nullptr, full(key));
  }
  return table(key, description);
}

std::vector<Section> Section::tables(std::string_view key, std::size_t min_len,
                                     std::string_view description) {
  mark(key);
  const toml::node* n = find(key);
  std::vector<Section> out;
  if (!n) {
    if (min_len > 0)
      fail_at(nullptr, key,
              "missing required array of tables [[" + full(key) + "]] (" + std::string(description) + ")");
    return out;
  }
  auto a = n->as_array();
  if (!a || !a->is_array_of_tables())
    fail_at(n, key, "expected an array of tables [[" + full(key) + "]], found " + type_name(*n));
  if (a->size() < min_len)
    fail_at(n, key,
            "expected at least " + std::to_string(min_len) + " entries, found " + std::to_string(a->size()));
  for (std::size_t i = 0; i < a->size(); ++i)
    out.push_back(Section(config_, a->get(i)->as_table(), full(key) + "[" + std::to_string(i) + "]"));
  return out;
}

void Section::finish() {
  if (!table_) return;
  for (const auto& [k, node] : *table_) {
    const std::string_view key = k.str();
    if (std::find(used_.begin(), used_.end(), key) != used_.end()) continue;
    std::string hint;
    std::size_t best = std::max<std::size_t>(3, key.size() / 3) + 1;
    for (const auto& u : used_) {
      auto d = edit_distance(key, u);
      if (d < best) best = d, hint = u;
    }
    std::string known;
    for (std::size_t i = 0; i < used_.size(); ++i) known += (i ? ", " : "") + used_[i];
    int line = static_cast<int>(k.source().begin.line), col = static_cast<int>(k.source().begin.column);
    if (line == 0)
      line = static_cast<int>(node.source().begin.line), col = static_cast<int>(node.source().begin.column);
    const bool from_set = config_->overridden(full(key));
    throw ConfigError(from_set ? "--set" : config_->source_name_, from_set ? 0 : line, from_set ? 0 : col,
                      full(key),
                      "unknown key" + (hint.empty() ? std::string() : " (did you mean '" + hint + "'?)") +
                          "; known keys here: " + (known.empty() ? "none" : known));
  }
}

}  // namespace stockline::core
