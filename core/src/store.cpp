#include "stockline/core/store.hpp"

#include <H5Cpp.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>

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

struct H5Writer::Impl {
  H5::H5File file;
};

H5Writer::H5Writer(std::filesystem::path final_path)
    : impl_(std::make_unique<Impl>()), final_(std::move(final_path)) {
  if (final_.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(final_.parent_path(), ec);
  }
  temp_ = final_;
  temp_ += ".tmp-" + std::to_string(::getpid());
  try {
    impl_->file = H5::H5File(temp_.string(), H5F_ACC_TRUNC);
  } catch (const H5::Exception& e) {
    throw InputError("cannot create " + final_.string() + " (temporary " + temp_.string() +
                     "): " + e.getDetailMsg());
  }
}

H5Writer::~H5Writer() {
  if (committed_) return;
  try {
    impl_->file.close();
  } catch (...) {
  }
  std::error_code ec;
  std::filesystem::remove(temp_, ec);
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
  write_impl(impl_->file, path, data, H5::PredType::NATIVE_DOUBLE, units, description, std::move(dims));
}
void H5Writer::write(const std::string& path, std::span<const std::int64_t> data, std::string_view units,
                     std::string_view description, std::vector<std::size_t> dims) {
  write_impl(impl_->file, path, data, H5::PredType::NATIVE_INT64, units, description, std::move(dims));
}
void H5Writer::write_scalar(const std::string& path, double value, std::string_view units,
                            std::string_view description) {
  if (units.empty()) throw std::logic_error("H5Writer: dataset " + path + " written without units");
  auto [parent, name] = split_path(path);
  H5::Group g = ensure_group(impl_->file, parent);
  if (H5Lexists(g.getId(), name.c_str(), H5P_DEFAULT) > 0) g.unlink(name);
  H5::DataSet ds = g.createDataSet(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR));
  ds.write(&value, H5::PredType::NATIVE_DOUBLE);
  put_attr(ds, "units", std::string(units));
  if (!description.empty()) put_attr(ds, "description", std::string(description));
}
void H5Writer::write_string(const std::string& path, const std::string& value, std::string_view description) {
  write_strings(path, {value}, description);
}
void H5Writer::write_strings(const std::string& path, const std::vector<std::string>& values,
                             std::string_view description) {
  auto [parent, name] = split_path(path);
  H5::Group g = ensure_group(impl_->file, parent);
  if (H5Lexists(g.getId(), name.c_str(), H5P_DEFAULT) > 0) g.unlink(name);
  H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
  t.setCset(H5T_CSET_UTF8);
  hsize_t n = values.size();
  H5::DataSpace space(1, &n);
  H5::DataSet ds = g.createDataSet(name, t, space);
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  if (n) ds.write(ptrs.data(), t);
  put_attr(ds, "units", "text");
  if (!description.empty()) put_attr(ds, "description", std::string(description));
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
  with_object(impl_->file, path, [&](H5::H5Object& o) { put_attr(o, name, value); });
}
void H5Writer::attr(const std::string& path, const std::string& name, double value) {
  with_object(impl_->file, path,
              [&](H5::H5Object& o) { put_num_attr(o, name, H5::PredType::NATIVE_DOUBLE, value); });
}
void H5Writer::attr(const std::string& path, const std::string& name, std::int64_t value) {
  with_object(impl_->file, path,
              [&](H5::H5Object& o) { put_num_attr(o, name, H5::PredType::NATIVE_INT64, value); });
}

