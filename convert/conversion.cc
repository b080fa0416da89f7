// The conversion pipeline; see dataset.h.
#include "convert/conversion.h"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/error.h"
#include "common/folder_handle.h"
#include "common/progress.h"
#include "common/thread_limit.h"
#include "convert/derived.h"
#include "convert/streamed_pass.h"
#include "convert/uniform_mesh.h"
#include "dataset/f32_cache.h"
#include "dataset/float_grids.h"
#include "dataset/manifest.h"
#include "dataset/names.h"
#include "flash/flash_file.h"
#include "render/comm/communicator.h"

namespace amrcast::convert {
namespace fs = std::filesystem;
using dataset::Mapping;
using dataset::NonFinitePolicy;
using dataset::Q8Block;
using dataset::Q8Header;
using dataset::Quantizer;
using flash::FlashFile;
using flash::FlashInfo;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

std::uint32_t fileCrc32(const std::string& path, std::uint64_t* size,
                        const std::atomic<bool>* stop) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> buf(1 << 20);
  uLong c = crc32(0L, Z_NULL, 0);
  *size = 0;
  while (in && !(stop && *stop)) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize got = in.gcount();
    if (got <= 0) break;
    c = crc32(c, reinterpret_cast<const Bytef*>(buf.data()), static_cast<uInt>(got));
    *size += static_cast<std::uint64_t>(got);
  }
  return static_cast<std::uint32_t>(c);
}

namespace {

// The input's CRC-32 for the manifest, on a thread of its own from the start of a conversion:
// done at the end it took 0.7 s of 3.4 s (one variable of a 1.3 GB file, 2 cores), while most
// of a conversion keeps one core busy. A conversion that fails stops it at the next MiB.
class InputChecksum {
 public:
  explicit InputChecksum(const std::string& path)
      : thread_([this, path] {
          // Only on a core nothing else wants, so that it does not slow the vertex pass, which
          // keeps every core busy (80 001 blocks: 14.9 against 14.1–14.4 M cells/s before).
          sched_param none{};
          pthread_setschedparam(pthread_self(), SCHED_IDLE, &none);
          crc_ = fileCrc32(path, &bytes_, &stop_);
        }) {}
  ~InputChecksum() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  InputChecksum(const InputChecksum&) = delete;
  InputChecksum& operator=(const InputChecksum&) = delete;
  std::uint32_t wait(std::uint64_t* bytes) {
    if (thread_.joinable()) thread_.join();
    *bytes = bytes_;
    return crc_;
  }

 private:
  std::atomic<bool> stop_{false};
  std::uint32_t crc_ = 0;
  std::uint64_t bytes_ = 0;
  std::thread thread_;  // last: started once the members it writes exist
};

std::uint64_t fileSize(const fs::path& p) {
  std::error_code ec;
  const auto s = fs::file_size(p, ec);
  return ec ? 0 : static_cast<std::uint64_t>(s);
}

// Removes a temporary folder unless released: nothing half-written survives a failure.
struct TempDir {
  fs::path path;
  bool keep = false;
  ~TempDir() {
    if (!keep && !path.empty()) {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  }
};

// Repairs or reports NaN/Inf in one variable; returns the number of repaired cells.
std::uint64_t handleNonFinite(const std::string& input, const std::string& name, FloatBuffer& data,
                              std::int64_t cells, NonFinitePolicy policy) {
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  std::uint64_t bad = 0;
  std::int64_t first = -1;
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (std::isfinite(data[i])) {
      lo = std::min(lo, data[i]);
      hi = std::max(hi, data[i]);
    } else {
      if (first < 0) first = static_cast<std::int64_t>(i);
      ++bad;
    }
  }
  if (bad == 0) return 0;
  if (policy == NonFinitePolicy::kError)
    throw ValidationError(nonFiniteError(input, first / cells, name, bad));
  if (!(lo <= hi)) lo = hi = 0;  // nothing finite at all
  repairNonFinite(data, lo, hi, policy);
  return bad;
}

// The checks on the output path, before anything is read.
void checkOutput(const ConvertOptions& o, const fs::path& out, const fs::path& in) {
  if (out == in || in.string().rfind(out.string() + "/", 0) == 0) {
    throw UsageError(o.output + ": the output would overwrite the input " + o.input);
  }
  if (fs::exists(out) && !o.force)
    throw UsageError(o.output + ": exists (use --force to replace it)");
  if (fs::exists(out) && !fs::is_directory(out)) {
    throw UsageError(o.output + ": exists and is not a dataset folder; remove it first");
  }
  if (fs::exists(out) && !fs::exists(out / dataset::kManifestFile) && !fs::is_empty(out)) {
    throw UsageError(o.output + ": is a non-empty folder without manifest.json; not replacing it");
  }
  if (!fs::is_directory(out.parent_path())) {
    throw UsageError(o.output + ": the parent folder " + out.parent_path().string() +
                     " does not exist");
  }
}

// What a conversion will do, decided before any variable is read: the variables, the validated
// hierarchy, and the memory it needs (refused before allocating).
struct Plan {
  std::vector<std::string> vars, uniformVars;
  std::vector<DerivedVariable> derived;
  const DerivedVariable* derivedNamed(const std::string& name) const {
    for (const DerivedVariable& d : derived)
      if (d.name == name) return &d;
    return nullptr;
  }
  Hierarchy h;
  std::uint64_t maxMemory = 0;
  Index3 verts, lattice;
  std::uint64_t blocks = 0, cells = 0, vertsPerBlock = 0;
  // > 0: the vertex pass streams through windows of this many blocks (streamed_pass.h).
  int window = 0;
  bool uniform(const std::string& v) const {
    return std::find(uniformVars.begin(), uniformVars.end(), v) != uniformVars.end();
  }
};

std::vector<std::string> chooseVariables(const ConvertOptions& o, const FlashFile& file,
                                         std::vector<std::string>* uniformVars,
                                         std::vector<DerivedVariable>* derived) {
  const FlashInfo& info = file.info();
  std::vector<std::string> vars = o.variables.empty() ? info.variables : o.variables;
  for (const std::string& spec : o.derive) {
    derived->push_back(parseDerived(spec, info.variables));
    for (const DerivedVariable& d : *derived) {
      if (&d != &derived->back() && d.name == derived->back().name)
        throw UsageError("--derive: '" + d.name + "' is derived twice");
    }
  }
  for (const std::string& v : vars) {
    if (!file.hasVariable(v)) {
      std::string known;
      for (const std::string& k : info.variables) known += (known.empty() ? "" : ", ") + k;
      throw UsageError("--vars: no variable '" + v + "' in " + o.input + " (it has: " + known +
                       ")");
    }
  }
  for (const DerivedVariable& d : *derived) vars.push_back(d.name);
  if (o.uniform) {
    *uniformVars = o.uniformVariables.empty() ? vars : o.uniformVariables;
    for (const std::string& v : *uniformVars) {
      if (std::find(vars.begin(), vars.end(), v) == vars.end()) {
        throw UsageError("--uniform-vars: '" + v + "' is not among the converted variables");
      }
    }
  }
  return vars;
}

Hierarchy validHierarchy(const ConvertOptions& o, const FlashFile& file) {
  flash::BuildResult built = flash::buildHierarchy(file.blockTable());
  std::vector<Violation> problems = std::move(built.violations);
  if (built.usable) {
    ValidateOptions vo;
    vo.allowUnbalanced = o.allowUnbalanced;
    for (Violation& v : validateStructure(built.hierarchy, vo)) problems.push_back(std::move(v));
  }
  if (!problems.empty()) {
    throw ValidationError(o.input + ": " + problems[0].toString() +
                          (problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) +
                                                     " more; amrcast-info --check lists them)"
                                               : ""));
  }
  return std::move(built.hierarchy);
}

