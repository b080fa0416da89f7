// The FLASH reader fuzz target's body: the input bytes are a list of edits, made through the
// HDF5 C API, to a small valid FLASH plot file — values (NaN, ±Inf, huge, tiny, arbitrary) in the
// block table and the variables, datasets deleted, replaced by another shape or type, extra
// datasets, changed integer scalars and variable names — then the real reader reads the file.
// It must answer with a clean error or a hierarchy; an accepted file must be a valid one.
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "common/error.h"
#include "flash/flash_file.h"
#include "synth/datasets.h"
#include "tests/fuzz/fuzz_targets.h"

namespace amrcast::fuzz {
namespace {

const char* const kIntSets[] = {"refine level", "node type", "gid", "which child"};
const char* const kFloatSets[] = {"bounding box", "coordinates", "block size", "dens", "pres"};
const char* const kAllSets[] = {
    "refine level",    "node type",    "gid",      "which child",   "bounding box",
    "coordinates",     "block size",   "dens",     "pres",          "unknown names",
    "integer scalars", "real scalars", "sim info", "string scalars"};
const char* const kScalars[] = {"nxb", "nyb", "nzb", "dimensionality", "globalnumblocks", "nstep"};

std::string scratchFile(const char* what) {
  const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  return std::string(dir) + "/amrcast-fuzz-" + std::to_string(getpid()) + what;
}

// The template: a small balanced tree of 4³-cell blocks in two levels, as a FLASH 4 plot file.
const std::string& templateBytes() {
  static const std::string bytes = [] {
    synth::RandomOptions o;
    o.levels = 2;
    o.maxBlocks = 17;
    o.blockCells = {4, 4, 4};
    o.seed = 3;
    const std::string path = scratchFile(".template.h5");
    flash::writeFlash(path, synth::randomTree(o), {});
    std::ifstream in(path, std::ios::binary);
    std::string b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::remove(path.c_str());
    return b;
  }();
  return bytes;
}

double special(std::uint8_t v) {
  switch (v % 8) {
    case 0:
      return std::numeric_limits<double>::quiet_NaN();
    case 1:
      return std::numeric_limits<double>::infinity();
    case 2:
      return -std::numeric_limits<double>::infinity();
    case 3:
      return 0;
    case 4:
      return 1e30;
    case 5:
      return -1e-30;
    case 6:
      return 4.9e-324;
    default:
      return (v - 128) / 16.0;
  }
}

hsize_t elements(hid_t ds) {
  const hid_t sp = H5Dget_space(ds);
  const hssize_t n = H5Sget_simple_extent_npoints(sp);
  H5Sclose(sp);
  return n > 0 ? static_cast<hsize_t>(n) : 0;
}

// Overwrites element `at` (mod the size) of a whole dataset read as `mem`.
template <typename T>
void overwrite(hid_t file, const char* name, hid_t mem, std::size_t at, T value) {
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0) return;
  const hid_t ds = H5Dopen2(file, name, H5P_DEFAULT);
  if (ds < 0) return;
  const hsize_t n = elements(ds);
  if (n > 0 && n < (1u << 24)) {
    std::vector<T> v(n);
    if (H5Dread(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0) {
      v[at % n] = value;
      H5Dwrite(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    }
  }
  H5Dclose(ds);
}

// Overwrites byte `at` (mod the size) of a dataset, read and written in its own file type.
void overwriteByte(hid_t file, const char* name, std::size_t at, int byte) {
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0) return;
  const hid_t ds = H5Dopen2(file, name, H5P_DEFAULT);
  if (ds < 0) return;
  const hid_t type = H5Dget_type(ds);
  const std::size_t n = elements(ds) * H5Tget_size(type);
  if (n > 0 && n < (1u << 24)) {
    std::vector<unsigned char> b(n);
    if (H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, b.data()) >= 0) {
      b[at % n] = static_cast<unsigned char>(byte);
      H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, b.data());
    }
  }
  H5Tclose(type);
  H5Dclose(ds);
}

