// Test helpers; see test_util.h.
#include "tests/test_util.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <tbb/global_control.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <new>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace amrcast::test {
namespace {

// TBB's workers (conversions in process) are joined when the tests end, not left running while
// the process exits: LeakSanitizer's exit-time check can crash on threads exiting under it
// (google/sanitizers#1353), as it did in CI's sanitizer pass.
class JoinTbbWorkers : public ::testing::Environment {
 public:
  void SetUp() override { workers_ = tbb::task_scheduler_handle{tbb::attach{}}; }
  void TearDown() override { tbb::finalize(workers_, std::nothrow); }

 private:
  tbb::task_scheduler_handle workers_;
};
::testing::Environment* const gJoinTbbWorkers =
    ::testing::AddGlobalTestEnvironment(new JoinTbbWorkers);

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

hid_t openRW(const std::string& file) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("test: cannot open " + file);
  return f;
}

}  // namespace

namespace {

// The scratch folders this test process made: removed when it exits with every test passed, kept
// for looking at when one failed. (1,853 of them had piled up in /tmp before.)
std::mutex gScratchMutex;
std::vector<std::string>* gScratch = nullptr;

void removeScratch() {
  if (::testing::UnitTest::GetInstance()->Failed()) return;
  std::lock_guard<std::mutex> lock(gScratchMutex);
  std::error_code ignored;
  for (const std::string& d : *gScratch) std::filesystem::remove_all(d, ignored);
}

}  // namespace

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string scratchDir(const std::string& name) {
  static std::atomic<int> counter{0};
  std::string dir = ::testing::TempDir() + "amrcast-" + name + "-" + std::to_string(getpid()) +
                    "-" + std::to_string(counter++);
  std::string cmd = "rm -rf '" + dir + "' && mkdir -p '" + dir + "'";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("test: cannot make " + dir);
  std::lock_guard<std::mutex> lock(gScratchMutex);
  if (!gScratch) {
    gScratch = new std::vector<std::string>;
    std::atexit(removeScratch);
  }
  gScratch->push_back(dir);
  return dir;
}

CommandResult run(const std::string& commandLine) {
  static std::atomic<int> counter{0};
  const std::string base = ::testing::TempDir() + "amrcast-run-" + std::to_string(getpid()) + "-" +
                           std::to_string(counter++);
  const std::string cmd = commandLine + " >'" + base + ".out' 2>'" + base + ".err' </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

std::string tool(const std::string& name) {
  return std::string(AMRCAST_BIN_DIR) + "/" + name;
}
std::string dataFile(const std::string& name) {
  return std::string(AMRCAST_TEST_DATA_DIR) + "/" + name;
}

void deleteDataset(const std::string& file, const std::string& dataset) {
  hid_t f = openRW(file);
  H5Ldelete(f, dataset.c_str(), H5P_DEFAULT);
  H5Fclose(f);
}

namespace {
void replace(const std::string& file, const std::string& dataset,
             const std::vector<unsigned long long>& shape, hid_t fileType, hid_t memType,
             const void* data) {
  hid_t f = openRW(file);
  if (H5Lexists(f, dataset.c_str(), H5P_DEFAULT) > 0) H5Ldelete(f, dataset.c_str(), H5P_DEFAULT);
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t ds = H5Dcreate2(f, dataset.c_str(), fileType, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(ds);
  H5Sclose(sp);
  H5Fclose(f);
}
}  // namespace

void replaceInts(const std::string& file, const std::string& dataset,
                 const std::vector<unsigned long long>& shape, const std::vector<int>& values) {
  replace(file, dataset, shape, H5T_STD_I32LE, H5T_NATIVE_INT, values.data());
}

void replaceStrings(const std::string& file, const std::string& dataset,
                    const std::vector<unsigned long long>& shape,
                    const std::vector<std::string>& values) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  std::vector<const char*> ptrs;
  for (const std::string& v : values) ptrs.push_back(v.c_str());
  replace(file, dataset, shape, t, t, ptrs.data());
  H5Tclose(t);
}

void makeStringsVariableLength(const std::string& file, const std::string& dataset) {
  hid_t f = openRW(file);
  hid_t ds = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  hid_t ft = H5Dget_type(ds), sp = H5Dget_space(ds);
  const std::size_t rows = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp));
  const std::size_t size = H5Tget_size(ft);
  std::vector<char> fixed(rows * size);
  H5Dread(ds, ft, H5S_ALL, H5S_ALL, H5P_DEFAULT, fixed.data());
  // The new layout: each string member becomes a char* (8 bytes), the rest keep their types.
  hid_t vstr = H5Tcopy(H5T_C_S1);
  H5Tset_size(vstr, H5T_VARIABLE);
  const int members = H5Tget_nmembers(ft);
  std::vector<std::size_t> from, to, bytes;
  std::vector<bool> isString;
  std::size_t row = 0;
  for (int m = 0; m < members; ++m) {
    hid_t mt = H5Tget_member_type(ft, static_cast<unsigned>(m));
    isString.push_back(H5Tget_class(mt) == H5T_STRING);
    from.push_back(H5Tget_member_offset(ft, static_cast<unsigned>(m)));
    bytes.push_back(H5Tget_size(mt));
    to.push_back(row);
    row += isString.back() ? sizeof(char*) : bytes.back();
    H5Tclose(mt);
  }
  hid_t vt = H5Tcreate(H5T_COMPOUND, row);
  for (int m = 0; m < members; ++m) {
    char* name = H5Tget_member_name(ft, static_cast<unsigned>(m));
    hid_t mt = H5Tget_member_type(ft, static_cast<unsigned>(m));
    H5Tinsert(vt, name, to[m], isString[m] ? vstr : mt);
    H5Tclose(mt);
    H5free_memory(name);
  }
  std::vector<std::string> texts;
  texts.reserve(rows * members);
  std::vector<char> var(rows * row);
  for (std::size_t r = 0; r < rows; ++r) {
    for (int m = 0; m < members; ++m) {
      const char* src = fixed.data() + r * size + from[m];
      char* dst = var.data() + r * row + to[m];
      if (!isString[m]) {
        std::memcpy(dst, src, bytes[m]);
        continue;
      }
      texts.emplace_back(src, strnlen(src, bytes[m]));
      const char* p = texts.back().c_str();
      std::memcpy(dst, &p, sizeof p);
    }
  }
  H5Dclose(ds);
  H5Ldelete(f, dataset.c_str(), H5P_DEFAULT);
  ds = H5Dcreate2(f, dataset.c_str(), vt, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, vt, H5S_ALL, H5S_ALL, H5P_DEFAULT, var.data());
  for (hid_t id : {vt, vstr, ft}) H5Tclose(id);
  H5Dclose(ds);
  H5Sclose(sp);
  H5Fclose(f);
}