// A streamed conversion's memory (docs/conversion.md, "Streaming"): what it keeps whole (the
// hierarchy, every parent's cells, one variable's 8-bit bricks, the largest level grid of
// levels.vdb) and, per block of a window, its cells and brick with a halo of up to three times
// as many blocks. Sets p.window, or refuses when not even a small window fits.
void planWindow(const ConvertOptions& o, Plan& p) {
  std::uint64_t parents = 0, largestLevel = 0;
  std::vector<std::uint64_t> perLevel(static_cast<std::size_t>(p.h.levelCount()), 0);
  for (const Block& b : p.h.blocks) {
    parents += b.leaf ? 0 : 1;
    largestLevel = std::max(largestLevel, ++perLevel[static_cast<std::size_t>(b.level)]);
  }
  // The level grids' leaf nodes line up with the blocks (8³ voxels): about a block's cells,
  // and half as much again for the shared vertex layers where finer blocks end.
  const std::uint64_t topology = p.blocks * (sizeof(Block) + 64);
  const std::uint64_t whole = topology + p.blocks * p.vertsPerBlock + parents * p.cells * 4;
  const std::uint64_t grid = topology + largestLevel * p.cells * 4 * 3 / 2;
  const std::uint64_t perWindowBlock = 4 * (p.cells * 4 + p.vertsPerBlock * 4);
  const std::uint64_t fixed = std::max(whole, grid) + (std::uint64_t{48} << 20);
  if (o.streamWindowBlocks > 0) {
    p.window = o.streamWindowBlocks;
  } else if (p.maxMemory > fixed + 64 * perWindowBlock) {
    p.window = static_cast<int>(
        std::min<std::uint64_t>((p.maxMemory - fixed) / perWindowBlock, std::uint64_t{1} << 20));
  } else {
    throw UsageError("--max-memory: even streamed, converting needs about " +
                     formatBytes(static_cast<double>(fixed + 64 * perWindowBlock)) +
                     ", more than the limit of " + formatBytes(static_cast<double>(p.maxMemory)));
  }
  if (o.uniform) {
    throw UsageError("--uniform: the uniform mesh needs every variable in memory (about " +
                     formatBytes(static_cast<double>(uniformBytes(p.h, o.uniformVdb))) +
                     "), more than --max-memory allows; drop --uniform or raise --max-memory");
  }
}

void checkBudget(const ConvertOptions& o, Plan& p) {
  const std::uint64_t adaptiveBytes =
      p.blocks * (p.cells * 4 * 2 + p.vertsPerBlock * (4 * p.vars.size() + 1));
  if ((p.maxMemory && adaptiveBytes > p.maxMemory) || o.streamWindowBlocks > 0 || o.comm) {
    planWindow(o, p);
    return;
  }
  if (!o.uniform) return;
  const std::uint64_t need =
      adaptiveBytes + uniformBytes(p.h, o.uniformVdb) * (o.uniformVdb ? 2 : 1);
  if (p.maxMemory && need > p.maxMemory) {
    throw UsageError("--max-memory: the uniform mesh of " + std::to_string(p.lattice.i) + "x" +
                     std::to_string(p.lattice.j) + "x" + std::to_string(p.lattice.k) +
                     " vertices needs about " + formatBytes(static_cast<double>(need)) +
                     ", more than the limit of " + formatBytes(static_cast<double>(p.maxMemory)) +
                     " (raise --max-memory or drop --uniform)");
  }
}

Plan makePlan(const ConvertOptions& o, const FlashFile& file) {
  const int dims = file.info().dims;
  if (dims < 2) {
    throw UnsupportedError(o.input + ": a 1D file; amrcast converts 2D and 3D files only");
  }
  // A 2D file in any geometry is a map in its own coordinates (x, y; r, z; r, phi; r, theta).
  const std::string geometry = file.info().geometry();
  try {
    dataset::coordinateNames(geometry);
  } catch (const FormatError&) {
    throw UnsupportedError(o.input + ": an unknown geometry '" + geometry +
                           "' (the 'geometry' runtime parameter); amrcast knows cartesian, "
                           "cylindrical, polar and spherical");
  }
  if (dims == 3 && geometry != "cartesian") {
    throw UnsupportedError(o.input + ": a 3D " + geometry +
                           " geometry (the 'geometry' runtime parameter); amrcast converts "
                           "Cartesian files only");
  }
  const std::string stretched = file.info().stretching();
  if (!stretched.empty()) {
    throw UnsupportedError(o.input + ": a stretched grid (" + stretched +
                           "); amrcast converts uniform cell spacings only");
  }
  Plan p;
  p.vars = chooseVariables(o, file, &p.uniformVars, &p.derived);
  p.h = validHierarchy(o, file);
  // Under mpirun the budget is each rank's; by default the ranks share half the machine's
  // memory (they may all run on it).
  p.maxMemory =
      o.maxMemory ? o.maxMemory
                  : physicalMemory() / 2 / static_cast<std::uint64_t>(o.comm ? o.comm->size() : 1);
  p.blocks = p.h.blocks.size();
  p.cells = static_cast<std::uint64_t>(p.h.cellsPerBlock());
  p.verts = {p.h.blockCells.i + 1, p.h.blockCells.j + 1, dims == 3 ? p.h.blockCells.k + 1 : 1};
  p.vertsPerBlock = static_cast<std::uint64_t>(p.verts.i * p.verts.j * p.verts.k);
  p.lattice = uniformLattice(p.h);
  checkBudget(o, p);
  return p;
}

// One variable through the pipeline; its manifest entry and vertex field.
struct VariablePass {
  dataset::ManifestVariable entry;
  VertexField field;
  Hierarchy h;  // the plan's hierarchy holding this variable, parents restricted
};

