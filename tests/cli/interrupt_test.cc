// Nothing lost, nothing half-written: a conversion interrupted by SIGINT or SIGTERM, or stopped by
// a full disk (a file-size limit), leaves the previous dataset byte-identical and no temporary
// file behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include "tests/test_util.h"

namespace amrcast {
namespace {

namespace fs = std::filesystem;

std::map<std::string, std::string> snapshot(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    out[e.path().string()] =
        std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  return out;
}

void expectNoTemporaries(const std::string& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << e.path();
    EXPECT_EQ(name.find(".old-"), std::string::npos) << e.path();
  }
}

class Interrupt : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::scratchDir("interrupt");
    ASSERT_EQ(test::run(test::tool("amrcast-synth") + " bowshock -q -o " + dir_ + "/bow").exitCode,
              0);
    ASSERT_EQ(test::run(test::tool("amrcast-convert") + " -q " + dir_ + "/bow -o " + dir_ +
                        "/ds --vars dens")
                  .exitCode,
              0);
    before_ = snapshot(dir_ + "/ds");
  }
  // Starts a long conversion over the existing dataset and sends `signal` once the conversion
  // itself shows it is under way: its temporary folder holds `file` (written mid-conversion).
  test::CommandResult interrupted(const std::string& signal, const std::string& file) {
    const std::string cmd = test::tool("amrcast-convert") + " -q " + dir_ + "/bow -o " + dir_ +
                            "/ds --force --uniform-vdb --uniform-vars dens,pres";
    return test::run("bash -c '" + cmd + " & pid=$!; for i in $(seq 3000); do [ -e " + dir_ +
                     "/ds.tmp-$pid/" + file + " ] && break; kill -0 $pid 2>/dev/null || break; " +
                     "sleep 0.01; done; kill -" + signal + " $pid; wait $pid'");
  }
  std::string dir_;
  std::map<std::string, std::string> before_;
};

TEST_F(Interrupt, SigtermLeavesThePreviousDatasetIntact) {
  test::CommandResult r = interrupted("TERM", "uniform-dens.q8");
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.err.find("interrupted by signal 15; nothing was written"), std::string::npos)
      << r.err;
  EXPECT_TRUE(snapshot(dir_ + "/ds") == before_) << "the previous dataset changed";
  expectNoTemporaries(dir_);
}

TEST_F(Interrupt, SigintLeavesThePreviousDatasetIntact) {
  test::CommandResult r = interrupted("INT", "dens.q8");
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.err.find("interrupted by signal 2"), std::string::npos) << r.err;
  EXPECT_TRUE(snapshot(dir_ + "/ds") == before_) << "the previous dataset changed";
  expectNoTemporaries(dir_);
}

TEST_F(Interrupt, FullDiskLeavesThePreviousDatasetIntact) {
  // A 1 MiB file-size limit: levels.vdb of eight variables does not fit.
  test::CommandResult r = test::run("bash -c 'ulimit -f 1024; " + test::tool("amrcast-convert") +
                                    " -q " + dir_ + "/bow -o " + dir_ + "/ds --force'");
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
  EXPECT_TRUE(snapshot(dir_ + "/ds") == before_) << "the previous dataset changed";
  expectNoTemporaries(dir_);
}

TEST_F(Interrupt, FullDiskWhileWritingAFlashFile) {
  test::CommandResult r = test::run("bash -c 'ulimit -f 64; " + test::tool("amrcast-synth") +
                                    " bowshock -o " + dir_ + "/bow --force'");
  EXPECT_NE(r.exitCode, 0);
  expectNoTemporaries(dir_);
}

}  // namespace
}  // namespace amrcast
