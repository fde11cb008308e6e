// h5_same [--skip NAME]... A B: exits 0 when two HDF5 files hold the same objects with the same bytes, 1
// (naming the first difference) when not, 2 when a file cannot be read. Every group, dataset and attribute is
// compared by name, datatype class and size, shape and raw bytes (NaN payloads included; strings as their
// text, fixed- or variable-length alike), in both directions. What is allowed to differ between two runs of
// the same inputs is skipped: the provenance attributes that name the build, the time and the command line,
// and wall-clock measurements and what follows from them alone (kVolatile; the accuracy study's /pareto flags
// compare the settings' wall times). `--skip NAME` skips more names the same way (an attribute, dataset or
// group of that name, wherever it is), e.g. the root attributes by which a charging run that stopped early
// differs from a run asked for fewer circles.
#include <hdf5.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace {

std::set<std::string> kVolatile = {"created_utc",
                                   "git_revision",
                                   "stockline_version",
                                   "command",
                                   "config_source",
                                   "wall_time",
                                   "wall_time_s",
                                   "wall_s",
                                   "cpu_time_s",
                                   "particle_steps_per_s",
                                   "pareto"};

struct Blob {
  H5T_class_t cls = H5T_NO_CLASS;
  std::size_t type_size = 0;
  std::vector<hsize_t> dims;
  std::vector<unsigned char> bytes;
  bool is_group = false;
};

std::string leaf(const std::string& path) {
  const auto k = path.find_last_of('/');
  return k == std::string::npos ? path : path.substr(k + 1);
}

// Read an attribute or dataset into bytes in its native memory type (variable-length strings as text).
bool read_blob(hid_t obj, bool attribute, Blob& b) {
  const hid_t type = attribute ? H5Aget_type(obj) : H5Dget_type(obj);
  const hid_t space = attribute ? H5Aget_space(obj) : H5Dget_space(obj);
  if (type < 0 || space < 0) return false;
  b.cls = H5Tget_class(type);
  const int rank = H5Sget_simple_extent_ndims(space);
  b.dims.assign(rank > 0 ? rank : 0, 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, b.dims.data(), nullptr);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  bool ok = true;
  if (b.cls == H5T_STRING && H5Tis_variable_str(type) > 0) {
    std::vector<char*> s(static_cast<std::size_t>(n), nullptr);
    const hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, H5Tget_cset(type));
    ok = (attribute ? H5Aread(obj, mt, s.data())
                    : H5Dread(obj, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data())) >= 0;
    for (char* c : s) {
      if (c) b.bytes.insert(b.bytes.end(), c, c + std::strlen(c));
      b.bytes.push_back(0);
    }
    if (ok) H5Dvlen_reclaim(mt, space, H5P_DEFAULT, s.data());
    H5Tclose(mt);
    b.type_size = 0;
  } else if (b.cls == H5T_STRING) {
    // Fixed-length strings compare as the same text as variable-length ones: what a string holds, not
    // how the file stores it (each value up to its first NUL, trailing blanks of space-padded ones off).
    const std::size_t size = H5Tget_size(type);
    std::vector<char> raw(static_cast<std::size_t>(n) * size, 0);
    const hid_t mt = H5Tcopy(type);
    ok = size > 0 && (attribute ? H5Aread(obj, mt, raw.data())
                                : H5Dread(obj, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data())) >= 0;
    const bool space_pad = H5Tget_strpad(type) == H5T_STR_SPACEPAD;
    for (hssize_t i = 0; ok && i < n; ++i) {
      const char* c = raw.data() + static_cast<std::size_t>(i) * size;
      std::size_t len = 0;
      while (len < size && c[len] != '\0') ++len;
      while (space_pad && len > 0 && c[len - 1] == ' ') --len;
      b.bytes.insert(b.bytes.end(), c, c + len);
      b.bytes.push_back(0);
    }
    H5Tclose(mt);
    b.type_size = 0;
  } else {
    const hid_t mt = H5Tget_native_type(type, H5T_DIR_ASCEND);
    b.type_size = H5Tget_size(mt);
    b.bytes.assign(static_cast<std::size_t>(n) * b.type_size, 0);
    ok = (attribute ? H5Aread(obj, mt, b.bytes.data())
                    : H5Dread(obj, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, b.bytes.data())) >= 0;
    H5Tclose(mt);
  }
  H5Tclose(type);
  H5Sclose(space);
  return ok;
}