// Reads a variable, repairs or refuses non-finite values, restricts to the parents (comparing
// with what the file held for them) and records its leaf range.
void readCells(const ConvertOptions& o, const Plan& p, const FlashFile& file, VariablePass* v) {
  const std::string& name = v->entry.name;
  v->h = p.h;
  // Moved in, not through an initializer list (which would copy every cell once more).
  v->h.variables.resize(1);
  v->h.variables[0].name = name;
  if (const DerivedVariable* d = p.derivedNamed(name)) {
    v->entry.derived = d->expression;
    v->h.variables[0].data =
        evaluateDerived(*d, [&](const std::string& operand) { return file.readVariable(operand); });
  } else {
    v->h.variables[0].data = file.readVariable(name);
  }
  FloatBuffer& data = v->h.variables[0].data;
  v->entry.nonFiniteRepaired =
      handleNonFinite(o.input, name, data, p.h.cellsPerBlock(), o.nonFinite);
  // The file's parent cells, to compare with their restriction (leaves do not change).
  std::vector<float> fromFile;
  for (std::size_t b = 0; b < p.blocks; ++b) {
    if (!p.h.blocks[b].leaf)
      fromFile.insert(fromFile.end(), data.begin() + static_cast<std::ptrdiff_t>(b * p.cells),
                      data.begin() + static_cast<std::ptrdiff_t>((b + 1) * p.cells));
  }
  restrictToParents(v->h);
  double parentDiff = 0;
  float cmin = std::numeric_limits<float>::infinity(), cmax = -cmin;
  const float* before = fromFile.data();
  for (std::size_t b = 0; b < p.blocks; ++b) {
    const float* x = data.data() + b * p.cells;
    if (p.h.blocks[b].leaf) {
      for (std::uint64_t c = 0; c < p.cells; ++c) {
        cmin = std::min(cmin, x[c]);
        cmax = std::max(cmax, x[c]);
      }
      continue;
    }
    for (std::uint64_t c = 0; c < p.cells; ++c)
      parentDiff = std::max(parentDiff, std::fabs(static_cast<double>(before[c]) - x[c]));
    before += p.cells;
  }
  v->entry.parentMaxDifference = parentDiff;
  v->entry.cellMin = cmin;
  v->entry.cellMax = cmax;
}

// The quantizer over the vertex range (trilinear values never leave it).
// smallestPositive: of the vertex values, 0 when none is (the log mapping's default floor).
Quantizer quantizerFor(const ConvertOptions& o, float vertexMin, float vertexMax,
                       double smallestPositive) {
  const bool defaultFloor = o.quantize == Mapping::kLog && o.logFloor <= 0;
  return Quantizer::make(o.quantize, vertexMin, vertexMax,
                         defaultFloor ? smallestPositive : o.logFloor);
}

Quantizer quantizerFor(const ConvertOptions& o, const VertexField& vf) {
  double smallest = std::numeric_limits<double>::infinity();
  if (o.quantize == Mapping::kLog && o.logFloor <= 0) {
    for (float x : vf.data) {
      if (x > 0) smallest = std::min(smallest, static_cast<double>(x));
    }
  }
  return quantizerFor(o, vf.min, vf.max, std::isfinite(smallest) ? smallest : 0);
}

Q8Header q8Header(const ConvertOptions& o, const Plan& p, const std::string& name,
                  const Quantizer& q, std::uint64_t repaired) {
  Q8Header head;
  head.variable = name;
  head.domain = p.h.domain;
  head.blockCells = p.h.blockCells;
  head.rootBlocks = p.h.rootBlocks;
  head.levelCount = static_cast<std::uint32_t>(p.h.levelCount());
  head.brickVerts = p.verts;
  head.quantizer = q;
  head.nonFinite = o.nonFinite;
  head.nonFiniteCount = repaired;
  head.codec = o.compress;
  return head;
}

// The float vertex bricks of blocks first … first + count − 1 into out.
using BrickSource = std::function<void(std::size_t first, std::size_t count, float* out)>;

BrickSource bricksOf(const Plan& p, const VertexField& f) {
  return [&p, &f](std::size_t first, std::size_t count, float* out) {
    std::copy_n(f.data.data() + first * p.vertsPerBlock, count * p.vertsPerBlock, out);
  };
}

// Quantizes the bricks of blocks [begin, end) a window at a time, in block order, into writer:
// the 8-bit bricks are never all in memory.
void encodeBricks(const Plan& p, const Quantizer& q, const BrickSource& source, std::size_t begin,
                  std::size_t end, dataset::Q8Writer& writer) {
  const std::size_t window = 4096;
  std::vector<float> values;
  std::vector<std::uint8_t> bytes;
  for (std::size_t first = begin; first < end; first += window) {
    const std::size_t count = std::min<std::size_t>(window, end - first);
    values.resize(count * p.vertsPerBlock);
    bytes.resize(values.size());
    source(first, count, values.data());
    q.quantize(values.data(), values.size(), bytes.data());
    for (std::size_t i = 0; i < count; ++i) {
      const Block& blk = p.h.blocks[first + i];
      Q8Block b;
      b.level = blk.level;
      b.leaf = blk.leaf;
      b.coord = blk.coord;
      writer.add(b, bytes.data() + i * p.vertsPerBlock);
    }
  }
}

// The cache written: its manifest entry.
void recordCache(const Quantizer& q, const fs::path& dir, float vertexMin, float vertexMax,
                 dataset::ManifestVariable* entry) {
  dataset::ManifestVariable& e = *entry;
  e.q8Bytes = fileSize(dir / e.q8File);
  e.vertexMin = vertexMin;
  e.vertexMax = vertexMax;
  e.mapping = dataset::toString(q.mapping);
  e.quantMin = q.min;
  e.quantMax = q.max;
  e.quantFloor = q.floor;
  e.quantStep = q.step();
}

// With `floats`, <var>.f32 (the float bricks of `source`, for renders of float data without
// OpenVDB) beside <var>.q8, which is written; without, none.
void writeFloatCache(const Plan& p, const Q8Header& head, const fs::path& dir,
                     const BrickSource& source, bool floats, dataset::ManifestVariable* entry) {
  entry->f32File = floats ? dataset::f32FileName(entry->name) : "";
  entry->f32Bytes = 0;
  if (!floats) return;
  const fs::path path = dir / entry->f32File;
  dataset::F32Writer writer(path.string(), entry->name, p.blocks, head.brickVerts);
  const std::size_t window = 4096;
  std::vector<float> values;
  for (std::size_t first = 0; first < p.blocks; first += window) {
    const std::size_t count = std::min<std::size_t>(window, p.blocks - first);
    values.resize(count * p.vertsPerBlock);
    source(first, count, values.data());
    for (std::size_t i = 0; i < count; ++i) writer.add(values.data() + i * p.vertsPerBlock);
  }
  const dataset::Q8File q8((dir / entry->q8File).string(), dataset::Q8File::Verify::kStructure);
  writer.commit(q8.crc());
  entry->f32Bytes = fileSize(path);
}

