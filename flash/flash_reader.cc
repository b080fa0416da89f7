// Reading FLASH/PARAMESH HDF5 files: metadata, scalar tables, the block table, and variables by
// hyperslab. Every dataset's presence, shape and dtype is checked before it is read.
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <sstream>

#include "common/error.h"
#include "flash/flash_file.h"
#include "flash/h5.h"

namespace amrcast::flash {
namespace {

std::string trim(const char* s, std::size_t n) {
  std::size_t len = strnlen(s, n);
  std::string out(s, len);
  while (!out.empty() && (out.back() == ' ' || out.back() == '\0')) out.pop_back();
  std::size_t start = out.find_first_not_of(' ');
  return start == std::string::npos ? std::string() : out.substr(start);
}

}  // namespace

const char* toString(Precision p) {
  return p == Precision::kFloat64 ? "float64" : "float32";
}

struct FlashFile::Impl {
  std::string path;
  h5::Id file;
  std::map<std::string, std::string> datasetName;  // trimmed variable name → dataset name

  int readHeader(FlashInfo& info) const;
  hsize_t readShape(FlashInfo& info, int version) const;
  void blockCellsFromVariables(hsize_t nb, long long* nxb, long long* nyb, long long* nzb) const;
  void readTable(FlashInfo& info, int version, hsize_t nb, BlockTable& table) const;
  void readNames(FlashInfo& info, hsize_t nb);

  [[noreturn]] void fail(const std::string& what) const { throw FormatError(path + ": " + what); }

  h5::Id open(const std::string& name) const {
    if (!h5::exists(file.get(), name)) fail("missing dataset '" + name + "'");
    h5::Id ds = h5::dataset(H5Dopen2(file.get(), name.c_str(), H5P_DEFAULT));
    if (!ds) fail("cannot open dataset '" + name + "'");
    return ds;
  }

  void expectShape(hid_t ds, const std::string& name, const std::vector<hsize_t>& want) const {
    const std::vector<hsize_t> got = h5::shape(ds);
    if (got != want) {
      fail("dataset '" + name + "' has shape " + h5::shapeString(got) + ", expected " +
           h5::shapeString(want));
    }
  }

  void expectClass(hid_t ds, const std::string& name, H5T_class_t want) const {
    const H5T_class_t got = h5::typeClass(ds);
    if (got != want) {
      const char* wantName = want == H5T_INTEGER  ? "an integer"
                             : want == H5T_FLOAT  ? "a float"
                             : want == H5T_STRING ? "a string"
                                                  : "a compound";
      fail("dataset '" + name + "' has the wrong dtype: expected " + wantName + " type");
    }
  }

