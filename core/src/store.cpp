#include "stockline/core/store.hpp"

#include <H5Cpp.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <mutex>
#include <set>
#include <system_error>

#include "stockline/core/errors.hpp"
#include "stockline/core/version.hpp"

namespace stockline::core {

const char* version() { return kVersion; }
const char* git_revision() { return kGitRevision; }

std::string utc_now_iso8601() {
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

namespace {

// HDF5 prints its error stack on failures by default; we report our own messages instead.
struct QuietHdf5 {
  QuietHdf5() { H5::Exception::dontPrint(); }
};
const QuietHdf5 kQuiet;

H5::Group ensure_group(H5::H5File& file, const std::string& path) {
  if (path.empty() || path == "/") return file.openGroup("/");
  std::string cur;
  std::size_t start = 1;
  H5::Group g = file.openGroup("/");
  while (start <= path.size()) {
    auto slash = path.find('/', start);
    std::string part = path.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (!part.empty()) {
      cur += "/" + part;
      if (H5Lexists(file.getId(), cur.c_str(), H5P_DEFAULT) > 0) {
        g = file.openGroup(cur);
      } else {
        g = file.createGroup(cur);
      }
    }
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return g;
}

std::pair<std::string, std::string> split_path(const std::string& path) {
  auto slash = path.rfind('/');
  if (slash == std::string::npos) return {"/", path};
  return {slash == 0 ? "/" : path.substr(0, slash), path.substr(slash + 1)};
}

void put_attr(H5::H5Object& obj, const std::string& name, const std::string& value) {
  H5::StrType t(H5::PredType::C_S1, std::max<std::size_t>(1, value.size()));
  t.setCset(H5T_CSET_UTF8);
  if (obj.attrExists(name)) obj.removeAttr(name);
  H5::Attribute a = obj.createAttribute(name, t, H5::DataSpace(H5S_SCALAR));
  a.write(t, value.empty() ? std::string(" ") : value);
}

template <class T>
void put_num_attr(H5::H5Object& obj, const std::string& name, const H5::PredType& type, T value) {
  if (obj.attrExists(name)) obj.removeAttr(name);
  H5::Attribute a = obj.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  a.write(type, &value);
}

}  // namespace

namespace {

// The HDF5 C++ layer throws H5::Exception, which is not a std::exception: every entry point of the store
// turns it into an InputError naming the file and what failed (a full disk, a corrupted file, ...).
[[noreturn]] void rethrow_hdf5(const std::string& file, const std::string& what, const H5::Exception& e) {
  std::string detail = e.getDetailMsg();
  if (detail.empty()) detail = "HDF5 error";
  throw InputError(file + ": " + what + ": " + detail);
}

std::string errno_text(int err) { return std::error_code(err, std::generic_category()).message(); }

// An existing path that a writer would replace: only a regular file may be replaced (never a device, a
// folder, a FIFO or a socket: renaming onto /dev/full would replace the device node).
void require_replaceable(const std::filesystem::path& p) {
  std::error_code ec;
  const auto st = std::filesystem::symlink_status(p, ec);
  if (ec || st.type() == std::filesystem::file_type::not_found) return;
  auto target = std::filesystem::status(p, ec);
  if (st.type() == std::filesystem::file_type::symlink && !ec &&
      target.type() == std::filesystem::file_type::not_found)
    return;
  if (ec || target.type() != std::filesystem::file_type::regular)
    throw InputError(p.string() +
                     ": exists and is not a regular file (a folder, device, FIFO or socket); refusing to "
                     "replace it");
}

}  // namespace

namespace {
std::mutex g_inputs_mutex;
std::set<std::pair<dev_t, ino_t>> g_inputs;
}  // namespace

void note_input(const std::filesystem::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return;
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  g_inputs.insert({st.st_dev, st.st_ino});
}

void require_not_input(const std::filesystem::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return;
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  if (g_inputs.count({st.st_dev, st.st_ino}))
    throw InputError(p.string() +
                     ": is also an input of this command; refusing to overwrite it (choose "
                     "another output path)");
}

void require_output_path(const std::filesystem::path& p) {
  require_replaceable(p);
  require_not_input(p);
  if (!p.has_parent_path()) return;
  // Walk up to the first existing ancestor: it must be a folder.
  std::filesystem::path a = p.parent_path();
  std::error_code ec;
  while (!a.empty() && !std::filesystem::exists(a, ec)) {
    if (a == a.parent_path()) break;
    a = a.parent_path();
  }
  if (!a.empty() && std::filesystem::exists(a, ec) && !std::filesystem::is_directory(a, ec))
    throw InputError(p.string() + ": " + a.string() + " is not a folder, cannot write under it");
}

namespace {
// Temporaries "<final>.tmp-<pid>" of writers whose process is gone (killed before its commit) are removed
// by the next writer of the same file.
void remove_stale_temps(const std::filesystem::path& final_path) {
  const std::string prefix = final_path.filename().string() + ".tmp-";
  const std::filesystem::path dir = final_path.has_parent_path() ? final_path.parent_path() : ".";
  std::error_code ec;
  for (auto it = std::filesystem::directory_iterator(dir, ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string pid = name.substr(prefix.size());
    if (pid.find_first_not_of("0123456789") != std::string::npos || pid.size() > 9) continue;
    const long id = std::stol(pid);
    std::error_code rc;
    if (id != ::getpid() && ::kill(static_cast<pid_t>(id), 0) != 0 && errno == ESRCH)
      std::filesystem::remove(it->path(), rc);
  }
}
}  // namespace

void make_parent_folders(const std::filesystem::path& p) {
  require_output_path(p);
  if (!p.has_parent_path()) {
    remove_stale_temps(p);
    return;
  }
  std::error_code ec;
  std::filesystem::create_directories(p.parent_path(), ec);
  if (ec)
    throw InputError(p.string() + ": cannot create the folder " + p.parent_path().string() + ": " +
                     ec.message());
  remove_stale_temps(p);
}

void commit_file(const std::filesystem::path& temp, const std::filesystem::path& final_path) {
  std::error_code ec;
  int fd = ::open(temp.c_str(), O_RDONLY);
  if (fd >= 0) {
    const int rc = ::fsync(fd);
    const int err = errno;
    ::close(fd);
    if (rc != 0) {
      std::filesystem::remove(temp, ec);
      throw InputError("cannot write " + final_path.string() + ": " + errno_text(err));
    }
  }
  try {
    require_replaceable(final_path);
  } catch (...) {
    std::filesystem::remove(temp, ec);
    throw;
  }
  std::filesystem::rename(temp, final_path, ec);
  if (ec) {
    const std::string msg = ec.message();
    std::filesystem::remove(temp, ec);
    throw InputError("cannot rename " + temp.string() + " to " + final_path.string() + ": " + msg);
  }
}

void write_text_file(const std::filesystem::path& final_path, const std::string& text) {
  TextFileWriter w(final_path);
  w.write(text);
  w.commit();
}

TextFileWriter::TextFileWriter(std::filesystem::path final_path) : final_(std::move(final_path)) {
  make_parent_folders(final_);
  temp_ = final_;
  temp_ += ".tmp-" + std::to_string(::getpid());
  fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int err = errno;
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
    throw InputError("cannot create " + final_.string() + " (temporary " + temp_.string() +
                     "): " + errno_text(err));
  }
}

TextFileWriter::~TextFileWriter() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

void TextFileWriter::write(std::string_view text) {
  while (!text.empty()) {
    const ssize_t n = ::write(fd_, text.data(), text.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError("cannot write " + final_.string() + ": " + errno_text(errno));
    }
    text.remove_prefix(static_cast<std::size_t>(n));
  }
}

void TextFileWriter::commit() {
  if (committed_) return;
  const int rc = ::close(fd_);
  fd_ = -1;
  if (rc != 0) throw InputError("cannot write " + final_.string() + ": " + errno_text(errno));
  commit_file(temp_, final_);
  committed_ = true;
}

namespace {
// Bob Jenkins' lookup3 hash (hashlittle, public domain), the checksum of HDF5's metadata.
std::uint32_t lookup3(const unsigned char* k, std::size_t length) {
  auto rot = [](std::uint32_t x, int r) { return (x << r) | (x >> (32 - r)); };
  std::uint32_t a, b, c;
  a = b = c = 0xdeadbeefU + static_cast<std::uint32_t>(length);
  auto word = [&](std::size_t i, std::size_t n) {
    std::uint32_t w = 0;
    for (std::size_t j = 0; j < 4 && i + j < n; ++j) w |= static_cast<std::uint32_t>(k[i + j]) << (8 * j);
    return w;
  };
  while (length > 12) {
    a += word(0, 12), b += word(4, 12), c += word(8, 12);
    a -= c, a ^= rot(c, 4), c += b, b -= a, b ^= rot(a, 6), a += c, c -= b, c ^= rot(b, 8), b += a;
    a -= c, a ^= rot(c, 16), c += b, b -= a, b ^= rot(a, 19), a += c, c -= b, c ^= rot(b, 4), b += a;
    length -= 12, k += 12;
  }
  if (length == 0) return c;
  a += word(0, length), b += word(4, length), c += word(8, length);
  c ^= b, c -= rot(b, 14), a ^= c, a -= rot(c, 11), b ^= a, b -= rot(a, 25), c ^= b, c -= rot(b, 16);
  a ^= c, a -= rot(c, 4), b ^= a, b -= rot(a, 14), c ^= b, c -= rot(b, 24);
  return c;
}

// H5Fget_file_image of HDF5 before 1.14.7 clears the superblock's status flags (version 2 and later) in
// the image without recomputing the superblock checksum, so the image fails to open ("incorrect metadata
// checksum"; HDFGroup/hdf5#1915). The checksum covers every byte of the superblock before it: 12 fixed
// bytes and 4 addresses.
void fix_superblock_checksum(std::vector<char>& image) {
  static const unsigned char sig[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (image.size() < 12 || std::memcmp(image.data(), sig, 8) != 0) return;
  const auto version = static_cast<unsigned char>(image[8]);
  if (version < 2) return;  // versions 0 and 1 have no checksum
  const std::size_t offsets = static_cast<unsigned char>(image[9]);
  const std::size_t at = 12 + 4 * offsets;
  if (image.size() < at + 4) return;
  const std::uint32_t sum = lookup3(reinterpret_cast<const unsigned char*>(image.data()), at);
  for (int j = 0; j < 4; ++j)
    image[at + static_cast<std::size_t>(j)] = static_cast<char>((sum >> (8 * j)) & 0xff);
}

// The image opens in HDF5 (read-only, in memory): what commit() writes is a file the library accepts.
bool image_opens(std::vector<char>& image) {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0) return false;
  hid_t f = -1;
  if (H5Pset_fapl_core(fapl, 1 << 16, 0) >= 0 && H5Pset_file_image(fapl, image.data(), image.size()) >= 0)
    f = H5Fopen("stockline-image-check", H5F_ACC_RDONLY, fapl);
  H5Pclose(fapl);
  if (f < 0) return false;
  H5Fclose(f);
  return true;
}
}  // namespace

struct H5Writer::Impl {
  // The file is built in memory (HDF5's core driver without a backing store) and its image written to disk
  // by commit() with checked POSIX writes: a full disk is then an error of ours, never a failure inside
  // HDF5's own flush and close, which leave the library in a state it does not survive (a second close, or
  // the close at exit, segfaults).
  std::unique_ptr<H5::H5File> file;
  H5::H5File& f() {
    if (!file) throw InputError("H5Writer: the file is already closed");
    return *file;
  }
};

H5Writer::H5Writer(std::filesystem::path final_path)
    : impl_(std::make_unique<Impl>()), final_(std::move(final_path)) {
  make_parent_folders(final_);
  temp_ = final_;
  temp_ += ".tmp-" + std::to_string(::getpid());
  try {
    H5::FileAccPropList fapl;
    H5Pset_fapl_core(fapl.getId(), std::size_t{1} << 20, 0);
    // The 1.8 file format: its superblock, object headers, attribute and link storage carry checksums, so
    // a damaged byte in the metadata is refused by the library with an error instead of being parsed
    // (the earliest format, HDF5's default, has none: a flipped size made it ask for 2^55 bytes). Files
    // stay readable by HDF5 1.8 and later.
    if (H5Pset_libver_bounds(fapl.getId(), H5F_LIBVER_V18, H5F_LIBVER_V18) < 0)
      throw InputError("cannot create " + final_.string() + ": HDF5 refuses the 1.8 file format");
    impl_->file =
        std::make_unique<H5::H5File>(temp_.string(), H5F_ACC_TRUNC, H5::FileCreatPropList::DEFAULT, fapl);
  } catch (const H5::Exception& e) {
    throw InputError("cannot create " + final_.string() + " (in memory): " + e.getDetailMsg());
  }
}

H5Writer::~H5Writer() {
  if (committed_) return;
  if (impl_->file) {
    try {
      impl_->file->close();
    } catch (...) {
    }
    impl_->file.reset();
  }
  std::error_code ec;
  std::filesystem::remove(temp_, ec);
}

template <class F>
void H5Writer::guard(const std::string& what, F&& f) {
  try {
    f();
  } catch (const H5::Exception& e) {
    rethrow_hdf5(final_.string(), "cannot write " + what, e);
  }
}

void H5Writer::provenance(const Provenance& p) {
  attr("/", "stockline_version", std::string(version()));
  attr("/", "git_revision", std::string(git_revision()));
  attr("/", "created_utc", utc_now_iso8601());
  attr("/", "command", p.command);
  attr("/", "config_source", p.config_source);
  attr("/", "config_text", p.config_text);
  attr("/", "seed", static_cast<std::int64_t>(p.seed));
  attr("/", "units_system",
       std::string("SI (m, kg, s, rad) unless a dataset's units attribute says otherwise"));
}

namespace {
template <class T>
void write_impl(H5::H5File& file, const std::string& path, std::span<const T> data, const H5::PredType& type,
                std::string_view units, std::string_view description, std::vector<std::size_t> dims) {
  if (units.empty()) throw std::logic_error("H5Writer: dataset " + path + " written without units");
  if (dims.empty()) dims = {data.size()};
  std::size_t n = 1;
  for (auto d : dims) n *= d;
  if (n != data.size()) throw std::logic_error("H5Writer: dims do not match data size for " + path);
  auto [parent, name] = split_path(path);
  H5::Group g = ensure_group(file, parent);
  if (H5Lexists(g.getId(), name.c_str(), H5P_DEFAULT) > 0) g.unlink(name);
  std::vector<hsize_t> hd(dims.begin(), dims.end());
  H5::DataSpace space(static_cast<int>(hd.size()), hd.data());
  H5::DataSet ds = g.createDataSet(name, type, space);
  if (n > 0) ds.write(data.data(), type);
  put_attr(ds, "units", std::string(units));
  if (!description.empty()) put_attr(ds, "description", std::string(description));
}
}  // namespace

void H5Writer::write(const std::string& path, std::span<const double> data, std::string_view units,
                     std::string_view description, std::vector<std::size_t> dims) {
  guard(path, [&] {
    write_impl(impl_->f(), path, data, H5::PredType::NATIVE_DOUBLE, units, description, std::move(dims));
  });
}
void H5Writer::write(const std::string& path, std::span<const std::int64_t> data, std::string_view units,
                     std::string_view description, std::vector<std::size_t> dims) {
  guard(path, [&] {
    write_impl(impl_->f(), path, data, H5::PredType::NATIVE_INT64, units, description, std::move(dims));
  });
}
void H5Writer::write_scalar(const std::string& path, double value, std::string_view units,
                            std::string_view description) {
  if (units.empty()) throw std::logic_error("H5Writer: dataset " + path + " written without units");
  guard(path, [&] {
    auto [parent, name] = split_path(path);
    H5::Group g = ensure_group(impl_->f(), parent);
    if (H5Lexists(g.getId(), name.c_str(), H5P_DEFAULT) > 0) g.unlink(name);
    H5::DataSet ds = g.createDataSet(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR));
    ds.write(&value, H5::PredType::NATIVE_DOUBLE);
    put_attr(ds, "units", std::string(units));
    if (!description.empty()) put_attr(ds, "description", std::string(description));
  });
}
void H5Writer::write_string(const std::string& path, const std::string& value, std::string_view description) {
  write_strings(path, {value}, description);
}
void H5Writer::write_strings(const std::string& path, const std::vector<std::string>& values,
                             std::string_view description) {
  guard(path, [&] {
    auto [parent, name] = split_path(path);
    H5::Group g = ensure_group(impl_->f(), parent);
    if (H5Lexists(g.getId(), name.c_str(), H5P_DEFAULT) > 0) g.unlink(name);
    // Fixed-length strings (the longest value's size, shorter ones padded with NUL): variable-length ones
    // live in the global heap, the one metadata structure without a checksum, whose object sizes HDF5 1.10
    // trusts when it copies them out.
    std::size_t width = 1;
    for (const auto& v : values) width = std::max(width, v.size());
    H5::StrType t(H5::PredType::C_S1, width);
    t.setCset(H5T_CSET_UTF8);
    t.setStrpad(H5T_STR_NULLPAD);
    hsize_t n = values.size();
    H5::DataSpace space(1, &n);
    H5::DataSet ds = g.createDataSet(name, t, space);
    std::vector<char> buf(values.size() * width, '\0');
    for (std::size_t i = 0; i < values.size(); ++i)
      std::copy(values[i].begin(), values[i].end(), buf.begin() + static_cast<std::ptrdiff_t>(i * width));
    if (n) ds.write(buf.data(), t);
    put_attr(ds, "units", "text");
    if (!description.empty()) put_attr(ds, "description", std::string(description));
  });
}

namespace {
bool is_dataset(hid_t file, const std::string& path) {
  hid_t id = H5Oopen(file, path.c_str(), H5P_DEFAULT);
  if (id < 0) return false;
  const bool ds = H5Iget_type(id) == H5I_DATASET;
  H5Oclose(id);
  return ds;
}

template <class F>
void with_object(H5::H5File& file, const std::string& path, F&& f) {
  if (path.empty() || path == "/") {
    H5::Group g = file.openGroup("/");
    f(g);
    return;
  }
  if (H5Lexists(file.getId(), path.c_str(), H5P_DEFAULT) > 0) {
    if (is_dataset(file.getId(), path)) {
      H5::DataSet d = file.openDataSet(path);
      f(d);
      return;
    }
  }
  H5::Group g = ensure_group(file, path);
  f(g);
}
}  // namespace

void H5Writer::attr(const std::string& path, const std::string& name, const std::string& value) {
  guard(path + " attribute " + name,
        [&] { with_object(impl_->f(), path, [&](H5::H5Object& o) { put_attr(o, name, value); }); });
}
void H5Writer::attr(const std::string& path, const std::string& name, double value) {
  guard(path + " attribute " + name, [&] {
    with_object(impl_->f(), path,
                [&](H5::H5Object& o) { put_num_attr(o, name, H5::PredType::NATIVE_DOUBLE, value); });
  });
}
void H5Writer::attr(const std::string& path, const std::string& name, std::int64_t value) {
  guard(path + " attribute " + name, [&] {
    with_object(impl_->f(), path,
                [&](H5::H5Object& o) { put_num_attr(o, name, H5::PredType::NATIVE_INT64, value); });
  });
}

void H5Writer::commit() {
  if (committed_) return;
  std::vector<char> image;
  try {
    H5::H5File& f = impl_->f();
    f.flush(H5F_SCOPE_GLOBAL);
    const ssize_t size = H5Fget_file_image(f.getId(), nullptr, 0);
    if (size < 0) throw InputError(final_.string() + ": cannot take the HDF5 file image");
    image.resize(static_cast<std::size_t>(size));
    if (size > 0 && H5Fget_file_image(f.getId(), image.data(), image.size()) < 0)
      throw InputError(final_.string() + ": cannot take the HDF5 file image");
    f.close();
    impl_->file.reset();
  } catch (const H5::Exception& e) {
    rethrow_hdf5(final_.string(), "cannot write", e);
  }
  fix_superblock_checksum(image);
  if (!image_opens(image))
    throw std::runtime_error("H5Writer: the HDF5 image of " + final_.string() + " does not open again");
  // The image goes to the temporary with every write checked, then fsync and rename (commit_file): a
  // full disk removes the temporary and keeps any older file under the final name.
  const int fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError("cannot create " + temp_.string() + ": " + errno_text(errno));
  std::size_t done = 0;
  while (done < image.size()) {
    const ssize_t n = ::write(fd, image.data() + done, image.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : ENOSPC;
      ::close(fd);
      std::error_code ec;
      std::filesystem::remove(temp_, ec);
      throw InputError("cannot write " + final_.string() + ": " + errno_text(err));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
    throw InputError("cannot write " + final_.string() + ": " + errno_text(err));
  }
  commit_file(temp_, final_);
  committed_ = true;
}

// ---------------------------------------------------------------- reader

struct H5Reader::Impl {
  H5::H5File file;
};

namespace {

// RAII for C-API handles.
struct Hid {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Hid(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() {
    if (id >= 0 && close) close(id);
  }
  bool ok() const { return id >= 0; }
};

const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER:
      return "integers";
    case H5T_FLOAT:
      return "floating-point numbers";
    case H5T_STRING:
      return "strings";
    case H5T_COMPOUND:
      return "a compound type";
    case H5T_ENUM:
      return "an enumeration";
    case H5T_ARRAY:
      return "an array type";
    case H5T_VLEN:
      return "a variable-length sequence";
    case H5T_REFERENCE:
      return "references";
    case H5T_OPAQUE:
      return "opaque data";
    case H5T_BITFIELD:
      return "a bit field";
    default:
      return "an unknown type";
  }
}

}  // namespace

std::size_t H5Reader::max_elements() {
  static const std::size_t v = [] {
    if (const char* e = std::getenv("STOCKLINE_MAX_READ_ELEMENTS")) {
      char* end = nullptr;
      const unsigned long long x = std::strtoull(e, &end, 10);
      if (end && *end == '\0' && x > 0) return static_cast<std::size_t>(x);
    }
    return static_cast<std::size_t>(1) << 28;  // 2 GiB of doubles
  }();
  return v;
}

void H5Reader::fail(const std::string& object, const std::string& message) const {
  throw InputError(path_.string() + ": " + object + ": " + message);
}

H5Reader::H5Reader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()), path_(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path.string() + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path.string() + ": is a folder, not a file");
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(path.string() +
                     ": not a regular file (a device, FIFO or socket), expected an HDF5 file");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path.string() + ": not an HDF5 file");
  try {
    impl_->file = H5::H5File(path.string(), H5F_ACC_RDONLY);
  } catch (const H5::Exception& e) {
    throw InputError(path.string() + ": cannot open: " + e.getDetailMsg());
  }
}
H5Reader::~H5Reader() = default;