// Writes <var>.q8 from `source`, and with `floats` <var>.f32.
void writeCache(const Plan& p, const Q8Header& head, const fs::path& dir, const BrickSource& source,
                float vertexMin, float vertexMax, bool floats, dataset::ManifestVariable* entry) {
  entry->q8File = dataset::q8FileName(entry->name);
  dataset::Q8Writer writer((dir / entry->q8File).string(), head, p.blocks);
  encodeBricks(p, head.quantizer, source, 0, p.blocks, writer);
  writer.commit();
  writeFloatCache(p, head, dir, source, floats, entry);
  recordCache(head.quantizer, dir, vertexMin, vertexMax, entry);
}

// writeCache() by every rank under mpirun (docs/conversion.md, "Several processes"): each
// encodes its share of the block order, a run of consecutive blocks, into a spool; the shares'
// stored sizes, exclusive-scanned (MPI_Exscan), are their offsets in the file; each copies its
// bricks there, and rank 0 writes the header, table and checksum. The bytes of writeCache().
void writeCacheShared(render::Communicator& comm, const Plan& p, const Q8Header& head,
                      const fs::path& dir, const BrickSource& source, float vertexMin,
                      float vertexMax, bool floats, dataset::ManifestVariable* entry) {
  entry->q8File = dataset::q8FileName(entry->name);
  const std::string file = (dir / entry->q8File).string();
  const auto [begin, end] = shareOf(&comm, p.blocks);
  const std::string spool =
      (dir / ("." + entry->q8File + ".share" + std::to_string(comm.rank()))).string();
  std::unique_ptr<dataset::Q8Writer> share;
  std::string error;
  try {
    share = std::make_unique<dataset::Q8Writer>(dataset::Q8Writer::Share{}, spool, head);
    encodeBricks(p, head.quantizer, source, begin, end, *share);
  } catch (const std::exception& e) {
    error = e.what();
  }
  render::agree(comm, error);  // a failed share ends every rank with one message
  const std::uint64_t offset = comm.exscanSum(share->storedBytes());
  std::vector<std::uint8_t> summary;
  try {
    summary = share->placeShare(file, p.blocks, offset);
  } catch (const std::exception& e) {
    error = e.what();
  }
  render::agree(comm, error);
  share.reset();  // and its spool
  const std::vector<render::Bytes> all =
      comm.gather(render::Bytes(summary.begin(), summary.end()), 0);
  if (comm.rank() != 0) return;
  std::vector<std::vector<std::uint8_t>> summaries;
  for (const render::Bytes& b : all) summaries.emplace_back(b.begin(), b.end());
  dataset::Q8Writer::finishShared(file, head, p.blocks, summaries);
  // Rank 0 alone, as it writes levels.vdb: every rank's bricks are in the spill file.
  writeFloatCache(p, head, dir, source, floats, entry);
  recordCache(head.quantizer, dir, vertexMin, vertexMax, entry);
}

// The uniform mesh at the finest level: uniform-<var>.q8, and .vdb on request.
// The uniform mesh's tile: per axis the largest power of two up to 64 cells that divides the
// lattice into at least 4 tiles (or 1 cell). 64³ cells (a 275 KiB brick, cache-sized) rendered
// the default bow shock fastest: 0.083 s against 0.102 s for 32³ and 0.119 s for 16³ (512²,
// 2 threads): fewer tiles mean fewer segments, more tiles more empty space skipped.
// A 2D lattice's one layer is one tile of one vertex layer (blockCells 1, brickVerts 1 along z,
// as in the 2D block cache).
Index3 uniformTile(Index3 lattice) {
  Index3 t{1, 1, 1};
  for (int a = 0; a < 3; ++a) {
    const std::int64_t cells = lattice[a] - 1;
    if (cells == 0) continue;
    t[a] = 64;
    while (t[a] > 1 && (cells % t[a] != 0 || cells / t[a] < 4)) t[a] /= 2;
  }
  return t;
}

void writeUniform(const ConvertOptions& o, const Plan& p, Q8Header head, const fs::path& dir,
                  Progress& progress, VariablePass* v) {
  const Quantizer& q = head.quantizer;
  const std::uint64_t points = static_cast<std::uint64_t>(p.lattice.i) * p.lattice.j * p.lattice.k;
  std::vector<std::uint8_t> dense(points);
  std::vector<float> denseFloat(o.uniformVdb ? points : 0);
  progress.begin("uniform " + v->entry.name, 1);
  resampleUniform(
      v->h, v->field,
      [&](std::uint64_t first, const float* values, std::size_t count) {
        std::uint8_t* d = dense.data() + first;
        for (std::size_t i = 0; i < count; ++i) d[i] = q.quantize(values[i]);
        if (o.uniformVdb) std::copy_n(values, count, denseFloat.data() + first);
      },
      nullptr);
  checkInterrupted();
  // Tiled: bricks of up to 32³ cells sharing their faces' vertices, x fastest within a tile and
  // tiles in x-fastest order, so that a ray's samples stay in a cache-sized brick and tiles the
  // transfer function leaves transparent are skipped (docs/formats.md).
  const Index3 tile = uniformTile(p.lattice);
  head.dense = false;
  head.levelCount = 1;
  head.blockCells = tile;
  for (int a = 0; a < 3; ++a) {
    const bool flat = p.lattice[a] == 1;
    head.brickVerts[a] = flat ? 1 : tile[a] + 1;
    head.rootBlocks[a] = flat ? 1 : (p.lattice[a] - 1) / tile[a];
  }
  const Index3 n = head.rootBlocks, bv = head.brickVerts;
  const std::uint64_t brickBytes = static_cast<std::uint64_t>(bv.i * bv.j * bv.k);
  std::vector<std::uint8_t> bricks(static_cast<std::size_t>(n.i * n.j * n.k) * brickBytes);
  std::vector<Q8Block> blocks;
  std::vector<const std::uint8_t*> brickPtrs;
  for (std::int64_t tk = 0; tk < n.k; ++tk)
    for (std::int64_t tj = 0; tj < n.j; ++tj)
      for (std::int64_t ti = 0; ti < n.i; ++ti) {
        std::uint8_t* d = bricks.data() + blocks.size() * brickBytes;
        for (std::int64_t k = 0; k < bv.k; ++k)
          for (std::int64_t j = 0; j < bv.j; ++j) {
            const std::uint64_t src = static_cast<std::uint64_t>(
                ((tk * tile.k + k) * p.lattice.j + tj * tile.j + j) * p.lattice.i + ti * tile.i);
            std::memcpy(d + (k * bv.j + j) * bv.i, dense.data() + src,
                        static_cast<std::size_t>(bv.i));
          }
        Q8Block b;
        b.coord = {ti, tj, tk};
        blocks.push_back(b);
        brickPtrs.push_back(d);
      }
  dataset::ManifestVariable& e = v->entry;
  e.uniformQ8File = dataset::uniformQ8FileName(e.name);
  dataset::writeQ8((dir / e.uniformQ8File).string(), head, std::move(blocks), brickPtrs);
  e.uniformQ8Bytes = fileSize(dir / e.uniformQ8File);
  if (!o.uniformVdb) return;
  e.uniformVdbFile = dataset::uniformVdbFileName(e.name);
  dataset::writeDenseVdbOnDemand((dir / e.uniformVdbFile).string(), e.name, denseFloat.data(),
                                 p.lattice, p.h.cellSize(p.h.levelCount() - 1), p.h.domain.lo);
  e.uniformVdbBytes = fileSize(dir / e.uniformVdbFile);
}

