// Malformed HDF5 inputs for the robustness suite (tests/robustness/robustness.py): copies a valid result
// file and breaks one thing in it with the HDF5 C API, the way a wrong-schema writer or a damaged file
// would.
//   make_bad_h5 list FILE                 prints "G path", "D path" and "A path name" lines
//   make_bad_h5 make SRC OUT OP ARG...    copies SRC to OUT and applies OP:
//     attr-string PATH NAME   the attribute becomes the string "thirty"
//     attr-array PATH NAME    the attribute becomes an array of two numbers
//     attr-int-string PATH NAME the attribute becomes an integer 7 where a string may be expected
//     attr-delete PATH NAME   the attribute is removed
//     ds-string PATH          the dataset becomes a string dataset
//     ds-2d PATH              the dataset becomes a 2 x 2 array of numbers
//     ds-int PATH             the dataset becomes integers
//     ds-huge PATH            the dataset declares 2e9 elements (never allocated)
//     ds-delete PATH          the dataset is removed
//     ds-value PATH V         every element becomes V (nan, 1e300, -1, 0)
//     ds-empty PATH           the dataset has no elements
//     dangling PATH           the object is replaced by a soft link to a missing object
//     external PATH           the object is replaced by an external link into another file
//     as-dataset PATH         the group becomes a dataset of numbers
//     empty-group PATH        the group loses every member
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

int fail(const std::string& m) {
  std::fprintf(stderr, "make_bad_h5: %s\n", m.c_str());
  return 2;
}

herr_t list_attr(hid_t loc, const char* name, const H5A_info_t*, void* data) {
  const std::string& path = *static_cast<std::string*>(data);
  (void)loc;
  std::printf("A %s %s\n", path.c_str(), name);
  return 0;
}

herr_t list_obj(hid_t root, const char* name, const H5O_info_t* info, void*) {
  std::string path = std::string("/") + (std::string(name) == "." ? "" : name);
  if (info->type == H5O_TYPE_GROUP) std::printf("G %s\n", path.c_str());
  if (info->type == H5O_TYPE_DATASET) std::printf("D %s\n", path.c_str());
  hid_t o = H5Oopen(root, name, H5P_DEFAULT);
  if (o >= 0) {
    H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_INC, nullptr, list_attr, &path);
    H5Oclose(o);
  }
  return 0;
}

void remove_link(hid_t f, const std::string& path) {
  if (H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0) H5Ldelete(f, path.c_str(), H5P_DEFAULT);
}

hid_t string_type() {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  return t;
}

