// manifest.json reading and validation; see manifest.h.
#include "common/manifest.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/error.h"

namespace amrcast {
namespace {

using nlohmann::json;

struct Checker {
  std::string where;
  [[noreturn]] void fail(const std::string& what) const {
    throw FormatError(where + ": manifest.json: " + what);
  }
  const json& field(const json& j, const char* key) const {
    if (!j.is_object() || !j.contains(key)) fail(std::string("missing field '") + key + "'");
    return j.at(key);
  }
  double number(const json& j, const char* key) const {
    const json& v = field(j, key);
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      fail(std::string("field '") + key + "' is not a finite number");
    return v.get<double>();
  }
  std::int64_t integer(const json& j, const char* key, std::int64_t lo, std::int64_t hi) const {
    const json& v = field(j, key);
    if (!v.is_number_integer()) fail(std::string("field '") + key + "' is not an integer");
    const std::int64_t x = v.get<std::int64_t>();
    if (x < lo || x > hi) fail(std::string("field '") + key + "' is out of range");
    return x;
  }
  std::string text(const json& j, const char* key) const {
    const json& v = field(j, key);
    if (!v.is_string()) fail(std::string("field '") + key + "' is not a string");
    return v.get<std::string>();
  }
  Index3 triple(const json& j, const char* key, std::int64_t lo, std::int64_t hi) const {
    const json& v = field(j, key);
    if (!v.is_array() || v.size() != 3) fail(std::string("field '") + key + "' is not a triple");
    Index3 out;
    for (int a = 0; a < 3; ++a) {
      if (!v[a].is_number_integer())
        fail(std::string("field '") + key + "' is not a triple of integers");
      out[a] = v[a].get<std::int64_t>();
      if (out[a] < lo || out[a] > hi) fail(std::string("field '") + key + "' is out of range");
    }
    return out;
  }
  // A plain file name inside the folder: no path separators, no "..".
  std::string fileName(const json& j, const char* key) const {
    std::string s = text(j, key);
    if (s.empty() || s.find('/') != std::string::npos || s == "." || s == "..") {
      fail(std::string("field '") + key + "' is not a file name inside the dataset");
    }
    return s;
  }
};

}  // namespace

const ManifestVariable* Manifest::variable(const std::string& name) const {
  for (const ManifestVariable& v : variables) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

Manifest parseManifest(const std::string& text, const std::string& where) {
  Checker c{where};
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception& e) {
    c.fail(std::string("not valid JSON (") + e.what() + ")");
  }
  if (!j.is_object()) c.fail("not a JSON object");
  if (c.text(j, "format") != "amrcast-dataset") c.fail("field 'format' is not amrcast-dataset");
  if (c.integer(j, "version", 0, 1000) != 1) c.fail("unsupported version");
  Manifest m;
  m.folder = where;
  m.text = text;
  m.levels = static_cast<int>(c.integer(j, "levels", 1, 40));
  m.blocks = c.integer(j, "blocks", 1, std::int64_t(1) << 40);
  m.leaves = c.integer(j, "leaves", 1, m.blocks);
  const json& d = c.field(j, "domain");
  const json& lo = c.field(d, "lo");
  const json& hi = c.field(d, "hi");
  if (!lo.is_array() || !hi.is_array() || lo.size() != 3 || hi.size() != 3)
    c.fail("field 'domain' is malformed");
  for (int a = 0; a < 3; ++a) {
    if (!lo[a].is_number() || !hi[a].is_number()) c.fail("field 'domain' is malformed");
    m.domain.lo[a] = lo[a].get<double>();
    m.domain.hi[a] = hi[a].get<double>();
    if (!std::isfinite(m.domain.lo[a]) || !std::isfinite(m.domain.hi[a]) ||
        !(m.domain.hi[a] > m.domain.lo[a])) {
      c.fail("field 'domain' is not a box");
    }
  }
  m.rootBlocks = c.triple(j, "root_blocks", 1, 1 << 20);
  m.blockSize = c.triple(j, "block_size", 1, 1 << 20);
  m.uniformLattice = c.triple(j, "uniform_lattice", 2, std::int64_t(1) << 40);
  const json& opts = c.field(j, "options");
  m.vertexMode = c.text(opts, "vertex_mode");
  const json& input = c.field(j, "input");
  m.inputPath = c.text(input, "path");
  const json& vars = c.field(j, "variables");
  if (!vars.is_array() || vars.empty()) c.fail("field 'variables' is not a non-empty list");
  for (const json& v : vars) {
    ManifestVariable mv;
    mv.name = c.text(v, "name");
    mv.vertexMin = c.number(v, "vertex_min");
    mv.vertexMax = c.number(v, "vertex_max");
    if (mv.vertexMin > mv.vertexMax) c.fail("variable '" + mv.name + "' has min > max");
    mv.mapping = c.text(c.field(v, "quantization"), "mapping");
    const json& files = c.field(v, "files");
    mv.q8File = c.fileName(files, "q8");
    mv.q8Bytes = static_cast<std::uint64_t>(c.integer(files, "q8_bytes", 0, std::int64_t(1) << 50));
    if (files.contains("uniform_q8")) {
      mv.uniformQ8File = c.fileName(files, "uniform_q8");
      mv.uniformQ8Bytes = static_cast<std::uint64_t>(
          c.integer(files, "uniform_q8_bytes", 0, std::int64_t(1) << 50));
    }
    if (files.contains("uniform_vdb")) {
      mv.uniformVdbFile = c.fileName(files, "uniform_vdb");
      mv.uniformVdbBytes = static_cast<std::uint64_t>(
          c.integer(files, "uniform_vdb_bytes", 0, std::int64_t(1) << 50));
    }
    m.variables.push_back(mv);
  }
  const json& s = c.field(j, "storage");
  if (!s.is_object()) c.fail("field 'storage' is not an object");
  for (auto it = s.begin(); it != s.end(); ++it) {
    if (it.value().is_number()) m.storage[it.key()] = it.value().get<double>();
  }
  return m;
}

Manifest readManifest(const std::string& folder) {
  std::ifstream in(folder + "/manifest.json");
  if (!in) throw FormatError(folder + ": no manifest.json (not an amrcast dataset folder)");
  std::ostringstream s;
  s << in.rdbuf();
  return parseManifest(s.str(), folder);
}

}  // namespace amrcast