  // A whole dataset of the given class and shape, converted to T (native type `mem`).
  template <typename T>
  std::vector<T> readAll(const std::string& name, const std::vector<hsize_t>& shape,
                         H5T_class_t cls, hid_t mem, std::size_t* elementSize = nullptr) const {
    h5::Id ds = open(name);
    expectClass(ds.get(), name, cls);
    expectShape(ds.get(), name, shape);
    if (elementSize) *elementSize = h5::typeSize(ds.get());
    std::size_t n = 1;
    for (hsize_t s : shape) n *= s;
    std::vector<T> v(n);
    if (n && H5Dread(ds.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) {
      fail("cannot read dataset '" + name + "' (truncated or damaged file?)");
    }
    return v;
  }
  std::vector<int> readInts(const std::string& name, const std::vector<hsize_t>& shape) const {
    return readAll<int>(name, shape, H5T_INTEGER, H5T_NATIVE_INT);
  }
  std::vector<double> readDoubles(const std::string& name, const std::vector<hsize_t>& shape,
                                  std::size_t* elementSize = nullptr) const {
    return readAll<double>(name, shape, H5T_FLOAT, H5T_NATIVE_DOUBLE, elementSize);
  }

  // A FLASH {name S80, value} table; kind is H5T_INTEGER, H5T_FLOAT or H5T_STRING.
  template <typename Fn>
  void readTable(const std::string& name, H5T_class_t kind, Fn&& fn) const {
    if (!h5::exists(file.get(), name)) return;
    h5::Id ds = open(name);
    expectClass(ds.get(), name, H5T_COMPOUND);
    std::vector<hsize_t> s = h5::shape(ds.get());
    if (s.size() != 1)
      fail("dataset '" + name + "' has shape " + h5::shapeString(s) + ", expected (n)");
    h5::Id ftype = h5::type(H5Dget_type(ds.get()));
    if (H5Tget_member_index(ftype.get(), "name") < 0 ||
        H5Tget_member_index(ftype.get(), "value") < 0) {
      fail("dataset '" + name + "' lacks the 'name' and 'value' fields of a FLASH table");
    }
    constexpr std::size_t kName = 81;
    struct Row {
      char name[kName];
      char text[kName];
      double real;
      long long integer;
      char *nameV, *textV;  // where the file's strings are variable-length (h5py's)
    };
    h5::Id mtype = h5::type(H5Tcreate(H5T_COMPOUND, sizeof(Row)));
    h5::Id str = h5::stringType(kName), vstr = h5::variableStringType();
    const bool vName = h5::memberIsVariableString(ftype.get(), "name");
    const bool vText = kind == H5T_STRING && h5::memberIsVariableString(ftype.get(), "value");
    H5Tinsert(mtype.get(), "name", vName ? offsetof(Row, nameV) : offsetof(Row, name),
              vName ? vstr.get() : str.get());
    if (kind == H5T_INTEGER)
      H5Tinsert(mtype.get(), "value", offsetof(Row, integer), H5T_NATIVE_LLONG);
    if (kind == H5T_FLOAT) H5Tinsert(mtype.get(), "value", offsetof(Row, real), H5T_NATIVE_DOUBLE);
    if (kind == H5T_STRING)
      H5Tinsert(mtype.get(), "value", vText ? offsetof(Row, textV) : offsetof(Row, text),
                vText ? vstr.get() : str.get());
    std::vector<Row> rows(s[0]);
    for (Row& r : rows) r.nameV = r.textV = nullptr;
    if (!rows.empty() &&
        H5Dread(ds.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()) < 0) {
      fail("cannot read table '" + name + "' (wrong value type, or a damaged file)");
    }
    for (Row& r : rows) {
      if (vName) h5::copyString(r.nameV, r.name, kName);
      if (vText) h5::copyString(r.textV, r.text, kName);
      r.name[kName - 1] = r.text[kName - 1] = '\0';
    }
    if (vName || vText) {
      h5::Id sp = h5::space(H5Dget_space(ds.get()));
      H5Dvlen_reclaim(mtype.get(), sp.get(), H5P_DEFAULT, rows.data());
    }
    for (Row& r : rows) fn(trim(r.name, kName), r);
  }

  // One field of a one-row compound dataset ("sim info", "simulation parameters").
  bool readField(const std::string& dsName, const char* field, H5T_class_t kind, double* real,
                 long long* integer, std::string* text) const {
    if (!h5::exists(file.get(), dsName)) return false;
    h5::Id ds = open(dsName);
    h5::Id ftype = h5::type(H5Dget_type(ds.get()));
    if (H5Tget_class(ftype.get()) != H5T_COMPOUND || H5Tget_member_index(ftype.get(), field) < 0) {
      return false;
    }
    std::vector<hsize_t> s = h5::shape(ds.get());
    hsize_t n = 1;
    for (hsize_t d : s) n *= d;
    if (n < 1) return false;
    constexpr std::size_t kText = 401;
    struct Cell {
      char text[kText];
      double real;
      long long integer;
      char* textV;  // where the file's string is variable-length (h5py's)
    };
    std::vector<Cell> cells(n);
    for (Cell& c : cells) c.textV = nullptr;
    h5::Id mtype = h5::type(H5Tcreate(H5T_COMPOUND, sizeof(Cell)));
    h5::Id str = h5::stringType(kText), vstr = h5::variableStringType();
    const bool vText = kind == H5T_STRING && h5::memberIsVariableString(ftype.get(), field);
    if (kind == H5T_INTEGER)
      H5Tinsert(mtype.get(), field, offsetof(Cell, integer), H5T_NATIVE_LLONG);
    if (kind == H5T_FLOAT) H5Tinsert(mtype.get(), field, offsetof(Cell, real), H5T_NATIVE_DOUBLE);
    if (kind == H5T_STRING)
      H5Tinsert(mtype.get(), field, vText ? offsetof(Cell, textV) : offsetof(Cell, text),
                vText ? vstr.get() : str.get());
    if (H5Dread(ds.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, cells.data()) < 0) {
      return false;
    }
    if (vText) {
      h5::copyString(cells[0].textV, cells[0].text, kText);
      h5::Id sp = h5::space(H5Dget_space(ds.get()));
      H5Dvlen_reclaim(mtype.get(), sp.get(), H5P_DEFAULT, cells.data());
    }
    cells[0].text[kText - 1] = '\0';
    if (real) *real = cells[0].real;
    if (integer) *integer = cells[0].integer;
    if (text) *text = trim(cells[0].text, kText);
    return true;
  }
};

FlashFile::FlashFile(const std::string& path) : impl_(std::make_unique<Impl>()) {
  h5::silenceErrors();
  Impl& m = *impl_;
  m.path = path;
  info_.path = path;
  if (access(path.c_str(), F_OK) != 0) m.fail("no such file");
  if (access(path.c_str(), R_OK) != 0) m.fail("permission denied");
  const htri_t isH5 = H5Fis_hdf5(path.c_str());
  if (isH5 <= 0) m.fail("not an HDF5 file (and so not a FLASH file)");
  m.file = h5::file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!m.file) m.fail("cannot open the HDF5 file (truncated or damaged?)");
  const int version = m.readHeader(info_);
  const hsize_t nb = m.readShape(info_, version);
  m.readTable(info_, version, nb, table_);
  m.readNames(info_, nb);
  // What else the file holds, listed (not read).
  for (const std::string& name : h5::datasetNames(m.file.get())) {
    const bool face = name.size() >= 3 && name[0] == 'f' && name[1] == 'c' &&
                      (name[2] == 'x' || name[2] == 'y' || name[2] == 'z');
    if (face) {
      info_.faceVariables.push_back(name);
    } else if (name.find("particle") != std::string::npos && name != "particle names") {
      h5::Id ds = h5::dataset(H5Dopen2(m.file.get(), name.c_str(), H5P_DEFAULT));
      std::string shape = ds ? h5::shapeString(h5::shape(ds.get())) : "";
      info_.particles.push_back(name + (shape.empty() ? "" : " " + shape));
    }
  }
}

// Read by the constructor, in this order; each throws FormatError naming the file.
int FlashFile::Impl::readHeader(FlashInfo& info) const {
  // File format version: FLASH 2 keeps it in its own dataset, FLASH 3+ in "sim info".
  long long version = 0;
  if (h5::exists(file.get(), "file format version")) {
    std::vector<int> v =
        readInts("file format version", h5::shape(open("file format version").get()));
    if (v.empty()) fail("dataset 'file format version' is empty");
    version = v[0];
  } else if (!readField("sim info", "file format version", H5T_INTEGER, nullptr, &version,
                        nullptr)) {
    if (h5::exists(file.get(), "simulation parameters")) {
      version = 7;
    } else {
      fail("missing dataset 'sim info' (no file format version: not a FLASH file?)");
    }
  }
  info.formatVersion = static_cast<int>(version);
  if (version < 7 || version > 9) {
    fail("unsupported FLASH file format version " + std::to_string(version) +
         " (7, 8, 9 are read)");
  }
  readField("sim info", "flash version", H5T_STRING, nullptr, nullptr, &info.flashVersion);
  readField("sim info", "setup call", H5T_STRING, nullptr, nullptr, &info.setupCall);
  readField("sim info", "file creation time", H5T_STRING, nullptr, nullptr, &info.creationTime);

  for (const char* t : {"integer scalars", "integer runtime parameters", "logical scalars",
                        "logical runtime parameters"}) {
    readTable(t, H5T_INTEGER,
              [&](const std::string& k, const auto& r) { info.integers[k] = r.integer; });
  }
  for (const char* t : {"real scalars", "real runtime parameters"}) {
    readTable(t, H5T_FLOAT, [&](const std::string& k, const auto& r) { info.reals[k] = r.real; });
  }
  for (const char* t : {"string scalars", "string runtime parameters"}) {
    readTable(t, H5T_STRING, [&](const std::string& k, const auto& r) {
      info.strings[k] = trim(r.text, sizeof(r.text));
    });
  }
  info.hasRuntimeParameters = h5::exists(file.get(), "integer runtime parameters") ||
                              h5::exists(file.get(), "real runtime parameters");

  return static_cast<int>(version);
}

// The block count, block size and dimensionality; returns the block count.
// Files written by other tools may leave out FLASH's integer scalars: the block size is then that
// of the first variable listed in 'unknown names', (blocks, nzb, nyb, nxb). Unchanged if there
// is none of that shape.
void FlashFile::Impl::blockCellsFromVariables(hsize_t nb, long long* nxb, long long* nyb,
                                              long long* nzb) const {
  if (!h5::exists(file.get(), "unknown names")) return;
  std::vector<std::string> names;
  if (!h5::readStrings(open("unknown names").get(), &names)) return;
  for (const std::string& padded : names) {
    const std::string name = trim(padded.c_str(), padded.size());
    const std::string ds = h5::exists(file.get(), padded) ? padded : name;
    if (name.empty() || !h5::exists(file.get(), ds)) continue;
    const std::vector<hsize_t> s = h5::shape(open(ds).get());
    if (s.size() != 4 || s[0] != nb) return;
    *nzb = static_cast<long long>(s[1]), *nyb = static_cast<long long>(s[2]);
    *nxb = static_cast<long long>(s[3]);
    return;
  }
}

hsize_t FlashFile::Impl::readShape(FlashInfo& info, int version) const {
  // Block count from "refine level", the one dataset every version has. FLASH's particle files
  // (`*_hdf5_part_*`) hold particles and the run's parameters but no mesh at all.
  if (!h5::exists(file.get(), "refine level") &&
      (h5::exists(file.get(), "tracer particles") || h5::exists(file.get(), "localnp"))) {
    std::string what = "a FLASH particle file";
    if (h5::exists(file.get(), "tracer particles")) {
      const std::vector<hsize_t> s = h5::shape(open("tracer particles").get());
      if (s.size() == 2)
        what +=
            " (" + std::to_string(s[0]) + " particles of " + std::to_string(s[1]) + " properties)";
    }
    fail(what + ", without mesh data; amrcast reads the mesh of plot and checkpoint files");
  }
  h5::Id rl = open("refine level");
  std::vector<hsize_t> rlShape = h5::shape(rl.get());
  if (rlShape.size() != 1) {
    fail("dataset 'refine level' has shape " + h5::shapeString(rlShape) + ", expected (blocks)");
  }
  rl.reset();
  const hsize_t nb = rlShape[0];
  info.blockCount = static_cast<std::int64_t>(nb);

  // Block size and dimensionality.
  auto integer = [&](const char* k, long long fallback) {
    auto it = info.integers.find(k);
    return it == info.integers.end() ? fallback : static_cast<long long>(it->second);
  };
  long long nxb = integer("nxb", 0), nyb = integer("nyb", 0), nzb = integer("nzb", 0);
  long long dims = integer("dimensionality", 0);
  if (version == 7) {
    long long v = 0;
    double d = 0;
    if (readField("simulation parameters", "nxb", H5T_INTEGER, nullptr, &v, nullptr)) nxb = v;
    if (readField("simulation parameters", "nyb", H5T_INTEGER, nullptr, &v, nullptr)) nyb = v;
    if (readField("simulation parameters", "nzb", H5T_INTEGER, nullptr, &v, nullptr)) nzb = v;
    if (readField("simulation parameters", "number of steps", H5T_INTEGER, nullptr, &v, nullptr)) {
      info.integers["nstep"] = v;
    }
    if (readField("simulation parameters", "time", H5T_FLOAT, &d, nullptr, nullptr))
      info.reals["time"] = d;
    if (readField("simulation parameters", "timestep", H5T_FLOAT, &d, nullptr, nullptr))
      info.reals["dt"] = d;
    if (readField("simulation parameters", "total blocks", H5T_INTEGER, nullptr, &v, nullptr)) {
      info.integers["globalnumblocks"] = v;
    }
    if (dims == 0) {
      h5::Id bb = open("bounding box");
      std::vector<hsize_t> s = h5::shape(bb.get());
      if (s.size() == 3) dims = static_cast<long long>(s[1]);
    }
  }
  if (!info.integers.count("nxb") && !info.integers.count("nyb") && !info.integers.count("nzb") &&
      version != 7) {
    blockCellsFromVariables(nb, &nxb, &nyb, &nzb);
  }
  if (nxb <= 0 || nyb <= 0 || nzb <= 0) {
    fail("the block size (integer scalars nxb, nyb, nzb) is missing or not positive");
  }
  if (dims == 0) dims = nzb > 1 ? 3 : (nyb > 1 ? 2 : 1);
  if (dims < 1 || dims > 3) fail("dimensionality " + std::to_string(dims) + " is not 1, 2 or 3");
  if ((dims < 3 && nzb != 1) || (dims < 2 && nyb != 1)) {
    fail("block size " + std::to_string(nxb) + "x" + std::to_string(nyb) + "x" +
         std::to_string(nzb) + " does not fit dimensionality " + std::to_string(dims));
  }
  info.dims = static_cast<int>(dims);
  info.blockCells = {nxb, nyb, nzb};
  info.nstep = integer("nstep", 0);
  info.time = info.reals.count("time") ? info.reals["time"] : 0.0;
  info.dt = info.reals.count("dt") ? info.reals["dt"] : 0.0;
  const long long gnb = integer("globalnumblocks", static_cast<long long>(nb));
  if (gnb != static_cast<long long>(nb)) {
    fail("integer scalar globalnumblocks is " + std::to_string(gnb) + " but the datasets hold " +
         std::to_string(nb) + " blocks");
  }

  return nb;
}

void FlashFile::Impl::readTable(FlashInfo& info, int version, hsize_t nb, BlockTable& table) const {
  const long long dims = info.dims;
  // Block table.
  table.dims = info.dims;
  table.blockCells = info.blockCells;
  table.refineLevel = readInts("refine level", {nb});
  table.nodeType = readInts("node type", {nb});
  // Geometry arrays: 3 columns in FLASH 3+, the run's dimensionality in FLASH 2.
  hsize_t geomCols = 3;
  if (version == 7) {
    std::vector<hsize_t> s = h5::shape(open("bounding box").get());
    if (s.size() == 3 && (s[1] == static_cast<hsize_t>(dims) || s[1] == 3)) geomCols = s[1];
  }
  std::size_t geomSize = 0;
  std::vector<double> bb = readDoubles("bounding box", {nb, geomCols, 2}, &geomSize);
  info.geometryPrecision = geomSize == 4 ? Precision::kFloat32 : Precision::kFloat64;
  table.geometryEpsilon = geomSize == 4 ? 0x1p-24 : 0x1p-53;
  table.bbox.resize(nb);
  for (hsize_t b = 0; b < nb; ++b) {
    for (hsize_t a = 0; a < 3; ++a) {
      if (a < geomCols) {
        table.bbox[b].lo[a] = bb[(b * geomCols + a) * 2];
        table.bbox[b].hi[a] = bb[(b * geomCols + a) * 2 + 1];
      } else {
        table.bbox[b].lo[a] = 0;
        table.bbox[b].hi[a] = 1;
      }
    }
  }
  auto vecs = [&](const char* name, std::vector<Vec3>& out) {
    if (!h5::exists(file.get(), name)) return;
    std::vector<double> v = readDoubles(name, {nb, geomCols});
    out.resize(nb);
    for (hsize_t b = 0; b < nb; ++b)
      for (hsize_t a = 0; a < geomCols; ++a) out[b][a] = v[b * geomCols + a];
  };
  vecs("coordinates", table.center);
  vecs("block size", table.size);
  if (h5::exists(file.get(), "gid")) {
    // PARAMESH's width for the run's dimensionality; the 3D width is accepted for any run.
    std::vector<hsize_t> gs = h5::shape(open("gid").get());
    table.gidWidth = gidWidthFor(info.dims);
    if (gs.size() == 2 && gs[1] == static_cast<hsize_t>(gidWidthFor(3)))
      table.gidWidth = gidWidthFor(3);
    table.gid = readInts("gid", {nb, static_cast<hsize_t>(table.gidWidth)});
  }
  // The grid unit, and the Uniform Grid's processor grid.
  const auto integer = [&](const char* k) {
    const auto it = info.integers.find(k);
    return it == info.integers.end() ? std::int64_t{0} : it->second;
  };
  table.gridUnit = detectGridUnit(table, info.integers.count("lrefine_max") > 0,
                                  info.integers.count("iprocs") > 0, info.setupCall);
  if (table.gridUnit == GridUnit::kUniformGrid && integer("iprocs") > 0) {
    table.processorGrid = {integer("iprocs"), std::max<std::int64_t>(1, integer("jprocs")),
                           std::max<std::int64_t>(1, integer("kprocs"))};
  }
  info.gridUnit = table.gridUnit;
  info.processorGrid = table.processorGrid;
}

void FlashFile::Impl::readNames(FlashInfo& info, hsize_t nb) {
  const long long nxb = info.blockCells.i, nyb = info.blockCells.j, nzb = info.blockCells.k;
  // Variable names, space-padded to 4 characters; the datasets carry the padded name.
  h5::Id un = open("unknown names");
  expectClass(un.get(), "unknown names", H5T_STRING);
  std::vector<hsize_t> us = h5::shape(un.get());
  if (!(us.size() == 2 && us[1] == 1) && us.size() != 1) {
    fail("dataset 'unknown names' has shape " + h5::shapeString(us) + ", expected (variables, 1)");
  }
  // FLASH writes fixed-length strings; other writers (h5py from Python strings) variable-length.
  std::vector<std::string> names;
  if (!h5::readStrings(un.get(), &names)) fail("cannot read dataset 'unknown names'");
  bool firstVar = true;
  for (hsize_t v = 0; v < us[0]; ++v) {
    const std::string& padded = names[v];
    std::string name = trim(padded.c_str(), padded.size());
    if (name.empty())
      fail("dataset 'unknown names' holds an empty name at row " + std::to_string(v));
    std::string ds = h5::exists(file.get(), padded) ? padded : name;
    h5::Id vd = open(ds);
    expectClass(vd.get(), ds, H5T_FLOAT);
    expectShape(
        vd.get(), ds,
        {nb, static_cast<hsize_t>(nzb), static_cast<hsize_t>(nyb), static_cast<hsize_t>(nxb)});
    const std::size_t sz = h5::typeSize(vd.get());
    if (firstVar) info.precision = sz == 8 ? Precision::kFloat64 : Precision::kFloat32;
    firstVar = false;
    datasetName[name] = ds;
    info.variables.push_back(name);
  }
}

FlashFile::~FlashFile() = default;

namespace {

// A parameter's text as compared: lower case, trailing blanks (FLASH's padding) dropped.
std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const std::size_t end = s.find_last_not_of(' ');
  s.resize(end == std::string::npos ? 0 : end + 1);
  return s;
}

}  // namespace

