// timings.json, written and read in one place; see run_record.h.
#include "render/run_record.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/json_fields.h"

namespace amrcast::render {
namespace {

using nlohmann::json;

}  // namespace

json toJson(const RankTimings& t) {
  json j = {{"rank", t.rank},
            {"load_s", t.loadSeconds},
            {"render_s", t.renderSeconds},
            {"composite_s", t.compositeSeconds},
            {"wait_s", t.waitSeconds},
            {"total_s", t.totalSeconds},
            {"cpu_s", t.cpuSeconds},
            {"bytes_read", t.bytesRead},
            {"bytes_sent", t.comm.bytesSent},
            {"bytes_received", t.comm.bytesReceived},
            {"messages_sent", t.comm.messagesSent},
            {"messages_received", t.comm.messagesReceived},
            {"segments", t.segments},
            {"samples", t.samples},
            {"blocks_held", t.blocksHeld}};
  if (!t.blockCosts.empty()) {
    // [block index, seconds, samples, segments] for each block this rank cast.
    json c = json::array();
    for (const BlockCost& b : t.blockCosts)
      c.push_back({b.block, b.seconds, b.samples, b.segments});
    j["blocks_cast"] = c;
    j["setup_s"] = t.setupSeconds;
  }
  return j;
}

namespace {

json viewJson(const ViewRecord& v) {
  json ranks = json::array();
  for (const RankTimings& r : v.ranks) ranks.push_back(render::toJson(r));
  return {{"view", v.view},
          {"output", v.output},
          {"png", v.png},
          {"camera", v.camera},
          {"camera_text", v.cameraText},
          {"ranks", ranks},
          {"render_s", v.renderSeconds},
          {"composite_s", v.compositeSeconds},
          {"total_s", v.totalSeconds},
          {"samples", v.samples},
          {"segments", v.segments}};
}

RankTimings parseRank(const JsonFields& f, const json& j, const std::string& q) {
  RankTimings r;
  auto optional = [&](const char* key) { return f.has(j, key) ? f.number(j, key, q, 0) : 0.0; };
  r.rank = static_cast<int>(f.number(j, "rank", q, 0));
  r.loadSeconds = optional("load_s");
  r.renderSeconds = f.number(j, "render_s", q, 0);
  r.compositeSeconds = f.number(j, "composite_s", q, 0);
  r.waitSeconds = f.number(j, "wait_s", q, 0);
  r.totalSeconds = f.number(j, "total_s", q, 0);
  r.cpuSeconds = f.number(j, "cpu_s", q, 0);
  r.bytesRead = static_cast<std::uint64_t>(optional("bytes_read"));
  r.comm.bytesSent = static_cast<std::uint64_t>(f.number(j, "bytes_sent", q, 0));
  r.comm.bytesReceived = static_cast<std::uint64_t>(optional("bytes_received"));
  r.comm.messagesSent = static_cast<std::uint64_t>(f.number(j, "messages_sent", q, 0));
  r.comm.messagesReceived = static_cast<std::uint64_t>(optional("messages_received"));
  r.samples = static_cast<std::uint64_t>(f.number(j, "samples", q, 0));
  r.segments = static_cast<std::uint64_t>(f.number(j, "segments", q, 0));
  r.blocksHeld = static_cast<std::int64_t>(f.number(j, "blocks_held", q, 0));
  r.comm.waitSeconds = r.waitSeconds;
  r.setupSeconds = optional("setup_s");
  if (!f.has(j, "blocks_cast")) return r;
  const json& c = f.array(j, "blocks_cast", q);
  for (std::size_t k = 0; k < c.size(); ++k) {
    const json& e = c[k];
    if (!e.is_array() || e.size() != 4 || !e[0].is_number_integer() || !e[1].is_number() ||
        !e[2].is_number() || !e[3].is_number() || e[1].get<double>() < 0) {
      throw f.bad(JsonFields::item(q + ".blocks_cast", k),
                  "needs [block, seconds, samples, segments]");
    }
    r.blockCosts.push_back({e[0].get<int>(), e[1].get<double>(), e[2].get<std::uint64_t>(),
                            e[3].get<std::uint64_t>()});
  }
  return r;
}

DatasetRecord parseDataset(const JsonFields& f, const json& top) {
  const json& d = f.object(top, "dataset", "");
  DatasetRecord r;
  const std::vector<double> dom = f.numbers(d, "domain", "dataset", 6);
  r.domain = {{dom[0], dom[1], dom[2]}, {dom[3], dom[4], dom[5]}};
  if (!(r.domain.hi.x > r.domain.lo.x && r.domain.hi.y > r.domain.lo.y &&
        r.domain.hi.z > r.domain.lo.z)) {
    throw f.bad("dataset.domain", "empty box");
  }
  r.levels = static_cast<int>(f.number(d, "levels", "dataset", 1));
  const std::vector<double> cells = f.numbers(d, "uniform_cells", "dataset", 3);
  for (double c : cells) {
    if (c < 1 || c > 1e9 || c != std::floor(c))
      throw f.bad("dataset.uniform_cells", "out of range");
  }
  r.uniformCells = {static_cast<std::int64_t>(cells[0]), static_cast<std::int64_t>(cells[1]),
                    static_cast<std::int64_t>(cells[2])};
  r.finestCell = f.number(d, "finest_cell", "dataset", 0);
  if (f.has(d, "blocks")) r.blocks = f.integer(d, "blocks", "dataset", 0, std::int64_t(1) << 40);
  if (f.has(d, "block_size")) r.blockSize = f.index3(d, "block_size", "dataset", 0, 1 << 20);
  if (f.has(d, "vertex_mode")) r.vertexMode = f.text(d, "vertex_mode", "dataset");
  return r;
}

std::vector<VisibleBlock> parseVisible(const JsonFields& f, const json& top, int levels) {
  std::vector<VisibleBlock> out;
  const json& vis = f.array(top, "visible_blocks", "");
  for (std::size_t i = 0; i < vis.size(); ++i) {
    const std::string p = JsonFields::item("visible_blocks", i);
    const json& v = vis[i];
    if (!v.is_array() || v.size() != 11) throw f.bad(p, "needs 11 numbers");
    for (const json& x : v) {
      if (!x.is_number()) throw f.bad(p, "needs 11 numbers");
    }
    VisibleBlock b;
    b.index = v[0].get<int>();
    b.level = v[1].get<int>() - 1;  // stored as the refine level, from 1 at the root
    if (b.index < 0 || b.level < 0 || b.level >= levels) throw f.bad(p, "out of range");
    b.coord = {v[2].get<std::int64_t>(), v[3].get<std::int64_t>(), v[4].get<std::int64_t>()};
    b.box = {{v[5].get<double>(), v[6].get<double>(), v[7].get<double>()},
             {v[8].get<double>(), v[9].get<double>(), v[10].get<double>()}};
    out.push_back(b);
  }
  return out;
}

ViewRecord parseView(const JsonFields& f, const json& vj, const std::string& p, int ranks) {
  ViewRecord v;
  if (f.has(vj, "view")) v.view = static_cast<int>(f.number(vj, "view", p, 0));
  v.output = f.text(vj, "output", p);
  if (f.has(vj, "png")) v.png = f.text(vj, "png", p);
  if (f.has(vj, "camera")) v.camera = f.text(vj, "camera", p);
  v.cameraText = f.text(vj, "camera_text", p);
  const json& rk = f.array(vj, "ranks", p);
  if (rk.size() != static_cast<std::size_t>(ranks))
    throw f.bad(p + ".ranks", "has " + std::to_string(rk.size()) + " entries for " +
                                  std::to_string(ranks) + " ranks");
  for (std::size_t i = 0; i < rk.size(); ++i) {
    const std::string q = JsonFields::item(p + ".ranks", i);
    v.ranks.push_back(parseRank(f, rk[i], q));
    if (v.ranks.back().rank != static_cast<int>(i)) throw f.bad(q + ".rank", "out of order");
  }
  v.summarize();
  return v;
}

}  // namespace

RankTimings rankFromJson(const std::string& text, const std::string& where) {
  const JsonFields f(where);
  return parseRank(f, f.parseObject(text), "");
}

void ViewRecord::summarize() {
  renderSeconds = compositeSeconds = totalSeconds = 0;
  samples = segments = 0;
  for (const RankTimings& r : ranks) {
    renderSeconds = std::max(renderSeconds, r.renderSeconds);
    compositeSeconds = std::max(compositeSeconds, r.compositeSeconds);
    totalSeconds = std::max(totalSeconds, r.totalSeconds);
    samples += r.samples;
    segments += r.segments;
  }
}

json RunRecord::toJson() const {
  const LoadStats& b = blocks;
  json visibleJson = json::array();  // [index, refine level, i, j, k, lo x y z, hi x y z]
  for (const VisibleBlock& v : visible) {
    visibleJson.push_back({static_cast<std::size_t>(v.index), v.level + 1, v.coord.i, v.coord.j,
                           v.coord.k, v.box.lo.x, v.box.lo.y, v.box.lo.z, v.box.hi.x, v.box.hi.y,
                           v.box.hi.z});
  }
  json viewsJson = json::array();
  for (const ViewRecord& v : views) viewsJson.push_back(viewJson(v));
  const DatasetRecord& d = dataset;
  json t = {{"command", command},
            {"settings", settings.toJson()},
            {"blocks",
             {{"total", b.blocks},
              {"candidates", b.candidates},
              {"loaded", b.loaded},
              {"culled_opacity", b.culledOpacity},
              {"culled_view", b.culledView},
              {"below_level_cap", b.belowCap}}},
            {"bytes_read", bytesRead},
            {"load_s", loadSeconds},
            {"dataset",
             {{"domain",
               {d.domain.lo.x, d.domain.lo.y, d.domain.lo.z, d.domain.hi.x, d.domain.hi.y,
                d.domain.hi.z}},
              {"levels", d.levels},
              {"blocks", d.blocks},
              {"block_size", {d.blockSize.i, d.blockSize.j, d.blockSize.k}},
              {"uniform_cells", {d.uniformCells.i, d.uniformCells.j, d.uniformCells.k}},
              {"finest_cell", d.finestCell},
              {"vertex_mode", d.vertexMode}}},
            {"visible_blocks", visibleJson},
            {"views", viewsJson}};
  if (viewsJson.size() == 1) {
    for (const auto& [k, v] : viewsJson[0].items()) t[k] = v;
  }
  return t;
}

RunRecord RunRecord::parse(const std::string& text, const std::string& where) {
  const JsonFields f(where);
  const json j = f.parseObject(text);
  RunRecord run;
  run.command = f.text(j, "command", "");
  run.settings = RenderJob::fromJson(f.at(j, "settings", ""), f, "settings");
  run.dataset = parseDataset(f, j);
  run.visible = parseVisible(f, j, run.dataset.levels);
  if (f.has(j, "bytes_read"))
    run.bytesRead = static_cast<std::uint64_t>(f.number(j, "bytes_read", "", 0));
  if (f.has(j, "load_s")) run.loadSeconds = f.number(j, "load_s", "", 0);
  if (f.has(j, "blocks")) {
    const json& b = f.object(j, "blocks", "");
    LoadStats& s = run.blocks;
    for (auto [key, field] : {std::pair{"total", &s.blocks},
                              {"candidates", &s.candidates},
                              {"loaded", &s.loaded},
                              {"culled_opacity", &s.culledOpacity},
                              {"culled_view", &s.culledView},
                              {"below_level_cap", &s.belowCap}}) {
      if (f.has(b, key)) *field = f.integer(b, key, "blocks", 0, std::int64_t(1) << 40);
    }
  }
  const json& views = f.array(j, "views", "");
  if (views.empty()) throw f.bad("views", "empty");
  for (std::size_t v = 0; v < views.size(); ++v)
    run.views.push_back(parseView(f, views[v], JsonFields::item("views", v), run.settings.ranks));
  return run;
}

RunRecord RunRecord::read(const std::string& path) {
  return parse(readTextFile(path, "cannot read the timings file"), path);
}

}  // namespace amrcast::render