// A new, unwritten dataset `name` (replacing any) of `type` and shape `dims`.
void create(hid_t file, const char* name, hid_t type, hsize_t rank, const hsize_t* dims) {
  if (H5Lexists(file, name, H5P_DEFAULT) > 0) H5Ldelete(file, name, H5P_DEFAULT);
  const hid_t sp = H5Screate_simple(static_cast<int>(rank), dims, nullptr);
  const hid_t ds = H5Dcreate2(file, name, type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (ds >= 0) H5Dclose(ds);
  H5Sclose(sp);
}

// Sets field `value` of the row named `key` in a FLASH {name, value} integer table.
void setScalar(hid_t file, const char* key, int value) {
  if (H5Lexists(file, "integer scalars", H5P_DEFAULT) <= 0) return;
  const hid_t ds = H5Dopen2(file, "integer scalars", H5P_DEFAULT);
  if (ds < 0) return;
  struct Row {
    char name[80];
    int value;
  };
  const hid_t mt = H5Tcreate(H5T_COMPOUND, sizeof(Row));
  const hid_t st = H5Tcopy(H5T_C_S1);
  H5Tset_size(st, 80);
  H5Tinsert(mt, "name", HOFFSET(Row, name), st);
  H5Tinsert(mt, "value", HOFFSET(Row, value), H5T_NATIVE_INT);
  const hsize_t n = elements(ds);
  std::vector<Row> rows(n);
  if (n && n < 4096 && H5Dread(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()) >= 0) {
    for (Row& r : rows) {
      if (std::strncmp(r.name, key, std::strlen(key)) == 0 && r.name[std::strlen(key)] == ' ')
        r.value = value;
    }
    H5Dwrite(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data());
  }
  H5Tclose(st);
  H5Tclose(mt);
  H5Dclose(ds);
}

// One 4-byte edit: [kind, which, where, what].
void edit(hid_t file, const std::uint8_t e[4]) {
  const std::uint8_t which = e[1], what = e[3];
  const std::size_t at = static_cast<std::size_t>(e[2]) * 7;
  switch (e[0] % 8) {
    case 0:
      overwrite<int>(file, kIntSets[which % 4], H5T_NATIVE_INT, at, static_cast<int>(what) - 40);
      break;
    case 1:
      overwrite<double>(file, kFloatSets[which % 5], H5T_NATIVE_DOUBLE, at, special(what));
      break;
    case 2: {
      const char* name = kAllSets[which % 14];
      if (H5Lexists(file, name, H5P_DEFAULT) > 0) H5Ldelete(file, name, H5P_DEFAULT);
      break;
    }
    case 3: {  // another shape, same kind of values
      const hsize_t dims[4] = {static_cast<hsize_t>(what % 20), 1u + e[2] % 4, 4, 4};
      create(file, kAllSets[which % 10], which % 10 < 4 ? H5T_NATIVE_INT : H5T_NATIVE_FLOAT,
             1 + e[2] % 4, dims);
      break;
    }
    case 4: {  // another type: an int dataset as float, a float one as int, or a string
      const char* name = kAllSets[which % 10];
      const hsize_t dims[1] = {static_cast<hsize_t>(what % 40)};
      const hid_t st = H5Tcopy(H5T_C_S1);
      H5Tset_size(st, 4);
      create(file, name,
             what % 3 == 0    ? st
             : which % 10 < 4 ? H5T_NATIVE_FLOAT
                              : H5T_NATIVE_INT,
             1, dims);
      H5Tclose(st);
      break;
    }
    case 5:
      setScalar(file, kScalars[which % 6], static_cast<int>(what) - 8);
      break;
    case 6: {  // an extra dataset the reader should ignore
      const hsize_t dims[1] = {1u + what % 8};
      create(file, which % 2 ? "extra" : "dens_extra", H5T_NATIVE_FLOAT, 1, dims);
      break;
    }
    default:  // a variable name changed or blanked
      overwriteByte(file, "unknown names", at, what % 3 == 0 ? ' ' : 'a' + what % 26);
      break;
  }
}

}  // namespace

Outcome flashReader(const std::uint8_t* data, std::size_t size) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string path = scratchFile(".h5");
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << templateBytes();
  }
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) std::abort();  // the template itself must open
  for (std::size_t i = 0; i + 4 <= size && i < 4 * 16; i += 4) edit(file, data + i);
  H5Fclose(file);
  Outcome outcome = Outcome::kRejected;
  try {
    const flash::FlashData d = flash::readFlash(path);
    if (d.usable && d.violations.empty()) {
      outcome = Outcome::kAccepted;
      // An accepted file is a valid, linked tree whose every variable has a value per cell.
      if (!validateStructure(d.hierarchy).empty()) std::abort();
      const std::size_t cells = static_cast<std::size_t>(d.hierarchy.cellsPerBlock());
      for (const Variable& v : d.hierarchy.variables) {
        if (v.data.size() != d.hierarchy.blocks.size() * cells) std::abort();
        for (float x : v.data)
          if (!std::isfinite(x)) std::abort();  // non-finite values are violations
      }
    }
  } catch (const Error&) {
  }
  std::remove(path.c_str());
  return outcome;
}

}  // namespace amrcast::fuzz
