// The HDF5 store: units on datasets, provenance, and no half-written file under the final name.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string_view>
#include <vector>

#include "stockline/core/errors.hpp"
#include "stockline/core/store.hpp"

namespace fs = std::filesystem;
using stockline::core::H5Reader;
using stockline::core::H5Writer;

namespace {
fs::path temp_dir() {
  fs::path d = fs::temp_directory_path() / ("stockline_store_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(Store, RoundTripWithUnitsAndProvenance) {
  const fs::path f = temp_dir() / "round.h5";
  {
    H5Writer w(f);
    w.provenance({"stockline test", "x.toml", "a = 1\n", 42});
    std::vector<double> r = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
    w.write("/circles/001/stock_line_r", r, "m", "radius of stock-line nodes", {2, 3});
    w.write_scalar("/circles/001/phi_in", 0.6, "rad");
    std::vector<std::int64_t> ids = {3, 1, 2};
    w.write("/ids", ids, "1");
    w.write_strings("/names", {"NA-1", "NA-2"});
    w.attr("/circles", "count", std::int64_t{1});
    EXPECT_FALSE(fs::exists(f)) << "final name must not exist before commit";
    w.commit();
  }
  ASSERT_TRUE(fs::exists(f));
  H5Reader rd(f);
  std::vector<std::size_t> dims;
  auto r = rd.doubles("/circles/001/stock_line_r", &dims);
  ASSERT_EQ(dims, (std::vector<std::size_t>{2, 3}));
  EXPECT_DOUBLE_EQ(r[5], 0.6);
  EXPECT_EQ(rd.units("/circles/001/stock_line_r"), "m");
  EXPECT_EQ(rd.units("/circles/001/phi_in"), "rad");
  EXPECT_DOUBLE_EQ(rd.scalar("/circles/001/phi_in"), 0.6);
  EXPECT_EQ(rd.integers("/ids")[0], 3);
  EXPECT_EQ(rd.strings("/names")[1], "NA-2");
  EXPECT_EQ(rd.attr_string("/", "config_text"), "a = 1\n");
  EXPECT_DOUBLE_EQ(rd.attr_double("/", "seed"), 42.0);
  EXPECT_FALSE(rd.attr_string("/", "stockline_version").empty());
  EXPECT_FALSE(rd.attr_string("/", "git_revision").empty());
  EXPECT_EQ(rd.list("/circles"), (std::vector<std::string>{"001"}));
  EXPECT_FALSE(rd.exists("/circles/002/x"));
  EXPECT_THROW(rd.doubles("/missing"), stockline::core::InputError);
}

TEST(Store, DatasetWithoutUnitsRefused) {
  const fs::path f = temp_dir() / "nounits.h5";
  H5Writer w(f);
  std::vector<double> v = {1};
  EXPECT_THROW(w.write("/x", v, ""), std::logic_error);
}

TEST(Store, UncommittedWriterLeavesNothing) {
  const fs::path f = temp_dir() / "abandoned.h5";
  fs::path tmp;
  {
    H5Writer w(f);
    tmp = w.temp_path();
    std::vector<double> v(100, 1.0);
    w.write("/x", v, "m");
    // The file is built in memory until commit(): nothing on disk yet, under either name.
    EXPECT_FALSE(fs::exists(tmp));
    EXPECT_FALSE(fs::exists(f));
  }  // e.g. an exception unwound past the writer
  EXPECT_FALSE(fs::exists(f));
  EXPECT_FALSE(fs::exists(tmp));
}

TEST(Store, KilledWriterLeavesNoFileUnderFinalNameAndKeepsOldOne) {
  const fs::path dir = temp_dir();
  const fs::path fresh = dir / "killed_fresh.h5";
  const fs::path existing = dir / "killed_existing.h5";
  {
    H5Writer w(existing);
    w.write_scalar("/generation", 1.0, "1");
    w.commit();
  }
  for (const fs::path& target : {fresh, existing}) {
    int pipefd[2];
    ASSERT_EQ(pipe(pipefd), 0);
    pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      close(pipefd[0]);
      H5Writer w(target);
      std::vector<double> big(1 << 20, 2.0);
      w.write("/big", big, "m");
      w.write_scalar("/generation", 2.0, "1");
      char c = 'x';
      (void)!write(pipefd[1], &c, 1);  // tell the parent we are mid-write
      pause();                         // killed here, before commit()
      _exit(0);
    }
    close(pipefd[1]);
    char c;
    ASSERT_EQ(read(pipefd[0], &c, 1), 1);
    close(pipefd[0]);
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status));
    if (target == fresh) {
      EXPECT_FALSE(fs::exists(fresh)) << "a killed writer left a file under the final name";
    } else {
      H5Reader rd(existing);
      EXPECT_DOUBLE_EQ(rd.scalar("/generation"), 1.0) << "the older complete file was damaged";
    }
  }
  for (auto& e : fs::directory_iterator(dir)) {
    // A leftover temporary carries the killed pid in its name, never the final name.
    if (e.path().string().find(".tmp-") != std::string::npos) fs::remove(e.path());
  }
}

