// manifest.json: the one place its keys are spelled, for writing and reading; see manifest.h.
#include "dataset/manifest.h"

#include <cmath>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/json_fields.h"
#include "dataset/names.h"

namespace amrcast::dataset {
namespace {

using nlohmann::json;
constexpr std::int64_t kBig = std::int64_t(1) << 50;

json triple(Index3 v) {
  return {v.i, v.j, v.k};
}
json triple(Vec3 v) {
  return {v.x, v.y, v.z};
}

json inputJson(const ManifestInput& in) {
  return {{"path", in.path},
          {"bytes", in.bytes},
          {"crc32", in.crc32},
          {"format_version", in.formatVersion},
          {"flash_version", in.flashVersion},
          {"file_type", in.fileType},
          {"precision", in.precision},
          {"time", in.time},
          {"nstep", in.nstep}};
}

json optionsJson(const Manifest& m) {
  const ManifestOptions& o = m.options;
  return {{"variables", o.variables},    {"vertex_mode", m.vertexMode},
          {"quantize", o.quantize},      {"log_floor", o.logFloor},
          {"uniform", o.uniform},        {"uniform_variables", o.uniformVariables},
          {"uniform_vdb", o.uniformVdb}, {"nonfinite", o.nonFinite},
          {"compress", o.compress},      {"allow_unbalanced", o.allowUnbalanced},
          {"float_cache", o.floatCache}, {"max_memory", o.maxMemory},
          {"threads", o.threads}};
}

json variableJson(const ManifestVariable& v) {
  json files = {{"q8", v.q8File}, {"q8_bytes", v.q8Bytes}};
  if (!v.f32File.empty()) {
    files["f32"] = v.f32File;
    files["f32_bytes"] = v.f32Bytes;
  }
  if (!v.uniformQ8File.empty()) {
    files["uniform_q8"] = v.uniformQ8File;
    files["uniform_q8_bytes"] = v.uniformQ8Bytes;
  }
  if (!v.uniformVdbFile.empty()) {
    files["uniform_vdb"] = v.uniformVdbFile;
    files["uniform_vdb_bytes"] = v.uniformVdbBytes;
  }
  return {{"name", v.name},
          {"cell_min", v.cellMin},
          {"cell_max", v.cellMax},
          {"vertex_min", v.vertexMin},
          {"vertex_max", v.vertexMax},
          {"nonfinite_repaired", v.nonFiniteRepaired},
          {"parent_max_difference", v.parentMaxDifference},
          {"quantization",
           {{"mapping", v.mapping},
            {"min", v.quantMin},
            {"max", v.quantMax},
            {"floor", v.quantFloor},
            {"step", v.quantStep}}},
          {"files", files},
          {"derived", v.derived}};
}

json storageJson(const StorageTable& s) {
  json j = {
      {"per_variable", true},
      {"blocks", s.blocks},
      {"leaves", s.leaves},
      {"levels", s.levels},
      {"block_cells", s.blockCells},
      {"block_vertices", s.blockVertices},
      {"cell_float_bytes", s.cellFloatBytes},
      {"leaf_cell_float_bytes", s.leafCellFloatBytes},
      {"vertex_float_bytes", s.vertexFloatBytes},
      {"vertex_u8_bytes", s.vertexU8Bytes},
      {"q8_bytes", s.q8Bytes},
      {"vdb_bytes", s.vdbBytes},
      {"uniform_cells", s.uniformCells},
      {"uniform_vertices", s.uniformVertices},
      {"uniform_float_bytes", s.uniformFloatBytes},
      {"uniform_u8_bytes", s.uniformU8Bytes},
      {"uniform_cell_float_bytes", s.uniformCellFloatBytes},
      {"ratio_uniform_u8_to_q8", s.ratioUniformU8ToQ8},
      {"ratio_uniform_float_to_vertex_float", s.ratioUniformFloatToVertexFloat},
      {"ratio_uniform_cells_to_amr_cells", s.ratioUniformCellsToAmrCells},
      {"ratio_uniform_float_to_vdb", s.ratioUniformFloatToVdb},
  };
  if (s.uniformQ8Bytes) j["uniform_q8_bytes"] = *s.uniformQ8Bytes;
  if (s.f32Bytes) j["f32_bytes"] = *s.f32Bytes;
  if (s.uniformVdbBytes) j["uniform_vdb_bytes"] = *s.uniformVdbBytes;
  return j;
}

json timingsJson(const ConversionTimings& t) {
  return {{"open_s", t.open},       {"read_s", t.read}, {"vertex_s", t.vertex}, {"q8_s", t.q8},
          {"uniform_s", t.uniform}, {"vdb_s", t.vdb},   {"total_s", t.total}};
}

// A plain file name inside the folder: no path separators, no "..".
std::string fileName(const JsonFields& f, const json& j, const char* key, const std::string& path) {
  std::string s = f.text(j, key, path);
  if (s.empty() || s.find('/') != std::string::npos || s == "." || s == "..")
    throw f.bad(JsonFields::join(path, key), "not a file name inside the dataset");
  return s;
}

ManifestVariable parseVariable(const JsonFields& f, const json& v, const std::string& p) {
  ManifestVariable mv;
  mv.name = f.text(v, "name", p);
  if (f.has(v, "derived")) mv.derived = f.text(v, "derived", p);
  mv.vertexMin = f.number(v, "vertex_min", p);
  mv.vertexMax = f.number(v, "vertex_max", p);
  if (mv.vertexMin > mv.vertexMax) throw f.bad(p, "variable '" + mv.name + "' has min > max");
  if (f.has(v, "cell_min")) mv.cellMin = f.number(v, "cell_min", p);
  if (f.has(v, "cell_max")) mv.cellMax = f.number(v, "cell_max", p);
  if (f.has(v, "nonfinite_repaired")) mv.nonFiniteRepaired = f.count(v, "nonfinite_repaired", p);
  if (f.has(v, "parent_max_difference"))
    mv.parentMaxDifference = f.number(v, "parent_max_difference", p);
  const std::string qp = JsonFields::join(p, "quantization");
  const json& q = f.object(v, "quantization", p);
  mv.mapping = f.text(q, "mapping", qp);
  if (mv.mapping != "linear" && mv.mapping != "log")
    throw f.bad(JsonFields::join(qp, "mapping"), "not linear or log");
  if (f.has(q, "min")) mv.quantMin = f.number(q, "min", qp);
  if (f.has(q, "max")) mv.quantMax = f.number(q, "max", qp);
  if (f.has(q, "floor")) mv.quantFloor = f.number(q, "floor", qp);
  if (f.has(q, "step")) mv.quantStep = f.number(q, "step", qp);
  const std::string fp = JsonFields::join(p, "files");
  const json& files = f.object(v, "files", p);
  mv.q8File = fileName(f, files, "q8", fp);
  mv.q8Bytes = f.count(files, "q8_bytes", fp);
  if (f.has(files, "f32")) {
    mv.f32File = fileName(f, files, "f32", fp);
    mv.f32Bytes = f.count(files, "f32_bytes", fp);
  }
  if (f.has(files, "uniform_q8")) {
    mv.uniformQ8File = fileName(f, files, "uniform_q8", fp);
    mv.uniformQ8Bytes = f.count(files, "uniform_q8_bytes", fp);
  }
  if (f.has(files, "uniform_vdb")) {
    mv.uniformVdbFile = fileName(f, files, "uniform_vdb", fp);
    mv.uniformVdbBytes = f.count(files, "uniform_vdb_bytes", fp);
  }
  return mv;
}

StorageTable parseStorage(const JsonFields& f, const json& j) {
  const json& s = f.object(j, "storage", "");
  const std::string p = "storage";
  auto num = [&](const char* key) { return f.number(s, key, p, 0); };
  StorageTable t;
  t.blocks = f.count(s, "blocks", p);
  t.leaves = f.count(s, "leaves", p);
  t.levels = static_cast<int>(f.integer(s, "levels", p, 1, 40));
  t.blockCells = f.count(s, "block_cells", p);
  t.blockVertices = f.count(s, "block_vertices", p);
  t.cellFloatBytes = num("cell_float_bytes");
  t.leafCellFloatBytes = num("leaf_cell_float_bytes");
  t.vertexFloatBytes = num("vertex_float_bytes");
  t.vertexU8Bytes = num("vertex_u8_bytes");
  t.q8Bytes = num("q8_bytes");
  t.vdbBytes = num("vdb_bytes");
  t.uniformCells = num("uniform_cells");
  t.uniformVertices = num("uniform_vertices");
  t.uniformFloatBytes = num("uniform_float_bytes");
  t.uniformU8Bytes = num("uniform_u8_bytes");
  t.uniformCellFloatBytes = num("uniform_cell_float_bytes");
  t.ratioUniformU8ToQ8 = num("ratio_uniform_u8_to_q8");
  t.ratioUniformFloatToVertexFloat = num("ratio_uniform_float_to_vertex_float");
  t.ratioUniformCellsToAmrCells = num("ratio_uniform_cells_to_amr_cells");
  t.ratioUniformFloatToVdb = num("ratio_uniform_float_to_vdb");
  if (f.has(s, "uniform_q8_bytes")) t.uniformQ8Bytes = num("uniform_q8_bytes");
  if (f.has(s, "f32_bytes")) t.f32Bytes = num("f32_bytes");
  if (f.has(s, "uniform_vdb_bytes")) t.uniformVdbBytes = num("uniform_vdb_bytes");
  return t;
}

// What conversion records for its own sake (input, options, per level, outputs, timings): read
// when present, so that a hand-trimmed manifest still serves the renderer.
void parseRecord(const JsonFields& f, const json& j, Manifest* m) {
  const json& in = f.object(j, "input", "");
  m->input.path = f.text(in, "path", "input");
  if (f.has(in, "bytes")) m->input.bytes = f.count(in, "bytes", "input");
  if (f.has(in, "crc32"))
    m->input.crc32 = static_cast<std::uint32_t>(f.integer(in, "crc32", "input", 0, 0xffffffff));
  if (f.has(in, "format_version"))
    m->input.formatVersion = static_cast<int>(f.integer(in, "format_version", "input", 0, 1000));
  if (f.has(in, "flash_version")) m->input.flashVersion = f.text(in, "flash_version", "input");
  if (f.has(in, "file_type")) m->input.fileType = f.text(in, "file_type", "input");
  if (f.has(in, "precision")) m->input.precision = f.text(in, "precision", "input");
  if (f.has(in, "time")) m->input.time = f.number(in, "time", "input");
  if (f.has(in, "nstep")) m->input.nstep = f.integer(in, "nstep", "input", -kBig, kBig);
  const json& o = f.object(j, "options", "");
  m->vertexMode = f.text(o, "vertex_mode", "options");
  ManifestOptions& mo = m->options;
  if (f.has(o, "variables")) mo.variables = f.texts(o, "variables", "options");
  if (f.has(o, "quantize")) mo.quantize = f.text(o, "quantize", "options");
  if (f.has(o, "compress")) mo.compress = f.text(o, "compress", "options");
  if (f.has(o, "float_cache")) mo.floatCache = f.boolean(o, "float_cache", "options");
  if (f.has(o, "log_floor")) mo.logFloor = f.number(o, "log_floor", "options");
  if (f.has(o, "uniform")) mo.uniform = f.boolean(o, "uniform", "options");
  if (f.has(o, "uniform_variables"))
    mo.uniformVariables = f.texts(o, "uniform_variables", "options");
  if (f.has(o, "uniform_vdb")) mo.uniformVdb = f.boolean(o, "uniform_vdb", "options");
  if (f.has(o, "nonfinite")) mo.nonFinite = f.text(o, "nonfinite", "options");
  if (f.has(o, "allow_unbalanced"))
    mo.allowUnbalanced = f.boolean(o, "allow_unbalanced", "options");
  if (f.has(o, "max_memory")) mo.maxMemory = f.count(o, "max_memory", "options");
  if (f.has(o, "threads"))
    mo.threads = static_cast<int>(f.integer(o, "threads", "options", 0, 1 << 20));
  if (f.has(j, "created")) m->created = f.text(j, "created", "");
  if (f.has(j, "command")) m->command = f.text(j, "command", "");
  if (f.has(j, "per_level")) {
    const json& levels = f.array(j, "per_level", "");
    for (std::size_t l = 0; l < levels.size(); ++l) {
      const std::string p = JsonFields::item("per_level", l);
      m->perLevel.push_back({static_cast<int>(f.integer(levels[l], "level", p, 1, 40)),
                             f.integer(levels[l], "blocks", p, 0, kBig),
                             f.integer(levels[l], "leaves", p, 0, kBig),
                             f.vec3(levels[l], "cell_size", p)});
    }
  }
  if (f.has(j, "outputs")) {
    const json& outs = f.array(j, "outputs", "");
    for (std::size_t i = 0; i < outs.size(); ++i) {
      const std::string p = JsonFields::item("outputs", i);
      m->outputs.push_back({fileName(f, outs[i], "file", p), f.count(outs[i], "bytes", p)});
    }
  }
  if (f.has(j, "timings")) {
    const json& t = f.object(j, "timings", "");
    ConversionTimings& c = m->timings;
    for (auto [key, field] : {std::pair{"open_s", &c.open},
                              {"read_s", &c.read},
                              {"vertex_s", &c.vertex},
                              {"q8_s", &c.q8},
                              {"uniform_s", &c.uniform},
                              {"vdb_s", &c.vdb},
                              {"total_s", &c.total}}) {
      if (f.has(t, key)) *field = f.number(t, key, "timings", 0);
    }
  }
  if (f.has(j, "peak_rss_bytes")) m->peakRssBytes = f.count(j, "peak_rss_bytes", "");
}

}  // namespace

const ManifestVariable* Manifest::variable(const std::string& name) const {
  for (const ManifestVariable& v : variables) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

std::string toJson(const Manifest& m) {
  json levels = json::array();
  for (const ManifestLevel& l : m.perLevel) {
    levels.push_back({{"level", l.level},
                      {"blocks", l.blocks},
                      {"leaves", l.leaves},
                      {"cell_size", triple(l.cellSize)}});
  }
  json vars = json::array();
  for (const ManifestVariable& v : m.variables) vars.push_back(variableJson(v));
  json outputs = json::array();
  for (const ManifestOutput& o : m.outputs)
    outputs.push_back({{"file", o.file}, {"bytes", o.bytes}});
  const json j = {
      {"format", "amrcast-dataset"},
      {"version", kManifestVersion},
      {"created", m.created},
      {"command", m.command},
      {"input", inputJson(m.input)},
      {"options", optionsJson(m)},
      {"dimensionality", m.dims},
      {"geometry", m.geometry},
      {"domain", {{"lo", triple(m.domain.lo)}, {"hi", triple(m.domain.hi)}}},
      {"root_blocks", triple(m.rootBlocks)},
      {"block_size", triple(m.blockSize)},
      {"levels", m.levels},
      {"blocks", m.blocks},
      {"leaves", m.leaves},
      {"per_level", levels},
      {"uniform_lattice", triple(m.uniformLattice)},
      {"variables", vars},
      {"outputs", outputs},
      {"storage", storageJson(m.storage)},
      {"timings", timingsJson(m.timings)},
      {"peak_rss_bytes", m.peakRssBytes},
  };
  return j.dump(2) + "\n";
}

void writeManifest(const std::string& folder, const Manifest& m) {
  writeTextFile(inFolder(folder, kManifestFile), toJson(m));
}

std::array<std::string, 3> coordinateNames(const std::string& geometry) {
  if (geometry == "cartesian") return {"x", "y", "z"};
  if (geometry == "cylindrical") return {"r", "z", "phi"};
  if (geometry == "polar") return {"r", "phi", "z"};
  if (geometry == "spherical") return {"r", "theta", "phi"};
  throw FormatError("unknown geometry '" + geometry + "'");
}

Manifest parseManifest(const std::string& text, const std::string& where) {
  const JsonFields f(where + ": " + kManifestFile);
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception& e) {
    throw FormatError(f.where() + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw FormatError(f.where() + ": not a JSON object");
  if (f.text(j, "format", "") != "amrcast-dataset") throw f.bad("format", "not amrcast-dataset");
  const std::int64_t version = f.integer(j, "version", "", 0, 1000);
  if (version != kManifestVersion) {
    throw f.bad("version", "version " + std::to_string(version) + " is not supported (this " +
                               "amrcast reads version " + std::to_string(kManifestVersion) + ")");
  }
  Manifest m;
  m.folder = where;
  m.text = text;
  m.levels = static_cast<int>(f.integer(j, "levels", "", 1, 40));
  m.blocks = f.integer(j, "blocks", "", 1, std::int64_t(1) << 40);
  m.leaves = f.integer(j, "leaves", "", 1, m.blocks);
  const json& d = f.object(j, "domain", "");
  m.domain = {f.vec3(d, "lo", "domain"), f.vec3(d, "hi", "domain")};
  for (int a = 0; a < 3; ++a) {
    if (!(m.domain.hi[a] > m.domain.lo[a])) throw f.bad("domain", "not a box");
  }
  m.rootBlocks = f.index3(j, "root_blocks", "", 1, 1 << 20);
  m.blockSize = f.index3(j, "block_size", "", 1, 1 << 20);
  if (f.has(j, "dimensionality"))
    m.dims = static_cast<int>(f.integer(j, "dimensionality", "", 2, 3));
  if (f.has(j, "geometry")) {
    m.geometry = f.text(j, "geometry", "");
    try {
      coordinateNames(m.geometry);
    } catch (const FormatError&) {
      throw f.bad("geometry",
                  "'" + m.geometry + "' is not cartesian, cylindrical, polar or spherical");
    }
    if (m.dims == 3 && m.geometry != "cartesian")
      throw f.bad("geometry", "a 3D dataset must be cartesian");
  }
  m.uniformLattice = f.index3(j, "uniform_lattice", "", 1, std::int64_t(1) << 40);
  for (int a = 0; a < 3; ++a) {
    const bool flat = a >= m.dims;
    if (flat ? m.uniformLattice[a] != 1 || m.blockSize[a] != 1 : m.uniformLattice[a] < 2)
      throw f.bad("uniform_lattice", "does not fit a " + std::to_string(m.dims) + "D dataset");
  }
  parseRecord(f, j, &m);
  const json& vars = f.array(j, "variables", "");
  if (vars.empty()) throw f.bad("variables", "not a non-empty list");
  for (std::size_t i = 0; i < vars.size(); ++i)
    m.variables.push_back(parseVariable(f, vars[i], JsonFields::item("variables", i)));
  m.storage = parseStorage(f, j);
  return m;
}

Manifest readManifest(const std::string& folder) {
  return parseManifest(readTextFile(inFolder(folder, kManifestFile),
                                    "no manifest.json (not an amrcast dataset folder)"),
                       folder);
}

}  // namespace amrcast::dataset