bool put_doubles(hid_t f, const std::string& path, const std::vector<hsize_t>& dims, double v) {
  hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t d = H5Dcreate2(f, path.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  hsize_t n = 1;
  for (auto x : dims) n *= x;
  std::vector<double> data(n, v);
  bool ok =
      d >= 0 && (n == 0 || H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0);
  if (d >= 0) H5Dclose(d);
  H5Sclose(sp);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (argc >= 3 && std::string(argv[1]) == "list") {
    hid_t f = H5Fopen(argv[2], H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return fail(std::string("cannot open ") + argv[2]);
    H5Ovisit(f, H5_INDEX_NAME, H5_ITER_INC, list_obj, nullptr);
    H5Fclose(f);
    return 0;
  }
  if (argc < 6 || std::string(argv[1]) != "make")
    return fail("usage: list FILE | make SRC OUT OP PATH [ARG]");
  const std::string src = argv[2], out = argv[3], op = argv[4], path = argv[5];
  const std::string arg = argc > 6 ? argv[6] : "";
  std::error_code ec;
  std::filesystem::copy_file(src, out, std::filesystem::copy_options::overwrite_existing, ec);
  if (ec) return fail("cannot copy " + src + " to " + out + ": " + ec.message());
  hid_t f = H5Fopen(out.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (f < 0) return fail("cannot open " + out);
  bool ok = true;
  if (op.rfind("attr-", 0) == 0) {
    const std::string name = arg;
    if (H5Aexists_by_name(f, path.c_str(), name.c_str(), H5P_DEFAULT) > 0)
      H5Adelete_by_name(f, path.c_str(), name.c_str(), H5P_DEFAULT);
    if (op == "attr-string") {
      hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, 6);
      hid_t sp = H5Screate(H5S_SCALAR);
      hid_t a =
          H5Acreate_by_name(f, path.c_str(), name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      ok = a >= 0 && H5Awrite(a, t, "thirty") >= 0;
      if (a >= 0) H5Aclose(a);
      H5Sclose(sp);
      H5Tclose(t);
    } else if (op == "attr-array" || op == "attr-int-string") {
      const bool arr = op == "attr-array";
      hsize_t two = 2;
      hid_t sp = arr ? H5Screate_simple(1, &two, nullptr) : H5Screate(H5S_SCALAR);
      hid_t a = H5Acreate_by_name(f, path.c_str(), name.c_str(), arr ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT, sp,
                                  H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      const double dv[2] = {30.0, 31.0};
      const int iv = 7;
      ok = a >= 0 && (arr ? H5Awrite(a, H5T_NATIVE_DOUBLE, dv) : H5Awrite(a, H5T_NATIVE_INT, &iv)) >= 0;
      if (a >= 0) H5Aclose(a);
      H5Sclose(sp);
    } else if (op == "attr-text") {
      // ARG is NAME=VALUE: a string attribute with another value (a `kind` naming another result kind).
      const auto eq = arg.find('=');
      if (eq == std::string::npos) {
        ok = false;
      } else {
        const std::string value = arg.substr(eq + 1);
        H5Adelete_by_name(f, path.c_str(), arg.substr(0, eq).c_str(), H5P_DEFAULT);
        hid_t t = H5Tcopy(H5T_C_S1);
        H5Tset_size(t, std::max<std::size_t>(1, value.size()));
        hid_t sp = H5Screate(H5S_SCALAR);
        hid_t a = H5Acreate_by_name(f, path.c_str(), arg.substr(0, eq).c_str(), t, sp, H5P_DEFAULT,
                                    H5P_DEFAULT, H5P_DEFAULT);
        ok = a >= 0 && H5Awrite(a, t, value.c_str()) >= 0;
        if (a >= 0) H5Aclose(a);
        H5Sclose(sp);
        H5Tclose(t);
      }
    } else if (op != "attr-delete") {
      ok = false;
    }
  } else if (op == "ds-string") {
    remove_link(f, path);
    hid_t t = string_type();
    hsize_t n = 2;
    hid_t sp = H5Screate_simple(1, &n, nullptr);
    hid_t d = H5Dcreate2(f, path.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const char* v[2] = {"thirty", "forty"};
    ok = d >= 0 && H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0;
    if (d >= 0) H5Dclose(d);
    H5Sclose(sp);
    H5Tclose(t);
  } else if (op == "ds-2d") {
    remove_link(f, path);
    ok = put_doubles(f, path, {2, 2}, 1.0);
  } else if (op == "ds-int") {
    remove_link(f, path);
    hsize_t n = 3;
    hid_t sp = H5Screate_simple(1, &n, nullptr);
    hid_t d = H5Dcreate2(f, path.c_str(), H5T_NATIVE_INT64, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const long long v[3] = {1, 2, 3};
    ok = d >= 0 && H5Dwrite(d, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0;
    if (d >= 0) H5Dclose(d);
    H5Sclose(sp);
  } else if (op == "ds-huge") {
    remove_link(f, path);
    hsize_t n = 2000000000ULL;
    hid_t sp = H5Screate_simple(1, &n, nullptr);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_alloc_time(dcpl, H5D_ALLOC_TIME_LATE);
    hid_t d = H5Dcreate2(f, path.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    ok = d >= 0;
    if (d >= 0) H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(sp);
  } else if (op == "ds-delete") {
    remove_link(f, path);
  } else if (op == "ds-value" || op == "ds-empty") {
    hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
    std::vector<hsize_t> dims;
    if (d >= 0) {
      hid_t sp = H5Dget_space(d);
      const int rank = H5Sget_simple_extent_ndims(sp);
      dims.assign(static_cast<std::size_t>(std::max(rank, 0)), 0);
      if (rank > 0) H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
      H5Sclose(sp);
      H5Dclose(d);
    }
    remove_link(f, path);
    if (op == "ds-empty") dims = {0};
    if (dims.empty()) dims = {1};
    ok = put_doubles(f, path, dims, op == "ds-empty" ? 0.0 : std::strtod(arg.c_str(), nullptr));
  } else if (op == "dangling") {
    remove_link(f, path);
    ok = H5Lcreate_soft("/no/such/object", f, path.c_str(), H5P_DEFAULT, H5P_DEFAULT) >= 0;
  } else if (op == "external") {
    remove_link(f, path);
    ok = H5Lcreate_external("other-file.h5", "/data", f, path.c_str(), H5P_DEFAULT, H5P_DEFAULT) >= 0;
  } else if (op == "as-dataset") {
    remove_link(f, path);
    ok = put_doubles(f, path, {3}, 1.0);
  } else if (op == "empty-group") {
    remove_link(f, path);
    hid_t g = H5Gcreate2(f, path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ok = g >= 0;
    if (g >= 0) H5Gclose(g);
  } else {
    H5Fclose(f);
    return fail("unknown operation " + op);
  }
  H5Fclose(f);
  if (!ok) return fail(op + " " + path + " " + arg + " failed on " + out);
  return 0;
}
