// series.json; see series.h.
#include "dataset/series.h"

#include <sys/stat.h>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/json_fields.h"
#include "dataset/names.h"

namespace amrcast::dataset {

using nlohmann::json;

std::string Series::stepFolder(std::size_t i) const {
  return inFolder(folder, steps.at(i).dataset);
}

const SeriesVariable* Series::variable(const std::string& name) const {
  for (const SeriesVariable& v : variables)
    if (v.name == name) return &v;
  return nullptr;
}

bool isSeriesFolder(const std::string& folder) {
  struct stat st;
  return stat(inFolder(folder, kSeriesFile).c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

void writeSeries(const std::string& folder, const Series& s) {
  json steps = json::array(), vars = json::array();
  for (const SeriesStep& t : s.steps) {
    steps.push_back({{"dataset", t.dataset},
                     {"input", t.input},
                     {"input_bytes", t.inputBytes},
                     {"input_crc32", t.inputCrc32},
                     {"time", t.time},
                     {"nstep", t.nstep}});
  }
  for (const SeriesVariable& v : s.variables) {
    vars.push_back({{"name", v.name},
                    {"cell_min", v.cellMin},
                    {"cell_max", v.cellMax},
                    {"vertex_min", v.vertexMin},
                    {"vertex_max", v.vertexMax},
                    {"mapping", v.mapping},
                    {"floor", v.floor}});
  }
  const json j = {{"format", "amrcast-series"},
                  {"version", kSeriesVersion},
                  {"dimensionality", s.dims},
                  {"block_size", {s.blockSize.i, s.blockSize.j, s.blockSize.k}},
                  {"finest_cell", s.finestCell},
                  {"one_quantization", s.oneQuantization},
                  {"range_per_file", s.rangePerFile},
                  {"steps", steps},
                  {"variables", vars}};
  writeTextFile(inFolder(folder, kSeriesFile), j.dump(2) + "\n");
}

Series readSeries(const std::string& folder) {
  const std::string path = inFolder(folder, kSeriesFile);
  const JsonFields f(path);
  const json j = f.parseObject(readTextFile(path, "no series.json (not an amrcast series folder)"));
  if (f.text(j, "format", "") != "amrcast-series") throw f.bad("format", "not amrcast-series");
  const std::int64_t version = f.integer(j, "version", "", 0, 1000);
  if (version != kSeriesVersion) {
    throw f.bad("version", "version " + std::to_string(version) + " is not supported (this " +
                               "amrcast reads version " + std::to_string(kSeriesVersion) + ")");
  }
  Series s;
  s.folder = folder;
  s.dims = static_cast<int>(f.integer(j, "dimensionality", "", 2, 3));
  s.blockSize = f.index3(j, "block_size", "", 1, 1 << 20);
  s.finestCell = f.number(j, "finest_cell", "", 0);
  s.oneQuantization = f.boolean(j, "one_quantization", "");
  s.rangePerFile = f.boolean(j, "range_per_file", "");
  const json& steps = f.array(j, "steps", "");
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const std::string p = JsonFields::item("steps", i);
    SeriesStep t;
    t.dataset = f.text(steps[i], "dataset", p);
    if (t.dataset.empty() || t.dataset.find('/') != std::string::npos || t.dataset[0] == '.')
      throw f.bad(JsonFields::join(p, "dataset"), "not a folder name inside the series");
    t.input = f.text(steps[i], "input", p);
    t.inputBytes = f.count(steps[i], "input_bytes", p);
    t.inputCrc32 =
        static_cast<std::uint32_t>(f.integer(steps[i], "input_crc32", p, 0, 0xffffffffLL));
    t.time = f.number(steps[i], "time", p);
    t.nstep = f.integer(steps[i], "nstep", p, -(std::int64_t(1) << 62), std::int64_t(1) << 62);
    s.steps.push_back(t);
  }
  const json& vars = f.array(j, "variables", "");
  for (std::size_t i = 0; i < vars.size(); ++i) {
    const std::string p = JsonFields::item("variables", i);
    SeriesVariable v;
    v.name = f.text(vars[i], "name", p);
    v.cellMin = f.number(vars[i], "cell_min", p);
    v.cellMax = f.number(vars[i], "cell_max", p, v.cellMin);
    v.vertexMin = f.number(vars[i], "vertex_min", p);
    v.vertexMax = f.number(vars[i], "vertex_max", p, v.vertexMin);
    v.mapping = f.text(vars[i], "mapping", p);
    if (v.mapping != "linear" && v.mapping != "log")
      throw f.bad(JsonFields::join(p, "mapping"), "not linear or log");
    v.floor = f.number(vars[i], "floor", p, 0);
    s.variables.push_back(v);
  }
  return s;
}

}  // namespace amrcast::dataset