VariablePass convertVariable(const ConvertOptions& o, const Plan& p, const FlashFile& file,
                             const std::string& name, const fs::path& dir, Progress& progress,
                             dataset::ConversionTimings* t) {
  VariablePass v;
  v.entry.name = name;
  progress.begin("reading " + name, 1);
  auto t0 = Clock::now();
  readCells(o, p, file, &v);
  t->read += seconds(t0);

  progress.begin("vertices " + name, 1);
  t0 = Clock::now();
  VertexOptions vo;
  vo.mode = o.vertexMode;
  vo.threads = o.threads;
  v.field = computeVertexField(v.h, v.h.variables[0], vo);
  t->vertex += seconds(t0);
  checkInterrupted();

  t0 = Clock::now();
  const Q8Header head = q8Header(o, p, name, quantizerFor(o, v.field), v.entry.nonFiniteRepaired);
  writeCache(p, head, dir, bricksOf(p, v.field), v.field.min, v.field.max, o.floatCache, &v.entry);
  t->q8 += seconds(t0);
  if (p.uniform(name)) {
    t0 = Clock::now();
    writeUniform(o, p, head, dir, progress, &v);
    t->uniform += seconds(t0);
  }
  progress.end();
  return v;
}

// The spill file of a streamed variable's float vertex bricks, in the temporary folder.
fs::path spillPath(const fs::path& dir, const std::string& name) {
  return dir / ("." + name + ".vertices");
}

// convertVariable() in bounded memory: the vertex pass streamed (streamed_pass.h) into a spill
// file, then the 8-bit bricks quantized from it. Same manifest entry and .q8 bytes.
dataset::ManifestVariable streamVariable(const ConvertOptions& o, const Plan& p,
                                         const FlashFile& file, const std::string& name,
                                         const fs::path& dir, Progress& progress,
                                         dataset::ConversionTimings* t) {
  dataset::ManifestVariable e;
  e.name = name;
  const DerivedVariable* derived = p.derivedNamed(name);
  if (derived) e.derived = derived->expression;
  const CellReader read = [&](const std::vector<int>& blocks) -> FloatBuffer {
    if (blocks.empty()) return {};  // readVariable() reads every block for an empty list
    if (!derived) return file.readVariable(name, blocks);
    return evaluateDerived(
        *derived, [&](const std::string& operand) { return file.readVariable(operand, blocks); });
  };
  progress.begin("vertices " + name + " (streamed)", 1);
  auto t0 = Clock::now();
  StreamOptions so;
  so.input = o.input;
  so.name = name;
  so.nonFinite = o.nonFinite;
  so.vertex.mode = o.vertexMode;
  so.vertex.threads = o.threads;
  so.windowBlocks = p.window;
  so.comm = o.comm;
  const bool root = !o.comm || o.comm->rank() == 0;
  if (o.comm) {
    if (root) createSpill(spillPath(dir, name).string());
    o.comm->allreduceMax(0);  // the spill file exists before any rank writes into it
  }
  StreamedField s;
  try {
    s = streamVertexField(p.h, read, so, spillPath(dir, name).string());
  } catch (const ValidationError& invalid) {
    // Found by every rank alike (the scan's counts are combined): said once, by rank 0.
    if (!o.comm) throw;
    throw render::AgreedFailure(invalid.what(), root);
  }
  if (o.comm) o.comm->allreduceMax(0);  // every rank's bricks are in the spill file
  t->vertex += seconds(t0);
  e.nonFiniteRepaired = s.nonFiniteRepaired;
  e.parentMaxDifference = s.parentMaxDifference;
  e.cellMin = s.cellMin;
  e.cellMax = s.cellMax;
  t0 = Clock::now();
  const Q8Header head =
      q8Header(o, p, name, quantizerFor(o, s.vertexMin, s.vertexMax, s.smallestPositive),
               s.nonFiniteRepaired);
  const SpillReader spill(spillPath(dir, name).string(), p.vertsPerBlock);
  const BrickSource source = [&spill](std::size_t first, std::size_t count, float* out) {
    spill.read(first, count, out);
  };
  if (o.comm) {
    writeCacheShared(*o.comm, p, head, dir, source, s.vertexMin, s.vertexMax, o.floatCache, &e);
  } else {
    writeCache(p, head, dir, source, s.vertexMin, s.vertexMax, o.floatCache, &e);
  }
  t->q8 += seconds(t0);
  progress.end();
  return e;
}

// levels.vdb built from the spill files, each level grid from its blocks' bricks.
void writeStreamedLevels(const Plan& p, const fs::path& dir) {
  std::vector<std::unique_ptr<SpillReader>> spills;
  std::vector<dataset::VertexBricks> bricks;
  for (const std::string& name : p.vars) {
    spills.push_back(std::make_unique<SpillReader>(spillPath(dir, name).string(), p.vertsPerBlock));
    const SpillReader* s = spills.back().get();
    bricks.push_back({name, p.verts, nullptr, [s](int block, float* out) {
                        s->read(static_cast<std::size_t>(block), 1, out);
                      }});
  }
  dataset::writeLevelsVdbOnDemand((dir / dataset::kLevelsVdbFile).string(), p.h, bricks);
}

// The end of a streamed conversion: levels.vdb, then the spill files removed.
void finishStreamed(const ConvertOptions& o, const Plan& p, const fs::path& dir,
                    Progress& progress) {
  if (o.levelsVdb) {
    progress.begin(dataset::kLevelsVdbFile, 1);
    writeStreamedLevels(p, dir);
    progress.end();
  }
  for (const std::string& name : p.vars) fs::remove(spillPath(dir, name));
}