bool H5Reader::exists(const std::string& path) const {
  if (path == "/" || path.empty()) return true;
  if (path.front() != '/') fail(path, "not an absolute object path");
  // Check each prefix: H5Lexists fails on a missing intermediate group. Links that do not lead to an object
  // of this file (external, dangling, user-defined) are refused.
  const hid_t f = impl_->file.getId();
  std::size_t pos = 1;
  while (true) {
    auto slash = path.find('/', pos);
    std::string prefix = path.substr(0, slash);
    if (H5Lexists(f, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    H5L_info_t li;
    if (H5Lget_info(f, prefix.c_str(), &li, H5P_DEFAULT) < 0) fail(prefix, "cannot read the link");
    if (li.type == H5L_TYPE_EXTERNAL) fail(prefix, "is an external link to another file; not followed");
    if (li.type != H5L_TYPE_HARD && li.type != H5L_TYPE_SOFT)
      fail(prefix, "is a user-defined link; not followed");
    if (li.type == H5L_TYPE_SOFT && H5Oexists_by_name(f, prefix.c_str(), H5P_DEFAULT) <= 0)
      fail(prefix, "is a dangling soft link");
    if (slash == std::string::npos) return true;
    if (slash + 1 < path.size()) {
      // An intermediate object must be a group.
      Hid o(H5Oopen(f, prefix.c_str(), H5P_DEFAULT), H5Oclose);
      if (!o.ok()) fail(prefix, "cannot be opened (corrupted file?)");
      if (H5Iget_type(o.id) != H5I_GROUP) return false;
    }
    pos = slash + 1;
  }
}

std::vector<std::string> H5Reader::list(const std::string& group) const {
  const std::string g = group.empty() ? "/" : group;
  if (!exists(g)) fail(g, "missing group");
  const hid_t f = impl_->file.getId();
  Hid o(H5Oopen(f, g.c_str(), H5P_DEFAULT), H5Oclose);
  if (!o.ok()) fail(g, "cannot be opened (corrupted file?)");
  if (H5Iget_type(o.id) != H5I_GROUP) fail(g, "expected a group, found a dataset");
  H5G_info_t gi;
  if (H5Gget_info(o.id, &gi) < 0) fail(g, "cannot read the group (corrupted file?)");
  if (gi.nlinks > max_elements())
    fail(g, "declares " + std::to_string(gi.nlinks) + " members, above the limit " +
                std::to_string(max_elements()) + " (STOCKLINE_MAX_READ_ELEMENTS)");
  std::vector<std::string> out;
  for (hsize_t i = 0; i < gi.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(o.id, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) fail(g, "cannot read member " + std::to_string(i) + " (corrupted file?)");
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    if (H5Lget_name_by_idx(o.id, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT) <
        0)
      fail(g, "cannot read member " + std::to_string(i) + " (corrupted file?)");
    name.resize(static_cast<std::size_t>(len));
    out.push_back(std::move(name));
  }
  std::sort(out.begin(), out.end());
  return out;
}

namespace {

// An open dataset with its type class and element count, checked against the reader's limits.
struct OpenDataset {
  hid_t ds = -1, type = -1, space = -1;
  H5T_class_t cls = H5T_NO_CLASS;
  std::size_t n = 0;
  std::vector<hsize_t> dims;
  ~OpenDataset() {
    if (space >= 0) H5Sclose(space);
    if (type >= 0) H5Tclose(type);
    if (ds >= 0) H5Dclose(ds);
  }
};

}  // namespace

namespace detail_reader {
// Opens `path` as a dataset and reads its type and shape; any problem is an InputError through `fail`.
template <class Fail>
void open_dataset(hid_t f, const std::string& path, std::size_t limit, OpenDataset& d, Fail&& fail) {
  Hid o(H5Oopen(f, path.c_str(), H5P_DEFAULT), H5Oclose);
  if (!o.ok()) fail("cannot be opened (corrupted file?)");
  if (H5Iget_type(o.id) != H5I_DATASET) fail("expected a dataset, found a group");
  d.ds = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d.ds < 0) fail("cannot be opened as a dataset (corrupted file?)");
  d.type = H5Dget_type(d.ds);
  if (d.type < 0) fail("cannot read its type (corrupted file?)");
  d.cls = H5Tget_class(d.type);
  d.space = H5Dget_space(d.ds);
  if (d.space < 0) fail("cannot read its dataspace (corrupted file?)");
  const H5S_class_t sc = H5Sget_simple_extent_type(d.space);
  if (sc == H5S_NULL) return;
  if (sc != H5S_SCALAR && sc != H5S_SIMPLE) fail("has an unknown dataspace (corrupted file?)");
  const int rank = H5Sget_simple_extent_ndims(d.space);
  if (rank < 0 || rank > 32) fail("has an invalid rank (corrupted file?)");
  d.dims.assign(static_cast<std::size_t>(rank), 0);
  if (rank > 0 && H5Sget_simple_extent_dims(d.space, d.dims.data(), nullptr) < 0)
    fail("cannot read its dimensions (corrupted file?)");
  long double total = 1;
  for (auto x : d.dims) total *= static_cast<long double>(x);
  if (total > static_cast<long double>(limit))
    fail("declares " + std::to_string(static_cast<double>(total)) + " elements, above the limit " +
         std::to_string(limit) + " (raise it with STOCKLINE_MAX_READ_ELEMENTS)");
  d.n = static_cast<std::size_t>(total);
}
}  // namespace detail_reader

std::vector<double> H5Reader::doubles(const std::string& path, std::vector<std::size_t>* dims) const {
  if (!exists(path)) fail(path, "missing dataset");
  OpenDataset d;
  auto f = [&](const std::string& m) { fail(path, m); };
  detail_reader::open_dataset(impl_->file.getId(), path, max_elements(), d, f);
  if (d.cls != H5T_FLOAT && d.cls != H5T_INTEGER)
    fail(path, std::string("expected numbers, found ") + class_name(d.cls));
  std::vector<double> out(d.n);
  if (d.n && H5Dread(d.ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(path, "cannot be read as numbers (corrupted file?)");
  if (dims) dims->assign(d.dims.begin(), d.dims.end());
  return out;
}

std::vector<std::int64_t> H5Reader::integers(const std::string& path) const {
  if (!exists(path)) fail(path, "missing dataset");
  OpenDataset d;
  auto f = [&](const std::string& m) { fail(path, m); };
  detail_reader::open_dataset(impl_->file.getId(), path, max_elements(), d, f);
  if (d.cls != H5T_INTEGER) fail(path, std::string("expected integers, found ") + class_name(d.cls));
  std::vector<std::int64_t> out(d.n);
  if (d.n && H5Dread(d.ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(path, "cannot be read as integers (corrupted file?)");
  return out;
}

double H5Reader::scalar(const std::string& path) const {
  auto v = doubles(path);
  if (v.size() != 1) fail(path, "expected a single number, found " + std::to_string(v.size()) + " values");
  return v[0];
}

namespace {
// Variable-length strings live in the file's global heap, whose object sizes HDF5 1.10 trusts when it
// copies them out: a damaged heap makes the read copy past its buffer (a segfault inside the library, not an
// error it reports; seen on byte-flipped calibration histories and refit reports). So the read is made
// first in a forked child that only says whether it finished; the caller reads only after it did. Returns
// false when the child did not end with exit 0 within 60 s (killed by a signal, or under a sanitizer
// ended by its report; a read that HDF5 refuses also ends the child with 1: the caller then reports the
// damaged strings without reading them).
template <class Probe>
bool finishes_in_child(Probe&& probe) {
  const pid_t pid = ::fork();
  if (pid < 0) return true;  // no child to spare: read directly
  if (pid == 0) ::_exit(probe() ? 0 : 1);
  int status = 0;
  for (int k = 0; k < 60000; ++k) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) return WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (w < 0 && errno != EINTR) return true;
    ::usleep(1000);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return false;
}

// Strings from a dataset or attribute of string type, variable or fixed length. `read` reads into a
// buffer with a memory type.
template <class Read, class Fail>
std::vector<std::string> read_strings(hid_t ftype, hid_t space, std::size_t n, Read&& read, Fail&& fail) {
  std::vector<std::string> out;
  if (n == 0) return out;
  const htri_t var = H5Tis_variable_str(ftype);
  if (var < 0) fail("cannot read its string type (corrupted file?)");
  Hid mem(H5Tcopy(ftype), H5Tclose);
  if (!mem.ok()) fail("cannot read its string type (corrupted file?)");
  if (var > 0) {
    std::vector<char*> ptrs(n, nullptr);
    if (!finishes_in_child([&] {
          if (read(mem.id, static_cast<void*>(ptrs.data())) < 0) return false;
          H5Dvlen_reclaim(mem.id, space, H5P_DEFAULT, ptrs.data());
          return true;
        }))
      fail(
          "has damaged variable-length strings: they cannot be read, or reading them crashes the HDF5 "
          "library (corrupted file?)");
    if (read(mem.id, static_cast<void*>(ptrs.data())) < 0)
      fail("cannot be read as strings (corrupted file?)");
    for (auto* p : ptrs) out.emplace_back(p ? p : "");
    H5Dvlen_reclaim(mem.id, space, H5P_DEFAULT, ptrs.data());
  } else {
    const std::size_t size = H5Tget_size(ftype);
    if (size == 0 || size > (std::size_t{1} << 30) / std::max<std::size_t>(n, 1))
      fail("has an invalid string size (corrupted file?)");
    std::vector<char> buf(n * size);
    if (read(mem.id, static_cast<void*>(buf.data())) < 0) fail("cannot be read as strings (corrupted file?)");
    for (std::size_t i = 0; i < n; ++i) {
      const char* b = buf.data() + i * size;
      std::size_t len = 0;
      while (len < size && b[len] != '\0') ++len;
      std::string s(b, len);
      if (H5Tget_strpad(ftype) == H5T_STR_SPACEPAD)
        while (!s.empty() && s.back() == ' ') s.pop_back();
      out.push_back(std::move(s));
    }
  }
  return out;
}
}  // namespace

std::vector<std::string> H5Reader::strings(const std::string& path) const {
  if (!exists(path)) fail(path, "missing dataset");
  OpenDataset d;
  auto f = [&](const std::string& m) { fail(path, m); };
  detail_reader::open_dataset(impl_->file.getId(), path, max_elements(), d, f);
  if (d.cls != H5T_STRING) fail(path, std::string("expected strings, found ") + class_name(d.cls));
  return read_strings(
      d.type, d.space, d.n,
      [&](hid_t mem, void* buf) { return H5Dread(d.ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); }, f);
}

std::string H5Reader::string(const std::string& path) const {
  auto v = strings(path);
  if (v.size() > 1) fail(path, "expected one string, found " + std::to_string(v.size()));
  return v.empty() ? std::string() : v[0];
}

bool H5Reader::has_attr(const std::string& path, const std::string& name) const {
  if (!exists(path)) return false;
  const std::string p = path.empty() ? "/" : path;
  const htri_t e = H5Aexists_by_name(impl_->file.getId(), p.c_str(), name.c_str(), H5P_DEFAULT);
  if (e < 0) fail(p, "cannot read its attributes (corrupted file?)");
  return e > 0;
}

namespace {
// An open attribute with one element, checked: scalar or a one-element simple dataspace.
struct OpenAttr {
  hid_t a = -1, type = -1, space = -1;
  H5T_class_t cls = H5T_NO_CLASS;
  ~OpenAttr() {
    if (space >= 0) H5Sclose(space);
    if (type >= 0) H5Tclose(type);
    if (a >= 0) H5Aclose(a);
  }
};
template <class Fail>
void open_single_attr(hid_t f, const std::string& path, const std::string& name, OpenAttr& at, Fail&& fail) {
  at.a = H5Aopen_by_name(f, path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (at.a < 0) fail("cannot be opened (corrupted file?)");
  at.type = H5Aget_type(at.a);
  at.space = H5Aget_space(at.a);
  if (at.type < 0 || at.space < 0) fail("cannot read its type or shape (corrupted file?)");
  at.cls = H5Tget_class(at.type);
  const H5S_class_t sc = H5Sget_simple_extent_type(at.space);
  const hssize_t n = H5Sget_simple_extent_npoints(at.space);
  if (sc == H5S_NULL || n != 1)
    fail("expected a single value, found " +
         (sc == H5S_NULL ? std::string("no value") : std::to_string(n) + " values (an array)"));
}
}  // namespace

std::string H5Reader::attr_string(const std::string& path, const std::string& name) const {
  const std::string p = path.empty() ? "/" : path;
  if (!has_attr(p, name)) fail(p, "missing attribute " + name);
  OpenAttr at;
  auto f = [&](const std::string& m) { fail(p, "attribute " + name + ": " + m); };
  open_single_attr(impl_->file.getId(), p, name, at, f);
  if (at.cls != H5T_STRING) f(std::string("expected a string, found ") + class_name(at.cls));
  auto v = read_strings(
      at.type, at.space, 1, [&](hid_t mem, void* buf) { return H5Aread(at.a, mem, buf); }, f);
  return v.empty() ? std::string() : v[0];
}

double H5Reader::attr_double(const std::string& path, const std::string& name) const {
  const std::string p = path.empty() ? "/" : path;
  if (!has_attr(p, name)) fail(p, "missing attribute " + name);
  OpenAttr at;
  auto f = [&](const std::string& m) { fail(p, "attribute " + name + ": " + m); };
  open_single_attr(impl_->file.getId(), p, name, at, f);
  if (at.cls != H5T_FLOAT && at.cls != H5T_INTEGER)
    f(std::string("expected a number, found ") + class_name(at.cls));
  double v = 0;
  if (H5Aread(at.a, H5T_NATIVE_DOUBLE, &v) < 0) f("cannot be read as a number (corrupted file?)");
  return v;
}

std::string H5Reader::units(const std::string& path) const { return attr_string(path, "units"); }

}  // namespace stockline::core
