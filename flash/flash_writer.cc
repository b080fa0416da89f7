// Writing the FLASH/PARAMESH HDF5 layout (DESIGN §3) from a linked hierarchy, atomically.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>

#include "common/atomic_file.h"
#include "common/error.h"
#include "flash/flash_file.h"
#include "flash/h5.h"

namespace amrcast::flash {
namespace {

// PARAMESH boundary code written for a face on the domain boundary (any value <= -20 is one).
constexpr int kBoundaryCode = -21;

class Writer {
 public:
  Writer(const std::string& path, hid_t file) : path_(path), file_(file) {}

  template <typename T>
  void write(const std::string& name, hid_t fileType, hid_t memType,
             const std::vector<hsize_t>& dims, const T* data) {
    h5::Id sp = h5::space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
    h5::Id ds = h5::dataset(
        H5Dcreate2(file_, name.c_str(), fileType, sp.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    hsize_t count = 1;
    for (hsize_t d : dims) count *= d;
    if (!ds ||
        (count > 0 && H5Dwrite(ds.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)) {
      throw Error(path_ + ": cannot write dataset '" + name + "' (disk full?)");
    }
    last_ = std::move(ds);
  }

  void attribute(const std::string& name, hid_t fileType, hid_t memType, const void* value) {
    hsize_t one = 1;
    h5::Id sp = h5::space(H5Screate_simple(1, &one, nullptr));
    h5::Id a = h5::attr(
        H5Acreate2(last_.get(), name.c_str(), fileType, sp.get(), H5P_DEFAULT, H5P_DEFAULT));
    if (!a || H5Awrite(a.get(), memType, value) < 0) {
      throw Error(path_ + ": cannot write attribute '" + name + "'");
    }
  }

  // A FLASH {name S80, value} table.
  template <typename T>
  void table(const std::string& name, const std::vector<std::pair<std::string, T>>& rows) {
    constexpr std::size_t kName = 80;
    const bool isString = std::is_same<T, std::string>::value;
    const std::size_t valueSize = isString ? kName : sizeof(T);
    const std::size_t rowSize = kName + valueSize;
    std::vector<char> buf(rows.size() * rowSize, '\0');
    for (std::size_t r = 0; r < rows.size(); ++r) {
      char* row = buf.data() + r * rowSize;
      // FLASH pads names with spaces to the full width; the last byte stays the terminator.
      std::memset(row, ' ', kName - 1);
      std::memcpy(row, rows[r].first.data(), std::min(rows[r].first.size(), kName - 1));
      if constexpr (std::is_same<T, std::string>::value) {
        std::memset(row + kName, ' ', kName - 1);
        std::memcpy(row + kName, rows[r].second.data(), std::min(rows[r].second.size(), kName - 1));
      } else {
        std::memcpy(row + kName, &rows[r].second, sizeof(T));
      }
    }
    h5::Id str = h5::stringType(kName);
    h5::Id ft = h5::type(H5Tcreate(H5T_COMPOUND, rowSize));
    H5Tinsert(ft.get(), "name", 0, str.get());
    hid_t valueType = str.get();
    if constexpr (std::is_same<T, int>::value) valueType = H5T_STD_I32LE;
    if constexpr (std::is_same<T, double>::value) valueType = H5T_IEEE_F64LE;
    H5Tinsert(ft.get(), "value", kName, valueType);
    h5::Id mt = h5::type(H5Tcreate(H5T_COMPOUND, rowSize));
    H5Tinsert(mt.get(), "name", 0, str.get());
    hid_t memValue = str.get();
    if constexpr (std::is_same<T, int>::value) memValue = H5T_NATIVE_INT;
    if constexpr (std::is_same<T, double>::value) memValue = H5T_NATIVE_DOUBLE;
    H5Tinsert(mt.get(), "value", kName, memValue);
    write(name, ft.get(), mt.get(), {rows.size()}, buf.data());
  }

  // A one-row compound of named fields, each an int, a double or a fixed-length string.
  struct Field {
    std::string name;
    enum Kind { kInt, kDouble, kString } kind;
    std::size_t size;  // string length
    long long i = 0;
    double d = 0;
    std::string s;
    static Field integer(std::string n, long long v) { return {std::move(n), kInt, 0, v, 0.0, {}}; }
    static Field real(std::string n, double v) { return {std::move(n), kDouble, 0, 0, v, {}}; }
    static Field text(std::string n, std::size_t size, std::string v) {
      return {std::move(n), kString, size, 0, 0.0, std::move(v)};
    }
  };
  void record(const std::string& name, const std::vector<Field>& fields) {
    std::size_t total = 0;
    for (const Field& f : fields)
      total += f.kind == Field::kInt ? 4 : f.kind == Field::kDouble ? 8 : f.size;
    std::vector<char> buf(total, '\0');
    h5::Id ft = h5::type(H5Tcreate(H5T_COMPOUND, total));
    std::vector<h5::Id> strings;
    std::size_t off = 0;
    for (const Field& f : fields) {
      if (f.kind == Field::kInt) {
        int v = static_cast<int>(f.i);
        std::memcpy(buf.data() + off, &v, 4);
        H5Tinsert(ft.get(), f.name.c_str(), off, H5T_NATIVE_INT);
        off += 4;
      } else if (f.kind == Field::kDouble) {
        std::memcpy(buf.data() + off, &f.d, 8);
        H5Tinsert(ft.get(), f.name.c_str(), off, H5T_NATIVE_DOUBLE);
        off += 8;
      } else {
        std::memset(buf.data() + off, ' ', f.size - 1);
        std::memcpy(buf.data() + off, f.s.data(), std::min(f.s.size(), f.size - 1));
        strings.push_back(h5::stringType(f.size));
        H5Tinsert(ft.get(), f.name.c_str(), off, strings.back().get());
        off += f.size;
      }
    }
    write(name, ft.get(), ft.get(), {1}, buf.data());
  }

 private:
  std::string path_;
  hid_t file_;
  h5::Id last_;
};

int nodeType(const Hierarchy& h, const Block& b) {
  if (b.leaf) return 1;
  for (int c = 0; c < h.childCount(); ++c) {
    if (b.children[c] >= 0 && h.blocks[b.children[c]].leaf) return 2;
  }
  return 3;
}

// One block's gid row: PARAMESH's 1-based links, or (ug) the Uniform Grid's 0-based ids with
// boundary codes elsewhere and y as (+y, -y), as FLASH's Uniform Grid writes them.
void gidRow(const Hierarchy& h, const Block& blk, bool ug, int* g) {
  const int dims = h.dims, gw = gidWidthFor(dims);
  if (ug) {
    for (int f = 0; f < 2 * dims; ++f) {
      const int from = f / 2 == 1 ? (f ^ 1) : f;
      g[f] = blk.neighbors[from] >= 0 ? blk.neighbors[from] : kBoundaryCode;
    }
    for (int s = 2 * dims; s < gw; ++s) g[s] = kBoundaryCode;
    return;
  }
  const Index3 n = h.levelBlocks(blk.level);
  for (int f = 0; f < 2 * dims; ++f) {
    const int a = f / 2;
    const bool boundary = (f % 2) ? blk.coord[a] == n[a] - 1 : blk.coord[a] == 0;
    g[f] = blk.neighbors[f] >= 0 ? blk.neighbors[f] + 1 : (boundary ? kBoundaryCode : -1);
  }
  g[2 * dims] = blk.parent >= 0 ? blk.parent + 1 : -1;
  for (int c = 0; c < (1 << dims); ++c) {
    g[2 * dims + 1 + c] = blk.children[c] >= 0 ? blk.children[c] + 1 : -1;
  }
}

void writeContents(const std::string& path, hid_t file, const Hierarchy& h, const WriteOptions& o) {
  Writer w(path, file);
  const hsize_t nb = h.blocks.size();
  const int dims = h.dims;
  const bool v7 = o.formatVersion == 7;
  const bool f64 = o.precision == Precision::kFloat64;
  const hid_t realFile = f64 ? H5T_IEEE_F64LE : H5T_IEEE_F32LE;

  // Variable names, space-padded to FLASH's four characters.
  std::vector<char> names(h.variables.size() * 4, ' ');
  for (std::size_t v = 0; v < h.variables.size(); ++v) {
    const std::string& n = h.variables[v].name;
    if (n.empty() || n.size() > 4) {
      throw UsageError(path + ": variable name '" + n +
                       "' must have 1 to 4 characters (FLASH's S4)");
    }
    std::memcpy(names.data() + v * 4, n.data(), n.size());
  }
  {
    h5::Id s4 = h5::stringType(4);
    H5Tset_strpad(s4.get(), H5T_STR_NULLTERM);
    w.write("unknown names", s4.get(), s4.get(), {h.variables.size(), 1}, names.data());
  }

  const bool ug = o.grid == GridUnit::kUniformGrid;
  if (ug && h.levelCount() != 1) {
    throw UsageError(path + ": a Uniform Grid file has one level, this hierarchy has " +
                     std::to_string(h.levelCount()));
  }
  std::vector<int> level(nb), type(nb), which(nb), proc(nb, 0);
  const int gw = gidWidthFor(dims);
  std::vector<int> gid(nb * gw, -1);
  const int geomCols = v7 ? dims : 3;
  std::vector<double> center(nb * geomCols), size(nb * geomCols), bbox(nb * geomCols * 2);
  for (hsize_t b = 0; b < nb; ++b) {
    const Block& blk = h.blocks[b];
    level[b] = blk.level + 1;
    type[b] = nodeType(h, blk);
    which[b] = -1;
    if (ug) proc[b] = static_cast<int>(b);  // one block per processor
    if (blk.parent >= 0) {
      for (int c = 0; c < h.childCount(); ++c) {
        if (h.blocks[blk.parent].children[c] == static_cast<int>(b)) which[b] = c + 1;
      }
    }
    gidRow(h, blk, ug, &gid[b * gw]);
    const Box3 box = h.blockBox(blk);
    for (int a = 0; a < geomCols; ++a) {
      center[b * geomCols + a] = box.center()[a];
      size[b * geomCols + a] = box.hi[a] - box.lo[a];
      bbox[(b * geomCols + a) * 2] = box.lo[a];
      bbox[(b * geomCols + a) * 2 + 1] = box.hi[a];
    }
  }
  w.write("refine level", H5T_STD_I32LE, H5T_NATIVE_INT, {nb}, level.data());
  w.write("node type", H5T_STD_I32LE, H5T_NATIVE_INT, {nb}, type.data());
  w.write("gid", H5T_STD_I32LE, H5T_NATIVE_INT, {nb, static_cast<hsize_t>(gw)}, gid.data());
  if (!v7) {
    w.write("which child", H5T_STD_I32LE, H5T_NATIVE_INT, {nb}, which.data());
    w.write("processor number", H5T_STD_I32LE, H5T_NATIVE_INT, {nb}, proc.data());
  }
  const hsize_t gc = static_cast<hsize_t>(geomCols);
  w.write("coordinates", realFile, H5T_NATIVE_DOUBLE, {nb, gc}, center.data());
  w.write("block size", realFile, H5T_NATIVE_DOUBLE, {nb, gc}, size.data());
  w.write("bounding box", realFile, H5T_NATIVE_DOUBLE, {nb, gc, 2}, bbox.data());

  const std::int64_t cells = h.cellsPerBlock();
  for (const Variable& v : h.variables) {
    if (v.data.size() != nb * static_cast<std::size_t>(cells)) {
      throw Error(path + ": variable '" + v.name + "' holds " + std::to_string(v.data.size()) +
                  " values, expected " + std::to_string(nb * cells));
    }
    std::string dsName = v.name;
    dsName.resize(4, ' ');
    w.write(dsName, realFile, H5T_NATIVE_FLOAT,
            {nb, static_cast<hsize_t>(h.blockCells.k), static_cast<hsize_t>(h.blockCells.j),
             static_cast<hsize_t>(h.blockCells.i)},
            v.data.data());
    // FLASH's extrema attributes are over leaf blocks.
    double lo, hi;
    leafRange(h, v, &lo, &hi);
    w.attribute("minimum", realFile, H5T_NATIVE_DOUBLE, &lo);
    w.attribute("maximum", realFile, H5T_NATIVE_DOUBLE, &hi);
  }

  char stamp[64];
  std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%m-%d-%Y  %H:%M:%S", std::gmtime(&now));
  using F = Writer::Field;
  if (v7) {
    int version = 7;
    w.write("file format version", H5T_STD_I32LE, H5T_NATIVE_INT, {1}, &version);
    w.record("simulation parameters",
             {F::integer("total blocks", static_cast<long long>(nb)), F::real("time", o.time),
              F::real("timestep", o.dt), F::real("redshift", 0.0),
              F::integer("number of steps", o.nstep), F::integer("nxb", h.blockCells.i),
              F::integer("nyb", h.blockCells.j), F::integer("nzb", h.blockCells.k)});
    return;
  }
  w.record("sim info",
           {F::integer("file format version", o.formatVersion),
            F::text("setup call", 400, o.setupCall), F::text("file creation time", 80, stamp),
            F::text("flash version", 80, "amrcast-synth (FLASH layout)"),
            F::text("build date", 80, stamp), F::text("build dir", 80, "amrcast"),
            F::text("build machine", 80, "amrcast"), F::text("cflags", 400, ""),
            F::text("fflags", 400, ""), F::text("setup time stamp", 80, stamp),
            F::text("build time stamp", 80, stamp)});
  const int lmax = h.levelCount();
  w.table<int>("integer scalars", {{"nxb", static_cast<int>(h.blockCells.i)},
                                   {"nyb", static_cast<int>(h.blockCells.j)},
                                   {"nzb", static_cast<int>(h.blockCells.k)},
                                   {"dimensionality", dims},
                                   {"globalnumblocks", static_cast<int>(nb)},
                                   {"nstep", static_cast<int>(o.nstep)},
                                   {"nbegin", 1},
                                   {"splitnumblocks", 0},
                                   {"splitnumparticles", 0}});
  w.table<double>("real scalars",
                  {{"time", o.time}, {"dt", o.dt}, {"dtold", o.dt}, {"redshift", 0.0}});
  if (ug) {
    w.table<int>("integer runtime parameters",
                 {{"iprocs", static_cast<int>(h.rootBlocks.i)},
                  {"jprocs", static_cast<int>(h.rootBlocks.j)},
                  {"kprocs", static_cast<int>(h.rootBlocks.k)},
                  {"igridsize", static_cast<int>(h.rootBlocks.i * h.blockCells.i)},
                  {"jgridsize", static_cast<int>(h.rootBlocks.j * h.blockCells.j)},
                  {"kgridsize", static_cast<int>(h.rootBlocks.k * h.blockCells.k)}});
  } else {
    w.table<int>("integer runtime parameters", {{"nblockx", static_cast<int>(h.rootBlocks.i)},
                                                {"nblocky", static_cast<int>(h.rootBlocks.j)},
                                                {"nblockz", static_cast<int>(h.rootBlocks.k)},
                                                {"lrefine_max", lmax},
                                                {"lrefine_min", 1}});
  }
  w.table<double>("real runtime parameters", {{"xmin", h.domain.lo.x},
                                              {"xmax", h.domain.hi.x},
                                              {"ymin", h.domain.lo.y},
                                              {"ymax", h.domain.hi.y},
                                              {"zmin", h.domain.lo.z},
                                              {"zmax", h.domain.hi.z}});
  std::vector<std::pair<std::string, std::string>> strings = o.stringParameters;
  bool geometry = false;
  for (const auto& [k, v] : strings) geometry = geometry || k == "geometry";
  if (!geometry) strings.insert(strings.begin(), {"geometry", "cartesian"});
  w.table<std::string>("string runtime parameters", strings);
  w.table<int>("logical runtime parameters", {{"useparticles", 0}});
  w.table<std::string>("string scalars", {{"file type", f64 ? "checkpoint" : "plot"}});
  w.table<int>("logical scalars", {{"restart", 0}});
}

}  // namespace

void writeFlash(const std::string& path, const Hierarchy& h, const WriteOptions& o) {
  h5::silenceErrors();
  if (o.formatVersion < 7 || o.formatVersion > 9) {
    throw UsageError("file format version " + std::to_string(o.formatVersion) +
                     " cannot be written (7, 8 or 9)");
  }
  if (!o.overwrite && access(path.c_str(), F_OK) == 0) {
    throw UsageError(path + ": exists (use --force to replace it)");
  }
  AtomicFile out(path);
  h5::Id file = h5::file(H5Fcreate(out.temp().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  if (!file) throw Error(path + ": cannot create the file (directory missing or not writable?)");
  writeContents(path, file.get(), h, o);
  if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) throw Error(path + ": cannot flush (disk full?)");
  file.reset();
  out.commit();
}

}  // namespace amrcast::flash
