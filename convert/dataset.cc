// The conversion pipeline; see dataset.h.
#include "convert/dataset.h"

#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/progress.h"
#include "convert/flash_file.h"
#include "convert/levels_vdb.h"
#include "convert/uniform_mesh.h"

namespace amrcast::convert {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::uint32_t fileCrc(const std::string& path, std::uint64_t* size) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> buf(1 << 20);
  uLong c = crc32(0L, Z_NULL, 0);
  *size = 0;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize got = in.gcount();
    if (got <= 0) break;
    c = crc32(c, reinterpret_cast<const Bytef*>(buf.data()), static_cast<uInt>(got));
    *size += static_cast<std::uint64_t>(got);
  }
  return static_cast<std::uint32_t>(c);
}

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
std::uint64_t handleNonFinite(const std::string& input, const std::string& name,
                              std::vector<float>& data, std::int64_t cells,
                              NonFinitePolicy policy) {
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
  if (policy == NonFinitePolicy::kError) {
    throw ValidationError(input + ": block " + std::to_string(first / cells + 1) + ": variable '" +
                          name + "' has " + std::to_string(bad) +
                          " NaN/Inf value(s) in all (use --nonfinite=zero|clamp to repair)");
  }
  if (!(lo <= hi)) lo = hi = 0;  // nothing finite at all
  for (float& v : data) {
    if (std::isfinite(v)) continue;
    if (policy == NonFinitePolicy::kZero || std::isnan(v)) {
      v = policy == NonFinitePolicy::kZero ? 0.0f : lo;
    } else {
      v = v > 0 ? hi : lo;
    }
  }
  return bad;
}

}  // namespace

