// Every fuzz corpus entry and every input a fuzz run ever crashed on (tests/fuzz/corpus/<target>)
// goes through its target in the ordinary suite: a clean answer, never a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "tests/fuzz/fuzz_targets.h"

namespace amrcast::fuzz {
namespace {

namespace fs = std::filesystem;

int runAll(const std::string& target, int (*fn)(const std::uint8_t*, std::size_t)) {
  const fs::path dir = fs::path(AMRCAST_FUZZ_CORPUS) / target;
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::ifstream in(e.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(fn(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), 0) << e.path();
    ++n;
  }
  return n;
}

TEST(FuzzRegression, Q8Reader) {
  EXPECT_GE(runAll("q8", q8Reader), 3);
}
TEST(FuzzRegression, ManifestReader) {
  EXPECT_GE(runAll("manifest", manifestReader), 3);
}
TEST(FuzzRegression, TransferFunctionParser) {
  EXPECT_GE(runAll("transfer_function", transferFunctionParser), 3);
}
TEST(FuzzRegression, CameraParser) {
  EXPECT_GE(runAll("camera", cameraParser), 3);
}
TEST(FuzzRegression, BlockTable) {
  EXPECT_GE(runAll("block_table", blockTable), 3);
}

TEST(FuzzRegression, EmptyAndTinyInputs) {
  const std::uint8_t zero[1] = {0};
  for (auto fn : {q8Reader, manifestReader, transferFunctionParser, cameraParser, blockTable}) {
    EXPECT_EQ(fn(zero, 0), 0);
    EXPECT_EQ(fn(zero, 1), 0);
  }
}

}  // namespace
}  // namespace amrcast::fuzz