std::string FlashInfo::stretching() const {
  for (const auto& [k, v] : strings) {
    const std::string value = lower(v);
    if (lower(k).find("stretch") != std::string::npos && !value.empty() && value != "uniform" &&
        value != "none" && value != "false" && value != ".false." && value != "0")
      return k + " = " + v;
  }
  for (const auto& [k, v] : integers) {
    if (lower(k).find("stretch") != std::string::npos && v != 0)
      return k + " = " + std::to_string(v);
  }
  // A stretch factor: 1 (or 0, unset) is a uniform grid.
  for (const auto& [k, v] : reals) {
    if (lower(k).find("stretch") != std::string::npos && v != 0 && v != 1) {
      std::ostringstream s;
      s << k << " = " << v;
      return s.str();
    }
  }
  return "";
}

std::string FlashInfo::geometry() const {
  const auto it = strings.find("geometry");
  const std::string g = it == strings.end() ? "" : lower(it->second);
  return g.empty() ? "cartesian" : g;
}

bool FlashFile::hasVariable(const std::string& name) const {
  return impl_->datasetName.count(name) > 0;
}

FloatBuffer FlashFile::readVariable(const std::string& name, const std::vector<int>& blocks) const {
  const Impl& m = *impl_;
  auto it = m.datasetName.find(name);
  if (it == m.datasetName.end()) {
    std::string known;
    for (const std::string& v : info_.variables) known += (known.empty() ? "" : ", ") + v;
    m.fail("no variable '" + name + "' (the file has: " + known + ")");
  }
  h5::Id ds = m.open(it->second);
  const hsize_t nb = static_cast<hsize_t>(info_.blockCount);
  const hsize_t cells =
      static_cast<hsize_t>(info_.blockCells.i * info_.blockCells.j * info_.blockCells.k);
  if (blocks.empty()) {
    FloatBuffer out(nb * cells);
    if (!out.empty() &&
        H5Dread(ds.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
      m.fail("cannot read variable '" + name + "' (truncated or damaged file?)");
    }
    return out;
  }
  FloatBuffer out(blocks.size() * cells);
  h5::Id fspace = h5::space(H5Dget_space(ds.get()));
  // Runs of consecutive block indices are read with one hyperslab each.
  std::size_t i = 0;
  while (i < blocks.size()) {
    std::size_t j = i + 1;
    while (j < blocks.size() && blocks[j] == blocks[j - 1] + 1) ++j;
    if (blocks[i] < 0 || static_cast<hsize_t>(blocks[j - 1]) >= nb) {
      m.fail("block index " + std::to_string(blocks[i] + 1) + " is out of range");
    }
    hsize_t start[4] = {static_cast<hsize_t>(blocks[i]), 0, 0, 0};
    hsize_t count[4] = {static_cast<hsize_t>(j - i), static_cast<hsize_t>(info_.blockCells.k),
                        static_cast<hsize_t>(info_.blockCells.j),
                        static_cast<hsize_t>(info_.blockCells.i)};
    H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
    hsize_t memCount = count[0] * cells;
    h5::Id mspace = h5::space(H5Screate_simple(1, &memCount, nullptr));
    if (H5Dread(ds.get(), H5T_NATIVE_FLOAT, mspace.get(), fspace.get(), H5P_DEFAULT,
                out.data() + i * cells) < 0) {
      m.fail("cannot read variable '" + name + "' (truncated or damaged file?)");
    }
    i = j;
  }
  return out;
}

namespace {

// readFlash's streaming pass: each variable in runs of blocks, in file order, so that ranges
// and violations come out as findNonFinite() and leafRange() give them for loaded data.
void scanVariables(const FlashFile& file, const Hierarchy& h, const std::vector<std::string>& vars,
                   const ReadOptions& options, FlashData* d) {
  const std::size_t blockBytes = static_cast<std::size_t>(h.cellsPerBlock()) * sizeof(float);
  const int total = static_cast<int>(h.blocks.size());
  const int chunk = static_cast<int>(
      std::clamp<std::size_t>(options.scanChunkBytes / std::max<std::size_t>(blockBytes, 1), 1,
                              static_cast<std::size_t>(std::max(total, 1))));
  std::vector<int> blocks;
  for (const std::string& name : vars) {
    const std::size_t room = options.validate.maxViolations > d->violations.size()
                                 ? options.validate.maxViolations - d->violations.size()
                                 : 0;
    FieldScan scan(h, name, room);
    for (int first = 0; first < total; first += chunk) {
      const int count = std::min(chunk, total - first);
      blocks.resize(static_cast<std::size_t>(count));
      for (int i = 0; i < count; ++i) blocks[static_cast<std::size_t>(i)] = first + i;
      scan.add(first, count, file.readVariable(name, blocks).data());
    }
    for (Violation& v : scan.violations()) d->violations.push_back(std::move(v));
    d->ranges.push_back({name, scan.min(), scan.max()});
  }
}

}  // namespace

FlashData readFlash(const std::string& path, const ReadOptions& options) {
  FlashFile file(path);
  FlashData d;
  d.info = file.info();
  BuildResult built = buildHierarchy(file.blockTable());
  d.hierarchy = std::move(built.hierarchy);
  d.violations = std::move(built.violations);
  d.usable = built.usable;
  if (!d.usable) return d;
  for (Violation& v : validateStructure(d.hierarchy, options.validate))
    d.violations.push_back(std::move(v));
  const std::vector<std::string> vars =
      options.variables.empty() ? d.info.variables : options.variables;
  if (options.loadFields) {
    for (const std::string& v : vars) d.hierarchy.variables.push_back({v, file.readVariable(v)});
    for (Violation& v : findNonFinite(d.hierarchy, options.validate.maxViolations))
      d.violations.push_back(std::move(v));
    for (const Variable& v : d.hierarchy.variables) {
      VariableRange r{v.name, 0, 0};
      leafRange(d.hierarchy, v, &r.min, &r.max);
      d.ranges.push_back(r);
    }
  } else if (options.scanFields) {
    scanVariables(file, d.hierarchy, vars, options, &d);
  }
  return d;
}

}  // namespace amrcast::flash