ConvertResult convertDataset(const ConvertOptions& o) {
  const auto t0 = Clock::now();
  json timings;
  if (o.output.empty()) throw UsageError("-o: an output folder is required");
  const fs::path out = fs::absolute(o.output).lexically_normal();
  const fs::path in = fs::absolute(o.input).lexically_normal();
  if (out == in || in.string().rfind(out.string() + "/", 0) == 0) {
    throw UsageError(o.output + ": the output would overwrite the input " + o.input);
  }
  if (fs::exists(out) && !o.force)
    throw UsageError(o.output + ": exists (use --force to replace it)");
  if (fs::exists(out) && !fs::is_directory(out)) {
    throw UsageError(o.output + ": exists and is not a dataset folder; remove it first");
  }
  if (fs::exists(out) && !fs::exists(out / "manifest.json") && !fs::is_empty(out)) {
    throw UsageError(o.output + ": is a non-empty folder without manifest.json; not replacing it");
  }
  if (!fs::is_directory(out.parent_path())) {
    throw UsageError(o.output + ": the parent folder " + out.parent_path().string() +
                     " does not exist");
  }

  Progress progress(o.progress);
  auto tr = Clock::now();
  FlashFile file(o.input);
  const FlashInfo& info = file.info();
  if (info.dims != 3) {
    throw UnsupportedError(o.input + ": needs a 3D dataset (this file is " +
                           std::to_string(info.dims) + "D)");
  }
  std::vector<std::string> vars = o.variables.empty() ? info.variables : o.variables;
  for (const std::string& v : vars) {
    if (!file.hasVariable(v)) {
      std::string known;
      for (const std::string& k : info.variables) known += (known.empty() ? "" : ", ") + k;
      throw UsageError("--vars: no variable '" + v + "' in " + o.input + " (it has: " + known +
                       ")");
    }
  }
  std::vector<std::string> uniformVars;
  if (o.uniform) {
    uniformVars = o.uniformVariables.empty() ? vars : o.uniformVariables;
    for (const std::string& v : uniformVars) {
      if (std::find(vars.begin(), vars.end(), v) == vars.end()) {
        throw UsageError("--uniform-vars: '" + v + "' is not among the converted variables");
      }
    }
  }

  BuildResult built = buildHierarchy(file.blockTable());
  Hierarchy h = std::move(built.hierarchy);
  std::vector<Violation> problems = std::move(built.violations);
  if (built.usable) {
    ValidateOptions vo;
    vo.allowUnbalanced = o.allowUnbalanced;
    for (Violation& v : validateStructure(h, vo)) problems.push_back(std::move(v));
  }
  if (!problems.empty()) {
    throw ValidationError(o.input + ": " + problems[0].toString() +
                          (problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) +
                                                     " more; amrcast-info --check lists them)"
                                               : ""));
  }

  // Memory: refuse before allocating.
  const std::uint64_t maxMemory = o.maxMemory ? o.maxMemory : physicalMemory() / 2;
  const std::uint64_t nb = h.blocks.size();
  const std::uint64_t cells = static_cast<std::uint64_t>(h.cellsPerBlock());
  const Index3 verts{h.blockCells.i + 1, h.blockCells.j + 1, h.blockCells.k + 1};
  const std::uint64_t vertsPerBlock = static_cast<std::uint64_t>(verts.i * verts.j * verts.k);
  const std::uint64_t adaptiveBytes = nb * (cells * 4 * 2 + vertsPerBlock * (4 * vars.size() + 1));
  if (maxMemory && adaptiveBytes > maxMemory) {
    throw UsageError("--max-memory: converting needs about " +
                     formatBytes(static_cast<double>(adaptiveBytes)) + ", more than the limit of " +
                     formatBytes(static_cast<double>(maxMemory)));
  }
  const Index3 lattice = uniformLattice(h);
  if (o.uniform) {
    const std::uint64_t need =
        adaptiveBytes + uniformBytes(h, o.uniformVdb) * (o.uniformVdb ? 2 : 1);
    if (maxMemory && need > maxMemory) {
      throw UsageError("--max-memory: the uniform mesh of " + std::to_string(lattice.i) + "x" +
                       std::to_string(lattice.j) + "x" + std::to_string(lattice.k) +
                       " vertices needs about " + formatBytes(static_cast<double>(need)) +
                       ", more than the limit of " + formatBytes(static_cast<double>(maxMemory)) +
                       " (raise --max-memory or drop --uniform)");
    }
  }

  TempDir tmp;
  tmp.path = out.parent_path() / (out.filename().string() + ".tmp-" + std::to_string(getpid()));
  std::error_code ec;
  fs::remove_all(tmp.path, ec);
  if (!fs::create_directory(tmp.path, ec)) {
    throw Error(o.output + ": cannot create a temporary folder beside it (" + ec.message() + ")");
  }
  timings["open_s"] = seconds(tr);

  json jvars = json::array();
  std::vector<VertexField> fields;
  fields.reserve(vars.size());
  double readS = 0, vertexS = 0, q8S = 0, uniformS = 0;
  std::uint64_t q8Bytes = 0, uniformQ8Bytes = 0, uniformVdbBytes = 0;
  for (std::size_t vi = 0; vi < vars.size(); ++vi) {
    const std::string& name = vars[vi];
    progress.begin("reading " + name, 1);
    auto t = Clock::now();
    Hierarchy one = h;
    one.variables = {{name, file.readVariable(name)}};
    const std::uint64_t repaired =
        handleNonFinite(o.input, name, one.variables[0].data, h.cellsPerBlock(), o.nonFinite);
    // Parents: the average of their children, finest first; how far the file's values were.
    const std::vector<float> fromFile = one.variables[0].data;
    restrictToParents(one);
    double parentDiff = 0;
    for (std::size_t b = 0; b < nb; ++b) {
      if (h.blocks[b].leaf) continue;
      for (std::uint64_t c = 0; c < cells; ++c) {
        parentDiff = std::max(parentDiff, std::fabs(static_cast<double>(fromFile[b * cells + c]) -
                                                    one.variables[0].data[b * cells + c]));
      }
    }
    float cmin = std::numeric_limits<float>::infinity(), cmax = -cmin;
    for (std::size_t b = 0; b < nb; ++b) {
      if (!h.blocks[b].leaf) continue;
      for (std::uint64_t c = 0; c < cells; ++c) {
        cmin = std::min(cmin, one.variables[0].data[b * cells + c]);
        cmax = std::max(cmax, one.variables[0].data[b * cells + c]);
      }
    }
    readS += seconds(t);

    progress.begin("vertices " + name, 1);
    t = Clock::now();
    VertexOptions vo;
    vo.mode = o.vertexMode;
    vo.threads = o.threads;
    fields.push_back(computeVertexField(one, one.variables[0], vo));
    const VertexField& vf = fields.back();
    vertexS += seconds(t);
    checkInterrupted();

    // 8-bit cache over the vertex range (trilinear values never leave it).
    t = Clock::now();
    double floor = o.logFloor;
    if (o.quantize == Mapping::kLog && floor <= 0) {
      floor = std::numeric_limits<double>::infinity();
      for (float x : vf.data) {
        if (x > 0) floor = std::min(floor, static_cast<double>(x));
      }
      if (!std::isfinite(floor)) floor = 0;
    }
    const Quantizer q = Quantizer::make(o.quantize, vf.min, vf.max, floor);
    std::vector<std::uint8_t> bytes(vf.data.size());
    for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = q.quantize(vf.data[i]);
    Q8Header head;
    head.variable = name;
    head.domain = h.domain;
    head.blockCells = h.blockCells;
    head.rootBlocks = h.rootBlocks;
    head.levelCount = static_cast<std::uint32_t>(h.levelCount());
    head.brickVerts = verts;
    head.quantizer = q;
    head.nonFinite = o.nonFinite;
    head.nonFiniteCount = repaired;
    std::vector<Q8Block> table(nb);
    std::vector<const std::uint8_t*> bricks(nb);
    for (std::size_t b = 0; b < nb; ++b) {
      table[b].level = h.blocks[b].level;
      table[b].leaf = h.blocks[b].leaf;
      table[b].coord = h.blocks[b].coord;
      bricks[b] = bytes.data() + b * vertsPerBlock;
    }
    const std::string q8Name = name + ".q8";
    writeQ8((tmp.path / q8Name).string(), head, table, bricks);
    const std::uint64_t thisQ8 = fileSize(tmp.path / q8Name);
    q8Bytes += thisQ8;
    q8S += seconds(t);

    json jv = {{"name", name},
               {"cell_min", cmin},
               {"cell_max", cmax},
               {"vertex_min", vf.min},
               {"vertex_max", vf.max},
               {"nonfinite_repaired", repaired},
               {"parent_max_difference", parentDiff},
               {"quantization",
                {{"mapping", toString(q.mapping)},
                 {"min", q.min},
                 {"max", q.max},
                 {"floor", q.floor},
                 {"step", q.step()}}},
               {"files", {{"q8", q8Name}, {"q8_bytes", thisQ8}}}};

    if (std::find(uniformVars.begin(), uniformVars.end(), name) != uniformVars.end()) {
      t = Clock::now();
      const std::uint64_t points = static_cast<std::uint64_t>(lattice.i) * lattice.j * lattice.k;
      std::vector<std::uint8_t> dense(points);
      std::vector<float> denseFloat(o.uniformVdb ? points : 0);
      progress.begin("uniform " + name, 1);
      resampleUniform(
          one, vf,
          [&](std::uint64_t first, const float* values, std::size_t count) {
            std::uint8_t* d = dense.data() + first;
            for (std::size_t i = 0; i < count; ++i) d[i] = q.quantize(values[i]);
            if (o.uniformVdb) std::copy_n(values, count, denseFloat.data() + first);
          },
          nullptr);
      checkInterrupted();
      Q8Header uh = head;
      uh.dense = true;
      uh.brickVerts = lattice;
      Q8Block ub;
      ub.level = h.levelCount() - 1;
      const std::string un = "uniform-" + name + ".q8";
      writeQ8((tmp.path / un).string(), uh, {ub}, {dense.data()});
      uniformQ8Bytes += fileSize(tmp.path / un);
      jv["files"]["uniform_q8"] = un;
      jv["files"]["uniform_q8_bytes"] = fileSize(tmp.path / un);
      if (o.uniformVdb) {
        const std::string uv = "uniform-" + name + ".vdb";
        writeDenseVdb((tmp.path / uv).string(), name, denseFloat.data(), lattice,
                      h.cellSize(h.levelCount() - 1), h.domain.lo);
        uniformVdbBytes += fileSize(tmp.path / uv);
        jv["files"]["uniform_vdb"] = uv;
        jv["files"]["uniform_vdb_bytes"] = fileSize(tmp.path / uv);
      }
      uniformS += seconds(t);
    }
    jvars.push_back(jv);
    progress.end();
  }

  auto tv = Clock::now();
  progress.begin("levels.vdb", 1);
  std::vector<std::pair<std::string, const VertexField*>> named;
  for (std::size_t i = 0; i < vars.size(); ++i) named.emplace_back(vars[i], &fields[i]);
  writeLevelsVdb((tmp.path / "levels.vdb").string(), h, named);
  progress.end();
  const double vdbS = seconds(tv);
  const std::uint64_t vdbBytes = fileSize(tmp.path / "levels.vdb");

  // Storage table (DESIGN §4): per variable, measured beside the paper's formulas.
  const int L = h.levelCount();
  std::uint64_t leaves = 0;
  for (const Block& b : h.blocks) leaves += b.leaf ? 1 : 0;
  const double nv = static_cast<double>(vars.size());
  const double uniformCells =
      static_cast<double>(lattice.i - 1) * (lattice.j - 1) * (lattice.k - 1);
  const double uniformVerts = static_cast<double>(lattice.i) * lattice.j * lattice.k;
  const double cellFloat = static_cast<double>(nb * cells * 4);
  const double vertexFloat = static_cast<double>(nb * vertsPerBlock * 4);
  const double q8Formula = static_cast<double>(nb * vertsPerBlock);
  const double q8Measured = static_cast<double>(q8Bytes) / nv;
  json storage = {
      {"per_variable", true},
      {"blocks", nb},
      {"leaves", leaves},
      {"levels", L},
      {"block_cells", cells},
      {"block_vertices", vertsPerBlock},
      {"cell_float_bytes", cellFloat},
      {"leaf_cell_float_bytes", static_cast<double>(leaves * cells * 4)},
      {"vertex_float_bytes", vertexFloat},
      {"vertex_u8_bytes", q8Formula},
      {"q8_bytes", q8Measured},
      {"vdb_bytes", static_cast<double>(vdbBytes) / nv},
      {"uniform_cells", uniformCells},
      {"uniform_vertices", uniformVerts},
      {"uniform_float_bytes", uniformVerts * 4},
      {"uniform_u8_bytes", uniformVerts},
      {"uniform_cell_float_bytes", uniformCells * 4},
      {"ratio_uniform_u8_to_q8", uniformVerts / q8Measured},
      {"ratio_uniform_float_to_vertex_float", uniformVerts * 4 / vertexFloat},
      {"ratio_uniform_cells_to_amr_cells", uniformCells / static_cast<double>(nb * cells)},
      {"ratio_uniform_float_to_vdb", uniformVerts * 4 / (static_cast<double>(vdbBytes) / nv)},
  };
  if (uniformQ8Bytes) {
    storage["uniform_q8_bytes"] =
        static_cast<double>(uniformQ8Bytes) / static_cast<double>(uniformVars.size());
  }
  if (uniformVdbBytes) {
    storage["uniform_vdb_bytes"] =
        static_cast<double>(uniformVdbBytes) / static_cast<double>(uniformVars.size());
  }

  std::uint64_t inSize = 0;
  const std::uint32_t inCrc = fileCrc(o.input, &inSize);
  char stamp[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  json levels = json::array();
  for (int l = 0; l < L; ++l) {
    std::int64_t b = 0, lf = 0;
    for (const Block& blk : h.blocks) {
      if (blk.level == l) {
        ++b;
        lf += blk.leaf ? 1 : 0;
      }
    }
    const Vec3 dx = h.cellSize(l);
    levels.push_back(
        {{"level", l}, {"blocks", b}, {"leaves", lf}, {"cell_size", {dx.x, dx.y, dx.z}}});
  }
  json outputs = json::array();
  for (const auto& entry : fs::directory_iterator(tmp.path)) {
    outputs.push_back(
        {{"file", entry.path().filename().string()}, {"bytes", fileSize(entry.path())}});
  }
  timings["read_s"] = readS;
  timings["vertex_s"] = vertexS;
  timings["q8_s"] = q8S;
  timings["uniform_s"] = uniformS;
  timings["vdb_s"] = vdbS;
  timings["total_s"] = seconds(t0);
  json m = {
      {"format", "amrcast-dataset"},
      {"version", 1},
      {"created", stamp},
      {"command", o.commandLine},
      {"input",
       {{"path", fs::absolute(o.input).string()},
        {"bytes", inSize},
        {"crc32", inCrc},
        {"format_version", info.formatVersion},
        {"flash_version", info.flashVersion},
        {"file_type", info.fileType()},
        {"precision", toString(info.precision)},
        {"time", info.time},
        {"nstep", info.nstep}}},
      {"options",
       {{"variables", vars},
        {"vertex_mode", o.vertexMode == VertexMode::kConforming ? "conforming" : "average"},
        {"quantize", toString(o.quantize)},
        {"log_floor", o.logFloor},
        {"uniform", o.uniform},
        {"uniform_variables", uniformVars},
        {"uniform_vdb", o.uniformVdb},
        {"nonfinite", toString(o.nonFinite)},
        {"allow_unbalanced", o.allowUnbalanced},
        {"max_memory", maxMemory},
        {"threads", o.threads}}},
      {"domain",
       {{"lo", {h.domain.lo.x, h.domain.lo.y, h.domain.lo.z}},
        {"hi", {h.domain.hi.x, h.domain.hi.y, h.domain.hi.z}}}},
      {"root_blocks", {h.rootBlocks.i, h.rootBlocks.j, h.rootBlocks.k}},
      {"block_size", {h.blockCells.i, h.blockCells.j, h.blockCells.k}},
      {"levels", L},
      {"blocks", nb},
      {"leaves", leaves},
      {"per_level", levels},
      {"uniform_lattice", {lattice.i, lattice.j, lattice.k}},
      {"variables", jvars},
      {"outputs", outputs},
      {"storage", storage},
      {"timings", timings},
      {"peak_rss_bytes", peakRss()},
  };
  const std::string text = m.dump(2) + "\n";
  {
    std::ofstream mf(tmp.path / "manifest.json");
    mf << text;
    mf.close();
    if (!mf) throw Error(o.output + ": cannot write manifest.json (disk full?)");
  }
  checkInterrupted();

  // Swap into place: the old dataset (with --force) is removed only once the new one is there.
  fs::path old;
  if (fs::exists(out)) {
    old = out.parent_path() / (out.filename().string() + ".old-" + std::to_string(getpid()));
    fs::rename(out, old, ec);
    if (ec)
      throw Error(o.output + ": cannot move the previous dataset aside (" + ec.message() + ")");
  }
  fs::rename(tmp.path, out, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, out, ec);
    throw Error(o.output + ": cannot rename the finished dataset into place");
  }
  tmp.keep = true;
  if (!old.empty()) fs::remove_all(old, ec);
  return {(out / "manifest.json").string(), text};
}

}  // namespace amrcast::convert
