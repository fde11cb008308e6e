#pragma once
// The HDF5 store: every result file of stockline goes through H5Writer.
//  - The file is written under a temporary name beside the target ("<name>.tmp-<pid>") and renamed onto
//    the target only by commit(); a crash, a kill or an exception never leaves a half-written file under
//    the final name (an older complete file there stays intact until the rename).
//  - Every dataset carries a `units` attribute (use "1" for dimensionless, "" is refused).
//  - Every file carries provenance attributes on its root group (see Provenance, docs/hdf5-layout.md).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace stockline::core {

// What produced a file. Written as root attributes: stockline_version, git_revision, created_utc,
// command, config_source, config_text, seed, units_system.
struct Provenance {
  std::string command;        // the subcommand and arguments
  std::string config_source;  // the config file name (or "<embedded>")
  std::string config_text;    // the full config text as read, with overrides
  std::uint64_t seed = 0;
};

// Version strings baked in at configure time.
const char* version();
const char* git_revision();
std::string utc_now_iso8601();

// Files this process has read as inputs (configs through Config::load_file, and the data files a command
// notes itself; a file a command resumes from, such as a calibration history, is not an input): every writer
// refuses to replace one of them (same device and inode, whatever the spelling of the path).
void note_input(const std::filesystem::path& p);
// InputError when `p` exists and is one of the noted inputs.
void require_not_input(const std::filesystem::path& p);

// Output-path checks shared by every writer. An existing path may be replaced only when it is a regular
// file (never a device, folder, FIFO or socket) and not an input, and its first existing ancestor must be a
// folder.
// InputError otherwise.
void require_output_path(const std::filesystem::path& p);
// require_output_path, then create the missing parent folders (InputError naming the folder on failure).
void make_parent_folders(const std::filesystem::path& p);
// fsync `temp` and rename it onto `final_path`; on failure the temporary is removed and an older file under
// the final name is kept. InputError on failure.
void commit_file(const std::filesystem::path& temp, const std::filesystem::path& final_path);

// A text output (CSV, TOML) written with the same discipline as H5Writer: a temporary beside the target,
// every write checked (a full disk is an InputError), renamed onto the target by commit(); without
// commit() the temporary is removed.
class TextFileWriter {
 public:
  explicit TextFileWriter(std::filesystem::path final_path);
  ~TextFileWriter();
  TextFileWriter(const TextFileWriter&) = delete;
  TextFileWriter& operator=(const TextFileWriter&) = delete;
  void write(std::string_view text);
  void commit();
  const std::filesystem::path& final_path() const { return final_; }

 private:
  std::filesystem::path final_, temp_;
  int fd_ = -1;
  bool committed_ = false;
};
// The whole text at once.
void write_text_file(const std::filesystem::path& final_path, const std::string& text);

class H5Writer {
 public:
  explicit H5Writer(std::filesystem::path final_path);
  ~H5Writer();  // without commit(): the temporary file is removed
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;

  void provenance(const Provenance& p);

  // Datasets; `path` like "/circles/003/stock_line_r" (intermediate groups are created). dims empty means
  // 1-D of data.size(). Row-major.
  void write(const std::string& path, std::span<const double> data, std::string_view units,
             std::string_view description = "", std::vector<std::size_t> dims = {});
  void write(const std::string& path, std::span<const std::int64_t> data, std::string_view units,
             std::string_view description = "", std::vector<std::size_t> dims = {});
  void write_scalar(const std::string& path, double value, std::string_view units,
                    std::string_view description = "");
  void write_string(const std::string& path, const std::string& value, std::string_view description = "");
  void write_strings(const std::string& path, const std::vector<std::string>& values,
                     std::string_view description = "");

  // Attributes on a group or dataset (created if the group is missing).
  void attr(const std::string& path, const std::string& name, const std::string& value);
  void attr(const std::string& path, const std::string& name, double value);
  void attr(const std::string& path, const std::string& name, std::int64_t value);

  // Flush, close and atomically rename onto the final path.
  void commit();

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& final_path() const { return final_; }

 private:
  template <class F>
  void guard(const std::string& what, F&& f);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::filesystem::path final_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// Every read checks the object's kind (group or dataset), its dataspace (a scalar attribute is one value),
// its type class (numbers, integers, strings) and its declared size (at most max_elements()) before
// reading; links to other files and dangling links are refused. Any problem, a corrupted file included,
// is an InputError naming the file, the object and what was expected.
class H5Reader {
 public:
  // Largest element count read from one dataset: 2^28, or the environment's STOCKLINE_MAX_READ_ELEMENTS.
  static std::size_t max_elements();
  explicit H5Reader(const std::filesystem::path& path);  // InputError if missing or not HDF5
  ~H5Reader();
  H5Reader(const H5Reader&) = delete;
  H5Reader& operator=(const H5Reader&) = delete;

  bool exists(const std::string& path) const;
  std::vector<std::string> list(const std::string& group) const;  // member names, sorted
  std::vector<double> doubles(const std::string& path, std::vector<std::size_t>* dims = nullptr) const;
  std::vector<std::int64_t> integers(const std::string& path) const;
  double scalar(const std::string& path) const;
  std::string string(const std::string& path) const;
  std::vector<std::string> strings(const std::string& path) const;
  std::string units(const std::string& path) const;
  std::string attr_string(const std::string& path, const std::string& name) const;
  double attr_double(const std::string& path, const std::string& name) const;
  bool has_attr(const std::string& path, const std::string& name) const;
  const std::filesystem::path& path() const { return path_; }

 private:
  [[noreturn]] void fail(const std::string& object, const std::string& message) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::filesystem::path path_;
};

}  // namespace stockline::core