// The paper's storage comparison (DESIGN §4), per variable: measured beside the formulas.
dataset::StorageTable storageTable(const Plan& p,
                                   const std::vector<dataset::ManifestVariable>& vars,
                                   std::uint64_t vdbBytes) {
  std::uint64_t leaves = 0, q8Bytes = 0, f32Bytes = 0, uniformQ8Bytes = 0, uniformVdbBytes = 0;
  for (const Block& b : p.h.blocks) leaves += b.leaf ? 1 : 0;
  for (const dataset::ManifestVariable& v : vars) {
    q8Bytes += v.q8Bytes;
    f32Bytes += v.f32Bytes;
    uniformQ8Bytes += v.uniformQ8Bytes;
    uniformVdbBytes += v.uniformVdbBytes;
  }
  const Index3 u = p.lattice;
  const double nv = static_cast<double>(vars.size());
  dataset::StorageTable s;
  s.blocks = p.blocks;
  s.leaves = leaves;
  s.levels = p.h.levelCount();
  s.blockCells = p.cells;
  s.blockVertices = p.vertsPerBlock;
  // A 2D mesh's one layer of vertices spans one layer of cells.
  auto cellsAlong = [](std::int64_t vertices) { return vertices > 1 ? vertices - 1 : 1; };
  s.uniformCells = static_cast<double>(cellsAlong(u.i)) * cellsAlong(u.j) * cellsAlong(u.k);
  s.uniformVertices = static_cast<double>(u.i) * u.j * u.k;
  s.cellFloatBytes = static_cast<double>(p.blocks * p.cells * 4);
  s.leafCellFloatBytes = static_cast<double>(leaves * p.cells * 4);
  s.vertexFloatBytes = static_cast<double>(p.blocks * p.vertsPerBlock * 4);
  s.vertexU8Bytes = static_cast<double>(p.blocks * p.vertsPerBlock);
  s.q8Bytes = static_cast<double>(q8Bytes) / nv;
  s.vdbBytes = static_cast<double>(vdbBytes) / nv;
  s.uniformFloatBytes = s.uniformVertices * 4;
  s.uniformU8Bytes = s.uniformVertices;
  s.uniformCellFloatBytes = s.uniformCells * 4;
  s.ratioUniformU8ToQ8 = s.uniformVertices / s.q8Bytes;
  s.ratioUniformFloatToVertexFloat = s.uniformVertices * 4 / s.vertexFloatBytes;
  s.ratioUniformCellsToAmrCells = s.uniformCells / static_cast<double>(p.blocks * p.cells);
  s.ratioUniformFloatToVdb = s.vdbBytes > 0 ? s.uniformVertices * 4 / s.vdbBytes : 0;  // 0: none
  const double nu = static_cast<double>(p.uniformVars.size());
  if (uniformQ8Bytes) s.uniformQ8Bytes = static_cast<double>(uniformQ8Bytes) / nu;
  if (uniformVdbBytes) s.uniformVdbBytes = static_cast<double>(uniformVdbBytes) / nu;
  if (f32Bytes) s.f32Bytes = static_cast<double>(f32Bytes) / nv;
  return s;
}

dataset::ManifestInput describeInput(const ConvertOptions& o, const FlashInfo& info,
                                     InputChecksum& checksum) {
  dataset::ManifestInput in;
  in.path = fs::absolute(o.input).string();
  in.crc32 = checksum.wait(&in.bytes);
  in.formatVersion = info.formatVersion;
  in.flashVersion = info.flashVersion;
  in.fileType = info.fileType();
  in.precision = flash::toString(info.precision);
  in.time = info.time;
  in.nstep = info.nstep;
  return in;
}

dataset::Manifest makeManifest(const ConvertOptions& o, const Plan& p, const FlashInfo& info,
                               InputChecksum& checksum, std::vector<dataset::ManifestVariable> vars,
                               const fs::path& dir) {
  const Hierarchy& h = p.h;
  dataset::Manifest m;
  char stamp[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  m.created = stamp;
  m.command = o.commandLine;
  m.input = describeInput(o, info, checksum);
  m.vertexMode = o.vertexMode == VertexMode::kConforming ? "conforming" : "average";
  m.options = {p.vars,
               dataset::toString(o.quantize),
               o.logFloor,
               o.uniform,
               p.uniformVars,
               o.uniformVdb,
               dataset::toString(o.nonFinite),
               o.allowUnbalanced,
               o.maxMemory ? o.maxMemory : physicalMemory() / 2,  // as given: not per rank
               o.threads,
               dataset::toString(o.compress),
               o.floatCache};
  m.dims = h.dims;
  m.geometry = info.geometry();
  m.domain = h.domain;
  m.rootBlocks = h.rootBlocks;
  m.blockSize = h.blockCells;
  m.uniformLattice = p.lattice;
  m.levels = h.levelCount();
  m.blocks = static_cast<std::int64_t>(p.blocks);
  for (const Block& b : h.blocks) m.leaves += b.leaf ? 1 : 0;
  for (int l = 0; l < m.levels; ++l) {
    dataset::ManifestLevel level{l + 1, 0, 0, h.cellSize(l)};
    for (const Block& blk : h.blocks) {
      if (blk.level != l) continue;
      ++level.blocks;
      level.leaves += blk.leaf ? 1 : 0;
    }
    m.perLevel.push_back(level);
  }
  m.variables = std::move(vars);
  for (const auto& entry : fs::directory_iterator(dir))
    m.outputs.push_back({entry.path().filename().string(), fileSize(entry.path())});
  return m;
}

// Where a replaced dataset that a render still reads is kept: OUT.old-PID[-N].
fs::path retiredPath(const fs::path& out) {
  const std::string base = out.filename().string() + ".old-" + std::to_string(getpid());
  fs::path p = out.parent_path() / base;
  for (int n = 1; fs::exists(p); ++n) p = out.parent_path() / (base + "-" + std::to_string(n));
  return p;
}

// Removes the replaced datasets kept for renders that read them (OUT.old-*), those no render
// holds any more. Under the output lock; a folder that cannot be removed now is tried next time.
void removeRetired(const fs::path& out) {
  const std::string prefix = out.filename().string() + ".old-";
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(out.parent_path(), ec)) {
    if (e.path().filename().string().rfind(prefix, 0) != 0) continue;
    try {
      removeUnlessRead(e.path().string());
    } catch (const Error&) {
    }
  }
}

// Swaps the finished folder into place. An old dataset (with --force) is exchanged with the new
// one in one renameat2(RENAME_EXCHANGE), so that the path always names a whole dataset, the old
// or the new. The old one is then removed, unless a render holds it (FolderHandle): it is kept
// whole, as OUT.old-PID, until a later conversion finds it free. Returns a note then.
std::string commitFolder(const ConvertOptions& o, TempDir& tmp, const fs::path& out) {
  std::error_code ec;
  if (!fs::exists(out)) {
    fs::rename(tmp.path, out, ec);
    if (ec) throw Error(o.output + ": cannot rename the finished dataset into place");
    tmp.keep = true;
    return {};
  }
  if (renameat2(AT_FDCWD, tmp.path.c_str(), AT_FDCWD, out.c_str(), RENAME_EXCHANGE) != 0) {
    throw Error(o.output + ": cannot swap the finished dataset into place (" +
                std::strerror(errno) + ")");
  }
  tmp.keep = true;  // tmp.path now holds the previous dataset
  if (removeUnlessRead(tmp.path.string())) return {};
  const fs::path kept = retiredPath(out);
  fs::rename(tmp.path, kept, ec);
  return o.output + ": the previous dataset is still being read (by a render); it is kept as " +
         (ec ? tmp.path : kept).string() + " until a later conversion into " + o.output +
         " finds it free";
}

}  // namespace

