// Every fuzz corpus entry and every input a fuzz run ever found (tests/fuzz/corpus/<target>) goes
// through its target in the ordinary suite: a clean answer, never a crash, and the outcome
// pinned in corpus/outcomes.txt ("target/file accepted|rejected"), so that a change in what the
// readers accept shows here.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "tests/fuzz/fuzz_targets.h"

namespace amrcast::fuzz {
namespace {

namespace fs = std::filesystem;

std::map<std::string, std::string> pinned() {
  std::map<std::string, std::string> out;
  std::ifstream in(fs::path(AMRCAST_FUZZ_CORPUS) / "outcomes.txt");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string name, outcome;
    ls >> name >> outcome;
    out[name] = outcome;
  }
  return out;
}

int runAll(const std::string& target, Outcome (*fn)(const std::uint8_t*, std::size_t)) {
  const std::map<std::string, std::string> expected = pinned();
  const fs::path dir = fs::path(AMRCAST_FUZZ_CORPUS) / target;
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::ifstream in(e.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string name = target + "/" + e.path().filename().string();
    const std::string got =
        toString(fn(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
    auto it = expected.find(name);
    if (it == expected.end()) {
      ADD_FAILURE() << name << " has no pinned outcome in outcomes.txt (it was " << got << ")";
    } else {
      EXPECT_EQ(got, it->second) << name;
    }
    ++n;
  }
  for (const auto& [name, outcome] : expected) {
    if (name.rfind(target + "/", 0) != 0) continue;
    EXPECT_TRUE(fs::exists(dir / name.substr(target.size() + 1))) << name << " is pinned but gone";
  }
  return n;
}

TEST(FuzzRegression, Q8Reader) {
  EXPECT_GE(runAll("q8", q8Reader), 3);
}
TEST(FuzzRegression, F32Reader) {
  EXPECT_GE(runAll("f32", f32Reader), 3);
  // The seed is what the writer writes for the companion .q8 today.
  std::ifstream in(fs::path(AMRCAST_FUZZ_CORPUS) / "f32" / "valid.f32", std::ios::binary);
  const std::string seed((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(seed, validF32ForCompanion());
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

TEST(FuzzRegression, FlashReader) {
  EXPECT_GE(runAll("flash_reader", flashReader), 3);
}

TEST(FuzzRegression, EmptyAndTinyInputs) {
  const std::uint8_t zero[1] = {0};
  for (auto fn : {q8Reader, f32Reader, manifestReader, transferFunctionParser, blockTable}) {
    EXPECT_EQ(fn(zero, 0), Outcome::kRejected);
    EXPECT_EQ(fn(zero, 1), Outcome::kRejected);
  }
  // A camera file with no lines keeps the base camera (--camera over the default view).
  EXPECT_EQ(cameraParser(zero, 0), Outcome::kAccepted);
  EXPECT_EQ(cameraParser(zero, 1), Outcome::kRejected);
}

}  // namespace
}  // namespace amrcast::fuzz