TEST(Store, ReaderRefusesNonHdf5) {
  const fs::path f = temp_dir() / "not.h5";
  std::ofstream(f) << "hello";
  EXPECT_THROW(H5Reader{f}, stockline::core::InputError);
  EXPECT_THROW(H5Reader{temp_dir() / "missing.h5"}, stockline::core::InputError);
}

namespace {
// A file with a wrong-shaped or wrong-typed object, written with the C API as another writer might.
fs::path file_with(const std::string& name, const std::function<void(hid_t)>& make) {
  const fs::path f = temp_dir() / name;
  hid_t id = H5Fcreate(f.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  make(id);
  H5Fclose(id);
  return f;
}
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const stockline::core::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Store, ReaderChecksShapeAndTypeBeforeReading) {
  const fs::path f = file_with("shapes.h5", [](hid_t id) {
    hsize_t two = 2;
    hid_t sp = H5Screate_simple(1, &two, nullptr);
    hid_t a = H5Acreate2(id, "phi0_deg", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
    const double v[2] = {30, 31};
    H5Awrite(a, H5T_NATIVE_DOUBLE, v);
    H5Aclose(a);
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, 6);
    hid_t sc = H5Screate(H5S_SCALAR);
    a = H5Acreate2(id, "angle", t, sc, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, "thirty");
    H5Aclose(a);
    hid_t d = H5Dcreate2(id, "/names", t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, "thirtyforty");
    H5Dclose(d);
    hsize_t huge = 2000000000ULL;
    hid_t hs = H5Screate_simple(1, &huge, nullptr);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_alloc_time(dcpl, H5D_ALLOC_TIME_LATE);
    d = H5Dcreate2(id, "/huge", H5T_NATIVE_DOUBLE, hs, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(hs);
    H5Gclose(H5Gcreate2(id, "/circles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    H5Lcreate_soft("/nowhere", id, "/dangling", H5P_DEFAULT, H5P_DEFAULT);
    H5Lcreate_external("other.h5", "/x", id, "/external", H5P_DEFAULT, H5P_DEFAULT);
    H5Tclose(t);
    H5Sclose(sc);
    H5Sclose(sp);
  });
  H5Reader r(f);
  // An array attribute read as one number: refused with what was found (not read into one double).
  const std::string m = message_of([&] { r.attr_double("/", "phi0_deg"); });
  EXPECT_NE(m.find(f.string()), std::string::npos) << m;
  EXPECT_NE(m.find("phi0_deg"), std::string::npos) << m;
  EXPECT_NE(m.find("2 values"), std::string::npos) << m;
  EXPECT_NE(message_of([&] { r.attr_double("/", "angle"); }).find("expected a number, found strings"),
            std::string::npos);
  EXPECT_NE(message_of([&] { r.attr_string("/", "phi0_deg"); }).find("expected a single value"),
            std::string::npos);
  // Fixed-length strings are read (not only the variable-length ones the writer makes).
  EXPECT_EQ(r.strings("/names"), (std::vector<std::string>{"thirty", "forty"}));
  EXPECT_NE(message_of([&] { r.doubles("/names"); }).find("expected numbers, found strings"),
            std::string::npos);
  EXPECT_NE(message_of([&] { r.doubles("/huge"); }).find("above the limit"), std::string::npos);
  EXPECT_NE(message_of([&] { r.doubles("/circles"); }).find("expected a dataset, found a group"),
            std::string::npos);
  EXPECT_NE(message_of([&] { r.list("/names"); }).find("expected a group"), std::string::npos);
  EXPECT_NE(message_of([&] { r.doubles("/dangling"); }).find("dangling"), std::string::npos);
  EXPECT_NE(message_of([&] { r.exists("/external"); }).find("external link"), std::string::npos);
  EXPECT_NE(message_of([&] { r.integers("/huge"); }).find("/huge"), std::string::npos);
}

// A variable-length string whose object in the global heap claims a size far beyond the heap: HDF5 1.10
// copies that many bytes (a segfault in the library); the reader refuses it as a damaged file instead.
TEST(Store, DamagedVariableLengthStringsAreRefusedNotCrashedOn) {
  const fs::path f = file_with("vlen.h5", [](hid_t id) {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    hid_t sc = H5Screate(H5S_SCALAR);
    hid_t d = H5Dcreate2(id, "/text", t, sc, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const char* v = "a variable-length string in the global heap";
    H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v);
    H5Dclose(d);
    H5Sclose(sc);
    H5Tclose(t);
  });
  EXPECT_EQ(H5Reader(f).string("/text"), "a variable-length string in the global heap");
  // The global heap collection: "GCOL", version, 3 reserved, collection size (8); then object 1: index (2),
  // reference count (2), reserved (4), size (8). Its size becomes 2^40 bytes.
  std::string bytes;
  {
    std::ifstream in(f, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto at = bytes.find("GCOL");
  ASSERT_NE(at, std::string::npos);
  const std::uint64_t huge = std::uint64_t{1} << 40;
  for (int k = 0; k < 8; ++k) bytes[at + 24 + k] = static_cast<char>((huge >> (8 * k)) & 0xff);
  {
    std::ofstream out(f, std::ios::binary | std::ios::trunc);
    out << bytes;
  }
  H5Reader r(f);
  const std::string m = message_of([&] { r.string("/text"); });
  EXPECT_NE(m.find(f.string()), std::string::npos) << m;
  EXPECT_NE(m.find("/text"), std::string::npos) << m;
  EXPECT_NE(m.find("damaged variable-length strings"), std::string::npos) << m;
}

TEST(Store, WriterRefusesDevicesFoldersAndInputs) {
  const fs::path d = temp_dir();
  fs::create_directories(d / "folder");
  EXPECT_THROW(H5Writer{d / "folder"}, stockline::core::InputError);
  const fs::path fifo = d / "fifo";
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_THROW(H5Writer{fifo}, stockline::core::InputError);
  const fs::path file = d / "plain.txt";
  std::ofstream(file) << "x";
  EXPECT_THROW(H5Writer{file / "under.h5"}, stockline::core::InputError);
  const fs::path input = d / "input.toml";
  std::ofstream(input) << "a = 1\n";
  stockline::core::note_input(input);
  const std::string m = message_of([&] { H5Writer w(d / "." / "input.toml"); });
  EXPECT_NE(m.find("is also an input"), std::string::npos) << m;
  std::ifstream in(input);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "a = 1\n");
  for (auto& e : fs::directory_iterator(d)) EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos);
}

TEST(Store, StaleTemporariesOfDeadWritersAreRemoved) {
  const fs::path f = temp_dir() / "stale.h5";
  // A pid that is not running (above the kernel's pid limit).
  const fs::path stale = f.string() + ".tmp-999999999";
  std::ofstream(stale) << "half";
  H5Writer w(f);
  w.write_scalar("/x", 1.0, "m");
  w.commit();
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(f));
}

// Files are written in the 1.8 format, whose metadata carries checksums: the file opens in HDF5 (the
// superblock checksum of the in-memory image is right), and a flipped bit anywhere in the superblock or in
// an object header is refused as a damaged file (an InputError), not parsed. Strings are fixed-length (no
// global heap, which has no checksum).
TEST(Store, WrittenMetadataIsChecksummedSoFlippedBytesAreRefused) {
  const fs::path f = temp_dir() / "checksummed.h5";
  {
    H5Writer w(f);
    w.attr("/", "kind", std::string("test"));
    std::vector<double> x = {1.0, 2.0, 3.0};
    w.write("/group/x", x, "m", "positions");
    w.write_strings("/group/names", {"a", "bcd"});
    w.commit();
  }
  std::vector<char> bytes;
  {
    std::ifstream in(f, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  ASSERT_GT(bytes.size(), 48u);
  EXPECT_EQ(bytes[8], 2) << "superblock version";
  {
    H5Reader r(f);
    EXPECT_EQ(r.attr_string("/", "kind"), "test");
    EXPECT_EQ(r.doubles("/group/x").size(), 3u);
    EXPECT_EQ(r.strings("/group/names"), (std::vector<std::string>{"a", "bcd"}));
    const hid_t file = H5Fopen(f.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t ds = H5Dopen2(file, "/group/names", H5P_DEFAULT);
    const hid_t t = H5Dget_type(ds);
    EXPECT_EQ(H5Tis_variable_str(t), 0);
    H5Tclose(t);
    H5Dclose(ds);
    H5Fclose(file);
  }
  // Every byte of the superblock before its checksum, and bytes of each object header ("OHDR").
  std::vector<std::size_t> where;
  for (std::size_t i = 12; i < 44; ++i) where.push_back(i);
  std::size_t headers = 0;
  for (std::size_t i = 0; i + 4 < bytes.size(); ++i)
    if (std::string_view(bytes.data() + i, 4) == "OHDR") {
      ++headers;
      for (std::size_t k : {6u, 9u, 14u, 22u}) where.push_back(i + k);
    }
  EXPECT_GE(headers, 3u);
  const fs::path g = temp_dir() / "flipped.h5";
  for (std::size_t i : where) {
    std::vector<char> b = bytes;
    b[i] = static_cast<char>(b[i] ^ 0x10);
    std::ofstream(g, std::ios::binary | std::ios::trunc)
        .write(b.data(), static_cast<std::streamsize>(b.size()));
    bool refused = false;
    try {
      H5Reader r(g);
      (void)r.attr_string("/", "kind");
      (void)r.doubles("/group/x");
      (void)r.strings("/group/names");
    } catch (const stockline::core::InputError&) {
      refused = true;
    }
    EXPECT_TRUE(refused) << "byte " << i << " flipped was read as if intact";
  }
}