OutputLock::OutputLock(const std::string& output) {
  const fs::path out = fs::absolute(output).lexically_normal();
  const fs::path path = out.parent_path() / ("." + out.filename().string() + ".lock");
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw Error(output + ": cannot create the lock file " + path.string() + " (" +
                std::strerror(errno) + ")");
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {0};
    const ssize_t n = ::pread(fd_, pid, sizeof(pid) - 1, 0);
    ::close(fd_);
    fd_ = -1;
    std::string who = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : "";
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    throw UsageError(output + ": another amrcast-convert" +
                     (who.empty() ? "" : " (pid " + who + ")") +
                     " is writing this dataset; wait for it to finish or choose another -o");
  }
  const std::string mine = std::to_string(getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, mine.data(), mine.size(), 0) < 0) {
    // The pid is only for the message; the lock holds without it.
  }
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

namespace {

void makeTempDir(const ConvertOptions& o, const fs::path& out, TempDir* tmp) {
  removeRetired(out);
  tmp->path = out.parent_path() / (out.filename().string() + ".tmp-" + std::to_string(getpid()));
  std::error_code ec;
  fs::remove_all(tmp->path, ec);
  if (!fs::create_directory(tmp->path, ec)) {
    throw Error(o.output + ": cannot create a temporary folder beside it (" + ec.message() + ")");
  }
}

}  // namespace

namespace {

// The manifest (with the storage table and the timings up to now) into the temporary folder,
// the folder swapped in, and what the user should know about the file.
ConvertResult commitDataset(const ConvertOptions& o, const Plan& plan, const FlashInfo& info,
                            InputChecksum& checksum, std::vector<dataset::ManifestVariable> entries,
                            Clock::time_point t0, dataset::ConversionTimings* timings, TempDir& tmp,
                            const fs::path& out) {
  dataset::Manifest m = makeManifest(o, plan, info, checksum, std::move(entries), tmp.path);
  m.storage = storageTable(plan, m.variables, fileSize(tmp.path / dataset::kLevelsVdbFile));
  timings->total = seconds(t0);
  m.timings = *timings;
  m.peakRssBytes = peakRss();
  dataset::writeManifest(tmp.path.string(), m);
  checkInterrupted();
  const std::string kept = commitFolder(o, tmp, out);
  ConvertResult result{(out / dataset::kManifestFile).string(), dataset::toJson(m), {}};
  if (!kept.empty()) result.notes.push_back(kept);
  if (!info.faceVariables.empty() || !info.particles.empty()) {
    std::string what;
    auto list = [](const std::vector<std::string>& v) {
      std::string s;
      for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
      return s;
    };
    if (!info.faceVariables.empty())
      what = "face-centred variables (" + list(info.faceVariables) + ")";
    if (!info.particles.empty())
      what +=
          (what.empty() ? "" : " and ") + std::string("particles (") + list(info.particles) + ")";
    result.notes.push_back(o.input + " also holds " + what +
                           ": skipped; only cell-centred variables are converted");
  }
  return result;
}

// convertDataset() under mpirun (docs/conversion.md, "Several processes"): every rank plans
// alike and streams its share of the vertex pass into the spill files of rank 0's temporary
// folder; rank 0 then writes the caches, levels.vdb and the manifest and swaps the folder in.
ConvertResult convertCollective(ConvertOptions o) {
  const auto t0 = Clock::now();
  render::Communicator& comm = *o.comm;
  const bool root = comm.rank() == 0;
  o.progress = o.progress && root;
  Progress progress(o.progress);
  dataset::ConversionTimings timings;
  std::unique_ptr<FlashFile> file;
  Plan plan;
  std::unique_ptr<OutputLock> lock;  // before tmp: released after the temporary is gone
  TempDir tmp;
  std::unique_ptr<InputChecksum> checksum;  // rank 0's
  fs::path out;
  std::string error;
  try {
    if (o.output.empty()) throw UsageError("-o: an output folder is required");
    if (o.uniform)
      throw UsageError("--uniform: not under mpirun (the uniform mesh is built in one process)");
    out = fs::absolute(o.output).lexically_normal();
    checkOutput(o, out, fs::absolute(o.input).lexically_normal());
    if (root) {
      lock = std::make_unique<OutputLock>(o.output);
      checkOutput(o, out, fs::absolute(o.input).lexically_normal());  // again, under the lock
    }
    file = std::make_unique<FlashFile>(o.input);
    plan = makePlan(o, *file);
    if (root) {
      makeTempDir(o, out, &tmp);
      checksum = std::make_unique<InputChecksum>(o.input);
    }
  } catch (const std::exception& e) {
    error = e.what();
  }
  render::agree(comm, error);  // every rank fails alike; rank 0 says why
  constexpr int kTagFolder = 7302;
  if (root) {
    const std::string p = tmp.path.string();
    for (int r = 1; r < comm.size(); ++r)
      comm.send(r, kTagFolder, render::Bytes(p.begin(), p.end()));
    comm.flush();
  } else {
    render::Bytes b;
    comm.recv(0, kTagFolder, &b);
    tmp.path = std::string(b.begin(), b.end());
    tmp.keep = true;  // rank 0's to remove
  }
  timings.open = seconds(t0);
  std::vector<dataset::ManifestVariable> entries;
  for (const std::string& name : plan.vars)
    entries.push_back(streamVariable(o, plan, *file, name, tmp.path, progress, &timings));
  ConvertResult result;
  if (root) {
    const auto tv = Clock::now();
    finishStreamed(o, plan, tmp.path, progress);
    timings.vdb = seconds(tv);
    result =
        commitDataset(o, plan, file->info(), *checksum, std::move(entries), t0, &timings, tmp, out);
  }
  comm.allreduceMax(0);  // no rank ends before the dataset is in place
  return result;
}

}  // namespace