void H5Writer::commit() {
  if (committed_) return;
  impl_->file.flush(H5F_SCOPE_GLOBAL);
  impl_->file.close();
  // fsync so that the rename never exposes an incomplete file after a power loss.
  int fd = ::open(temp_.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  std::error_code ec;
  std::filesystem::rename(temp_, final_, ec);
  if (ec)
    throw InputError("cannot rename " + temp_.string() + " to " + final_.string() + ": " + ec.message());
  committed_ = true;
}

// ---------------------------------------------------------------- reader

struct H5Reader::Impl {
  H5::H5File file;
};

H5Reader::H5Reader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()), path_(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path.string() + ": no such file");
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
  // Check each prefix: H5Lexists fails on a missing intermediate group.
  std::size_t pos = 1;
  while (true) {
    auto slash = path.find('/', pos);
    std::string prefix = path.substr(0, slash);
    if (H5Lexists(impl_->file.getId(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) return true;
    pos = slash + 1;
  }
}

std::vector<std::string> H5Reader::list(const std::string& group) const {
  if (!exists(group)) throw InputError(path_.string() + ": missing group " + group);
  H5::Group g = impl_->file.openGroup(group.empty() ? "/" : group);
  std::vector<std::string> out;
  for (hsize_t i = 0; i < g.getNumObjs(); ++i) out.push_back(g.getObjnameByIdx(i));
  std::sort(out.begin(), out.end());
  return out;
}

namespace {
H5::DataSet open_ds(const H5Reader& r, H5::H5File& f, const std::string& path) {
  if (!r.exists(path)) throw InputError(r.path().string() + ": missing dataset " + path);
  return f.openDataSet(path);
}
}  // namespace

std::vector<double> H5Reader::doubles(const std::string& path, std::vector<std::size_t>* dims) const {
  H5::DataSet ds = open_ds(*this, impl_->file, path);
  H5::DataSpace sp = ds.getSpace();
  int rank = sp.getSimpleExtentNdims();
  std::vector<hsize_t> hd(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) sp.getSimpleExtentDims(hd.data());
  std::size_t n = static_cast<std::size_t>(sp.getSimpleExtentNpoints());
  std::vector<double> out(n);
  if (n) ds.read(out.data(), H5::PredType::NATIVE_DOUBLE);
  if (dims) dims->assign(hd.begin(), hd.end());
  return out;
}

std::vector<std::int64_t> H5Reader::integers(const std::string& path) const {
  H5::DataSet ds = open_ds(*this, impl_->file, path);
  std::size_t n = static_cast<std::size_t>(ds.getSpace().getSimpleExtentNpoints());
  std::vector<std::int64_t> out(n);
  if (n) ds.read(out.data(), H5::PredType::NATIVE_INT64);
  return out;
}

double H5Reader::scalar(const std::string& path) const {
  auto v = doubles(path);
  if (v.size() != 1) throw InputError(path_.string() + ": " + path + " is not a scalar");
  return v[0];
}

std::vector<std::string> H5Reader::strings(const std::string& path) const {
  H5::DataSet ds = open_ds(*this, impl_->file, path);
  H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
  t.setCset(H5T_CSET_UTF8);
  std::size_t n = static_cast<std::size_t>(ds.getSpace().getSimpleExtentNpoints());
  std::vector<char*> ptrs(n, nullptr);
  if (n) ds.read(ptrs.data(), t);
  std::vector<std::string> out;
  for (auto* p : ptrs) out.emplace_back(p ? p : "");
  if (n) {
    H5::DataSpace sp = ds.getSpace();
    H5Dvlen_reclaim(t.getId(), sp.getId(), H5P_DEFAULT, ptrs.data());
  }
  return out;
}

std::string H5Reader::string(const std::string& path) const {
  auto v = strings(path);
  return v.empty() ? std::string() : v[0];
}

namespace {
template <class F>
auto with_read_object(H5::H5File& file, const std::string& path, F&& f) {
  if (path.empty() || path == "/") {
    H5::Group g = file.openGroup("/");
    return f(static_cast<H5::H5Object&>(g));
  }
  if (is_dataset(file.getId(), path)) {
    H5::DataSet d = file.openDataSet(path);
    return f(static_cast<H5::H5Object&>(d));
  }
  H5::Group g = file.openGroup(path);
  return f(static_cast<H5::H5Object&>(g));
}
}  // namespace

bool H5Reader::has_attr(const std::string& path, const std::string& name) const {
  if (!exists(path)) return false;
  return with_read_object(impl_->file, path, [&](H5::H5Object& o) { return o.attrExists(name); });
}

std::string H5Reader::attr_string(const std::string& path, const std::string& name) const {
  if (!has_attr(path, name)) throw InputError(path_.string() + ": missing attribute " + name + " on " + path);
  return with_read_object(impl_->file, path, [&](H5::H5Object& o) {
    H5::Attribute a = o.openAttribute(name);
    std::string s;
    a.read(a.getStrType(), s);
    return s;
  });
}

double H5Reader::attr_double(const std::string& path, const std::string& name) const {
  if (!has_attr(path, name)) throw InputError(path_.string() + ": missing attribute " + name + " on " + path);
  return with_read_object(impl_->file, path, [&](H5::H5Object& o) {
    H5::Attribute a = o.openAttribute(name);
    double v = 0;
    a.read(H5::PredType::NATIVE_DOUBLE, &v);
    return v;
  });
}

std::string H5Reader::units(const std::string& path) const { return attr_string(path, "units"); }

}  // namespace stockline::core