struct Walk {
  hid_t file;
  std::map<std::string, Blob>* out;
  bool ok = true;
};

void read_attributes(hid_t obj, const std::string& path, Walk& w) {
  H5O_info_t info;
  if (H5Oget_info2(obj, &info, H5O_INFO_NUM_ATTRS) < 0) {
    w.ok = false;
    return;
  }
  for (hsize_t k = 0; k < info.num_attrs; ++k) {
    const hid_t a = H5Aopen_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, k, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) {
      w.ok = false;
      continue;
    }
    char name[1024] = {0};
    H5Aget_name(a, sizeof name, name);
    if (!kVolatile.count(name)) {
      Blob b;
      if (!read_blob(a, true, b)) w.ok = false;
      (*w.out)[path + "@" + name] = std::move(b);
    }
    H5Aclose(a);
  }
}

herr_t visit(hid_t root, const char* name, const H5O_info_t* info, void* data) {
  auto& w = *static_cast<Walk*>(data);
  const std::string path = std::string("/") + (std::strcmp(name, ".") == 0 ? "" : name);
  if (kVolatile.count(leaf(path))) return 0;
  const hid_t obj = H5Oopen(root, name, H5P_DEFAULT);
  if (obj < 0) {
    w.ok = false;
    return 0;
  }
  Blob b;
  if (info->type == H5O_TYPE_DATASET) {
    if (!read_blob(obj, false, b)) w.ok = false;
  } else {
    b.is_group = true;
  }
  (*w.out)[path] = std::move(b);
  read_attributes(obj, path, w);
  H5Oclose(obj);
  return 0;
}

bool load(const char* file, std::map<std::string, Blob>& out) {
  const hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  Walk w{f, &out};
  if (H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, visit, &w, H5O_INFO_BASIC) < 0) w.ok = false;
  H5Fclose(f);
  return w.ok;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> files;
  for (int k = 1; k < argc; ++k) {
    if (std::strcmp(argv[k], "--skip") == 0 && k + 1 < argc)
      kVolatile.insert(argv[++k]);
    else
      files.push_back(argv[k]);
  }
  if (files.size() != 2) {
    std::fprintf(stderr, "usage: h5_same [--skip NAME]... A.h5 B.h5\n");
    return 2;
  }
  const char* const fa = files[0];
  const char* const fb = files[1];
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::map<std::string, Blob> a, b;
  if (!load(fa, a)) {
    std::fprintf(stderr, "h5_same: cannot read %s\n", fa);
    return 2;
  }
  if (!load(fb, b)) {
    std::fprintf(stderr, "h5_same: cannot read %s\n", fb);
    return 2;
  }
  int differences = 0;
  for (const auto& [path, x] : a) {
    const auto it = b.find(path);
    if (it == b.end()) {
      if (differences++ < 10) std::fprintf(stderr, "only in %s: %s\n", fa, path.c_str());
      continue;
    }
    const Blob& y = it->second;
    if (x.is_group != y.is_group || x.cls != y.cls || x.type_size != y.type_size || x.dims != y.dims) {
      if (differences++ < 10) std::fprintf(stderr, "type or shape differs: %s\n", path.c_str());
      continue;
    }
    if (x.bytes != y.bytes) {
      std::size_t k = 0;
      while (k < x.bytes.size() && k < y.bytes.size() && x.bytes[k] == y.bytes[k]) ++k;
      const std::size_t elem = x.type_size ? k / x.type_size : k;
      if (differences++ < 10) {
        if (x.cls == H5T_FLOAT && x.type_size == 8 && (elem + 1) * 8 <= x.bytes.size() &&
            (elem + 1) * 8 <= y.bytes.size()) {
          double u, v;
          std::memcpy(&u, &x.bytes[elem * 8], 8);
          std::memcpy(&v, &y.bytes[elem * 8], 8);
          std::fprintf(stderr, "bytes differ: %s[%zu]: %.17g against %.17g\n", path.c_str(), elem, u, v);
        } else {
          std::fprintf(stderr, "bytes differ: %s (element %zu)\n", path.c_str(), elem);
        }
      }
    }
  }
  for (const auto& [path, y] : b)
    if (!a.count(path) && differences++ < 10) std::fprintf(stderr, "only in %s: %s\n", fb, path.c_str());
  if (differences) {
    std::fprintf(stderr, "h5_same: %d difference(s) over %zu objects\n", differences, a.size());
    return 1;
  }
  std::printf("h5_same: %zu objects identical\n", a.size());
  return 0;
}