ConvertResult convertDataset(const ConvertOptions& o) {
  // --threads bounds every parallel part (the vertex pass, levels.vdb's leaves, ranges).
  const auto limit = limitThreads(o.threads);
  if (o.comm) return convertCollective(o);
  const auto t0 = Clock::now();
  if (o.output.empty()) throw UsageError("-o: an output folder is required");
  const fs::path out = fs::absolute(o.output).lexically_normal();
  checkOutput(o, out, fs::absolute(o.input).lexically_normal());
  // Again under the lock: another conversion into this folder may have finished in between.
  const OutputLock lock(o.output);
  checkOutput(o, out, fs::absolute(o.input).lexically_normal());

  Progress progress(o.progress);
  dataset::ConversionTimings timings;
  const FlashFile file(o.input);
  const Plan plan = makePlan(o, file);
  TempDir tmp;
  makeTempDir(o, out, &tmp);
  InputChecksum checksum(o.input);
  timings.open = seconds(t0);

  std::vector<dataset::ManifestVariable> entries;
  std::vector<VertexField> fields;
  for (const std::string& name : plan.vars) {
    if (plan.window > 0) {
      entries.push_back(streamVariable(o, plan, file, name, tmp.path, progress, &timings));
      continue;
    }
    VariablePass v = convertVariable(o, plan, file, name, tmp.path, progress, &timings);
    entries.push_back(std::move(v.entry));
    fields.push_back(std::move(v.field));
  }

  const auto tv = Clock::now();
  if (plan.window > 0) {
    finishStreamed(o, plan, tmp.path, progress);
  } else if (o.levelsVdb) {
    progress.begin(dataset::kLevelsVdbFile, 1);
    std::vector<dataset::VertexBricks> bricks;
    for (std::size_t i = 0; i < plan.vars.size(); ++i)
      bricks.push_back({plan.vars[i], fields[i].verts, fields[i].data.data(), {}});
    dataset::writeLevelsVdbOnDemand((tmp.path / dataset::kLevelsVdbFile).string(), plan.h, bricks);
    progress.end();
  }
  timings.vdb = seconds(tv);

  return commitDataset(o, plan, file.info(), checksum, std::move(entries), t0, &timings, tmp, out);
}

}  // namespace amrcast::convert

namespace amrcast::convert {
namespace {

bool sameQuantizer(const Quantizer& a, const Quantizer& b) {
  return a.mapping == b.mapping && a.min == b.min && a.max == b.max &&
         (a.mapping == Mapping::kLinear || a.floor == b.floor);
}

// The plan of a converted dataset, rebuilt from its manifest and a .q8 block table (the blocks
// in the conversion's order).
Plan planOf(const dataset::Manifest& m, const dataset::Q8File& cache) {
  Plan p;
  Hierarchy& h = p.h;
  h.dims = m.dims;
  h.domain = m.domain;
  h.rootBlocks = m.rootBlocks;
  h.blockCells = m.blockSize;
  for (const Q8Block& e : cache.blocks()) {
    Block b;
    b.level = e.level;
    b.coord = e.coord;
    b.leaf = e.leaf;
    h.blocks.push_back(b);
  }
  if (!h.link().empty()) throw FormatError(m.folder + ": duplicate blocks in the .q8 table");
  p.blocks = h.blocks.size();
  p.cells = static_cast<std::uint64_t>(h.cellsPerBlock());
  p.verts = cache.header().brickVerts;
  p.vertsPerBlock = static_cast<std::uint64_t>(p.verts.i * p.verts.j * p.verts.k);
  p.lattice = uniformLattice(h);
  return p;
}

// One variable's vertex field as levels.vdb holds it (exactly the floats the conversion wrote).
VertexField vertexFieldOf(const fs::path& dir, const Plan& p, const dataset::ManifestVariable& e,
                          int levels) {
  std::vector<std::string> grids;
  for (int l = 0; l < levels; ++l) grids.push_back(dataset::levelGridName(e.name, l));
  const auto vdb = dataset::openFloatGrids((dir / dataset::kLevelsVdbFile).string(), grids);
  VertexField f;
  f.verts = p.verts;
  f.data.resize(p.blocks * p.vertsPerBlock);
  for (std::size_t b = 0; b < p.blocks; ++b) {
    const Block& blk = p.h.blocks[b];
    const Index3 origin{blk.coord.i * p.h.blockCells.i, blk.coord.j * p.h.blockCells.j,
                        p.h.dims == 3 ? blk.coord.k * p.h.blockCells.k : 0};
    vdb->floatBox(dataset::levelGridName(e.name, blk.level), origin, f.verts,
                  f.data.data() + b * p.vertsPerBlock);
  }
  f.min = static_cast<float>(e.vertexMin);
  f.max = static_cast<float>(e.vertexMax);
  return f;
}

}  // namespace

int requantizeDataset(const std::string& folder,
                      const std::map<std::string, Quantizer>& quantizers) {
  const fs::path dir = fs::absolute(folder).lexically_normal();
  dataset::Manifest m = dataset::readManifest(dir.string());
  std::vector<dataset::ManifestVariable*> todo;
  for (dataset::ManifestVariable& e : m.variables) {
    const auto it = quantizers.find(e.name);
    if (it == quantizers.end()) continue;
    const dataset::Q8File cache((dir / e.q8File).string(), dataset::Q8File::Verify::kStructure);
    if (!sameQuantizer(cache.header().quantizer, it->second)) todo.push_back(&e);
  }
  if (todo.empty()) return 0;
  TempDir tmp;
  tmp.path =
      dir.parent_path() / (dir.filename().string() + ".requantize-" + std::to_string(getpid()));
  std::error_code ec;
  fs::remove_all(tmp.path, ec);
  if (!fs::create_directory(tmp.path, ec))
    throw Error(folder + ": cannot create a folder beside it (" + ec.message() + ")");
  for (const auto& entry : fs::directory_iterator(dir)) {
    const fs::path to = tmp.path / entry.path().filename();
    fs::create_hard_link(entry.path(), to, ec);
    if (ec) fs::copy_file(entry.path(), to);  // another file system: copy
  }
  ConvertOptions o;  // what writeUniform reads: no float mesh (uniform-<var>.vdb is unchanged)
  Progress progress(false);
  for (dataset::ManifestVariable* e : todo) {
    const dataset::Q8File cache((dir / e->q8File).string(), dataset::Q8File::Verify::kStructure);
    const Plan p = planOf(m, cache);
    VariablePass v;
    v.entry = *e;
    v.h = p.h;
    v.field = vertexFieldOf(dir, p, *e, m.levels);
    Q8Header head = cache.header();
    head.quantizer = quantizers.at(e->name);
    writeCache(p, head, tmp.path, bricksOf(p, v.field), v.field.min, v.field.max,
               !e->f32File.empty(), &v.entry);
    if (!e->uniformQ8File.empty()) writeUniform(o, p, head, tmp.path, progress, &v);
    checkInterrupted();
    *e = v.entry;
  }
  dataset::writeManifest(tmp.path.string(), m);
  // One atomic swap: the folder holds the old dataset or the new one, never neither.
  if (renameat2(AT_FDCWD, tmp.path.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) != 0)
    throw Error(folder + ": cannot swap in the requantized dataset (" + std::strerror(errno) + ")");
  return static_cast<int>(todo.size());
}

}  // namespace amrcast::convert