void replaceDoubles(const std::string& file, const std::string& dataset,
                    const std::vector<unsigned long long>& shape, const std::vector<double>& values,
                    bool float32) {
  replace(file, dataset, shape, float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
          values.data());
}

std::vector<unsigned long long> shapeOf(const std::string& file, const std::string& dataset) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t ds = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  std::vector<unsigned long long> out;
  if (ds >= 0) {
    hid_t sp = H5Dget_space(ds);
    int n = H5Sget_simple_extent_ndims(sp);
    std::vector<hsize_t> d(static_cast<std::size_t>(std::max(n, 0)));
    if (n > 0) H5Sget_simple_extent_dims(sp, d.data(), nullptr);
    out.assign(d.begin(), d.end());
    H5Sclose(sp);
    H5Dclose(ds);
  }
  H5Fclose(f);
  return out;
}

namespace {
// A whole dataset, converted by HDF5 to the memory type.
template <typename T>
std::vector<T> readAll(const std::string& file, const std::string& dataset, hid_t memType) {
  std::size_t n = 1;
  for (auto s : shapeOf(file, dataset)) n *= s;
  std::vector<T> v(n);
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t ds = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  H5Dread(ds, memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(ds);
  H5Fclose(f);
  return v;
}
}  // namespace

std::vector<int> readInts(const std::string& file, const std::string& dataset) {
  return readAll<int>(file, dataset, H5T_NATIVE_INT);
}

std::vector<double> readDoubles(const std::string& file, const std::string& dataset) {
  return readAll<double>(file, dataset, H5T_NATIVE_DOUBLE);
}

std::string compareHierarchies(const Hierarchy& a, const Hierarchy& b) {
  std::ostringstream s;
  if (a.dims != b.dims) return "dims differ";
  if (!(a.domain.lo == b.domain.lo) || !(a.domain.hi == b.domain.hi)) return "domain differs";
  if (a.rootBlocks != b.rootBlocks) return "root blocks differ";
  if (a.blockCells != b.blockCells) return "block cells differ";
  if (a.blocks.size() != b.blocks.size()) return "block counts differ";
  for (std::size_t i = 0; i < a.blocks.size(); ++i) {
    const Block &x = a.blocks[i], &y = b.blocks[i];
    if (x.level != y.level || x.coord != y.coord || x.leaf != y.leaf || x.parent != y.parent ||
        x.children != y.children || x.neighbors != y.neighbors) {
      s << "block " << i << " differs";
      return s.str();
    }
  }
  if (a.variables.size() != b.variables.size()) return "variable counts differ";
  for (std::size_t v = 0; v < a.variables.size(); ++v) {
    if (a.variables[v].name != b.variables[v].name) return "variable names differ";
    const auto &p = a.variables[v].data, &q = b.variables[v].data;
    if (p.size() != q.size()) return "variable sizes differ";
    if (std::memcmp(p.data(), q.data(), p.size() * sizeof(float)) != 0) {
      return "variable '" + a.variables[v].name + "' values differ";
    }
  }
  return "";
}

}  // namespace amrcast::test
