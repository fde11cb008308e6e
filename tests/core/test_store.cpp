// The HDF5 store: units on datasets, provenance, and no half-written file under the final name.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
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
    EXPECT_TRUE(fs::exists(tmp));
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
