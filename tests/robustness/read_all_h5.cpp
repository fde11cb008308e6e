// read_all_h5 FILE...: every object of each file read through core::H5Reader in every way it offers
// (datasets as numbers, integers, scalar, string, strings and units; attributes as string and number),
// whatever the object holds. The robustness suite runs it on its damaged HDF5 files, in the release build
// and under the asan preset: every read either returns or throws core::InputError (the file named); anything
// else (another exception, a crash, a sanitizer report) is a failure. Prints one line per file: reads made,
// reads refused. Exit 0 when every file behaved, 1 when one threw something other than an InputError.
#include <hdf5.h>

#include <cstdio>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "stockline/core/errors.hpp"
#include "stockline/core/store.hpp"

namespace {

// Attribute names of one object, by the C API (H5Reader reads attributes by name only).
std::vector<std::string> attribute_names(const std::string& file, const std::string& path) {
  std::vector<std::string> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  const hid_t o = H5Oopen(f, path.c_str(), H5P_DEFAULT);
  if (o >= 0) {
    hsize_t idx = 0;
    H5Aiterate2(
        o, H5_INDEX_NAME, H5_ITER_INC, &idx,
        [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
          static_cast<std::vector<std::string>*>(data)->emplace_back(name);
          return 0;
        },
        &out);
    H5Oclose(o);
  }
  H5Fclose(f);
  return out;
}

struct Tally {
  long reads = 0, refused = 0, other = 0;
  std::string first_other;
};

void attempt(Tally& t, const std::function<void()>& read) {
  ++t.reads;
  try {
    read();
  } catch (const stockline::core::InputError&) {
    ++t.refused;
  } catch (const std::exception& e) {
    if (t.other++ == 0) t.first_other = e.what();
  } catch (...) {
    if (t.other++ == 0) t.first_other = "an exception that is not a std::exception";
  }
}

void walk(const stockline::core::H5Reader& r, const std::string& file, const std::string& path, Tally& t,
          int depth) {
  for (const auto& a : attribute_names(file, path)) {
    attempt(t, [&] { (void)r.attr_string(path, a); });
    attempt(t, [&] { (void)r.attr_double(path, a); });
    attempt(t, [&] { (void)r.has_attr(path, a); });
  }
  std::vector<std::string> members;
  bool group = false;
  attempt(t, [&] {
    members = r.list(path);
    group = true;
  });
  if (group) {
    if (depth > 32) return;
    for (const auto& m : members) walk(r, file, (path == "/" ? "" : path) + "/" + m, t, depth + 1);
    return;
  }
  attempt(t, [&] { (void)r.exists(path); });
  attempt(t, [&] { (void)r.doubles(path); });
  attempt(t, [&] { (void)r.integers(path); });
  attempt(t, [&] { (void)r.scalar(path); });
  attempt(t, [&] { (void)r.string(path); });
  attempt(t, [&] { (void)r.strings(path); });
  attempt(t, [&] { (void)r.units(path); });
}

}  // namespace

int main(int argc, char** argv) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  int status = 0;
  for (int k = 1; k < argc; ++k) {
    Tally t;
    attempt(t, [&] {
      const stockline::core::H5Reader r(argv[k]);
      walk(r, argv[k], "/", t, 0);
    });
    std::printf("%s: %ld reads, %ld refused, %ld other\n", argv[k], t.reads, t.refused, t.other);
    std::fflush(stdout);
    if (t.other > 0) {
      std::printf("  first: %s\n", t.first_other.c_str());
      status = 1;
    }
  }
  return status;
}
