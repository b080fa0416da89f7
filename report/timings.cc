// Parsing timings.json; see timings.h.
#include "report/timings.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/error.h"
#include "common/json_fields.h"

namespace amrcast::report {
namespace {

using nlohmann::json;

using Reader = JsonFields;

std::string folderOf(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

}  // namespace

std::string RunRecord::caseName() const {
  return form + " form, " + sampling + " sampling";
}

std::string RunRecord::settingName() const {
  char step[32];
  std::snprintf(step, sizeof step, "%g", stepFactor);
  return form + "/" + sampling + " step " + step + " " + data + " " + vertexMode;
}

std::vector<RunRecord> parseTimings(const std::string& text, const std::string& where) {
  const Reader r(where);
  const json j = r.parseObject(text);
  RunRecord base;
  base.file = where;
  base.command = r.text(j, "command", "");
  const json& s = r.at(j, "settings", "");
  base.form = r.text(s, "form", "settings");
  base.sampling = r.text(s, "sampling", "settings");
  if ((base.form != "adaptive" && base.form != "uniform") ||
      (base.sampling != "adaptive" && base.sampling != "uniform")) {
    throw r.bad("settings", "form and sampling must be adaptive or uniform");
  }
  base.data = r.text(s, "data", "settings");
  base.distribution = r.text(s, "distribution", "settings");
  base.compositor = r.text(s, "compositor", "settings");
  base.imagePartition = r.text(s, "image_partition", "settings");
  base.vertexMode = r.text(s, "vertex_mode", "settings");
  base.stepFactor = r.number(s, "step_factor", "settings", 0);
  base.earlyTermination = r.number(s, "early_termination", "settings", 0);
  base.segmentBuffer = r.number(s, "segment_buffer", "settings", 0);
  const json& ref = r.at(s, "reference", "settings");
  if (!ref.is_boolean()) throw r.bad("settings.reference", "not true or false");
  base.reference = ref.get<bool>();
  const double ranks = r.number(s, "ranks", "settings", 1);
  if (ranks != std::floor(ranks) || ranks > 1e7) throw r.bad("settings.ranks", "out of range");
  base.ranks = static_cast<int>(ranks);
  const json& d = r.at(j, "dataset", "");
  const std::vector<double> dom = r.numbers(d, "domain", "dataset", 6);
  base.domain = {{dom[0], dom[1], dom[2]}, {dom[3], dom[4], dom[5]}};
  if (!(base.domain.hi.x > base.domain.lo.x && base.domain.hi.y > base.domain.lo.y &&
        base.domain.hi.z > base.domain.lo.z)) {
    throw r.bad("dataset.domain", "empty box");
  }
  base.levels = static_cast<int>(r.number(d, "levels", "dataset", 1));
  const std::vector<double> cells = r.numbers(d, "uniform_cells", "dataset", 3);
  for (double c : cells) {
    if (c < 1 || c > 1e9 || c != std::floor(c))
      throw r.bad("dataset.uniform_cells", "out of range");
  }
  base.uniformCells = {static_cast<std::int64_t>(cells[0]), static_cast<std::int64_t>(cells[1]),
                       static_cast<std::int64_t>(cells[2])};
  base.finestCell = r.number(d, "finest_cell", "dataset", 0);
  const json& vis = r.array(j, "visible_blocks", "");
  for (std::size_t i = 0; i < vis.size(); ++i) {
    const std::string p = Reader::item("visible_blocks", i);
    const json& v = vis[i];
    if (!v.is_array() || v.size() != 11) throw r.bad(p, "needs 11 numbers");
    for (const json& x : v) {
      if (!x.is_number()) throw r.bad(p, "needs 11 numbers");
    }
    VisibleBlock b;
    b.index = v[0].get<int>();
    b.level = v[1].get<int>();
    if (b.index < 0 || b.level < 0 || b.level >= base.levels) throw r.bad(p, "out of range");
    b.coord = {v[2].get<std::int64_t>(), v[3].get<std::int64_t>(), v[4].get<std::int64_t>()};
    b.box = {{v[5].get<double>(), v[6].get<double>(), v[7].get<double>()},
             {v[8].get<double>(), v[9].get<double>(), v[10].get<double>()}};
    base.visible.push_back(b);
  }
  const json& views = r.array(j, "views", "");
  if (views.empty()) throw r.bad("views", "empty");
  base.views = static_cast<int>(views.size());
  std::vector<RunRecord> out;
  for (std::size_t v = 0; v < views.size(); ++v) {
    const std::string p = Reader::item("views", v);
    const json& vj = views[v];
    RunRecord run = base;
    run.view = static_cast<int>(v);
    run.output = r.text(vj, "output", p);
    if (!run.output.empty() && run.output[0] != '/') {
      // Relative to where the renderer ran; if that is not here, beside the timings file.
      std::ifstream here(run.output);
      if (!here) run.output = folderOf(where) + "/" + run.output;
    }
    run.camera = render::Camera::parse(r.text(vj, "camera_text", p), where + ": " + p, {});
    const json& rk = r.array(vj, "ranks", p);
    if (rk.size() != static_cast<std::size_t>(run.ranks))
      throw r.bad(p + ".ranks", "has " + std::to_string(rk.size()) + " entries for " +
                                    std::to_string(run.ranks) + " ranks");
    for (std::size_t i = 0; i < rk.size(); ++i) {
      const std::string q = Reader::item(p + ".ranks", i);
      RankRecord rr;
      rr.rank = static_cast<int>(r.number(rk[i], "rank", q, 0));
      rr.renderSeconds = r.number(rk[i], "render_s", q, 0);
      rr.compositeSeconds = r.number(rk[i], "composite_s", q, 0);
      rr.waitSeconds = r.number(rk[i], "wait_s", q, 0);
      rr.totalSeconds = r.number(rk[i], "total_s", q, 0);
      rr.cpuSeconds = r.number(rk[i], "cpu_s", q, 0);
      rr.bytesSent = r.number(rk[i], "bytes_sent", q, 0);
      rr.messagesSent = r.number(rk[i], "messages_sent", q, 0);
      rr.samples = static_cast<std::uint64_t>(r.number(rk[i], "samples", q, 0));
      rr.segments = static_cast<std::uint64_t>(r.number(rk[i], "segments", q, 0));
      rr.blocksHeld = static_cast<std::int64_t>(r.number(rk[i], "blocks_held", q, 0));
      if (rr.rank != static_cast<int>(i)) throw r.bad(q + ".rank", "out of order");
      if (rk[i].contains("blocks_cast")) {
        const json& c = r.array(rk[i], "blocks_cast", q);
        for (std::size_t k = 0; k < c.size(); ++k) {
          const json& e = c[k];
          if (!e.is_array() || e.size() != 4 || !e[0].is_number_integer() || !e[1].is_number() ||
              !e[2].is_number() || !e[3].is_number() || e[1].get<double>() < 0) {
            throw r.bad(Reader::item(q + ".blocks_cast", k),
                        "needs [block, seconds, samples, segments]");
          }
          rr.blocksCast.push_back({e[0].get<int>(), e[1].get<double>(), e[2].get<std::uint64_t>(),
                                   e[3].get<std::uint64_t>()});
        }
      }
      run.renderSeconds = std::max(run.renderSeconds, rr.renderSeconds);
      run.compositeSeconds = std::max(run.compositeSeconds, rr.compositeSeconds);
      run.totalSeconds = std::max(run.totalSeconds, rr.totalSeconds);
      run.samples += rr.samples;
      run.segments += rr.segments;
      run.rankRecords.push_back(std::move(rr));
    }
    out.push_back(std::move(run));
  }
  return out;
}

std::vector<RunRecord> readTimings(const std::string& path) {
  return parseTimings(readTextFile(path, "cannot read the timings file"), path);
}

}  // namespace amrcast::report
