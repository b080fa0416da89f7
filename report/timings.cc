// Parsing timings.json; see timings.h.
#include "report/timings.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/error.h"
#include "common/json_fields.h"

namespace amrcast::report {
namespace {

using nlohmann::json;

std::string folderOf(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

}  // namespace

std::string ViewRun::caseName() const {
  return form + " form, " + sampling + " sampling";
}

std::string ViewRun::settingName() const {
  char step[32];
  std::snprintf(step, sizeof step, "%g", stepFactor);
  // Point integration unnamed, as before there was a choice.
  return form + "/" + sampling + " step " + step +
         (integration == "point" ? "" : " " + integration) + " " + data + " " + vertexMode;
}

void checkComparable(const std::vector<ViewRun>& runs, Comparison kind) {
  using Field = std::string (*)(const ViewRun&);
  const std::pair<const char*, Field> scene[] = {
      {"dataset", [](const ViewRun& r) { return r.dataset; }},
      {"variable", [](const ViewRun& r) { return r.var; }},
      {"camera", [](const ViewRun& r) { return r.camera.describe(); }},
      {"transfer function", [](const ViewRun& r) { return r.transferFunction; }},
  };
  auto differ = [](const ViewRun& a, const ViewRun& b, const char* name, Field f) {
    if (f(a) == f(b)) return;
    throw UsageError("the runs differ in their " + std::string(name) + ": " + a.file + " has '" +
                     f(a) + "', " + b.file + " has '" + f(b) +
                     "' (compare like with like, or pass --allow-mixed)");
  };
  for (const ViewRun& r : runs) {
    for (const auto& [name, f] : scene) differ(runs.front(), r, name, f);
  }
  if (kind != Comparison::kAllButRanks) return;
  std::map<std::string, const ViewRun*> firstOfCase;
  for (const ViewRun& r : runs) {
    const ViewRun*& first = firstOfCase[r.caseName() + (r.reference ? " reference" : "")];
    if (!first) first = &r;
    differ(*first, r, "settings (other than P)", [](const ViewRun& x) { return x.otherSettings; });
  }
}

std::vector<ViewRun> viewRuns(const render::RunRecord& run, const std::string& where) {
  const render::RenderJob& s = run.settings;
  ViewRun base;
  base.file = where;
  base.command = run.command;
  base.form = render::toString(s.form);
  base.sampling = render::toString(s.sampling);
  base.data = render::toString(s.data);
  base.distribution = render::toString(s.distribution);
  base.subdomains = render::toString(s.subdomains);
  base.compositor = render::toString(s.compositor);
  base.imagePartition = render::toString(s.partition);
  base.vertexMode = s.vertexMode;
  base.stepFactor = s.stepFactor;
  base.integration = render::toString(s.integration);
  base.earlyTermination = s.earlyTermination;
  base.segmentBuffer = static_cast<double>(s.segmentBuffer);
  base.reference = s.reference;
  base.ranks = s.ranks;
  base.domain = run.dataset.domain;
  base.levels = run.dataset.levels;
  base.uniformCells = run.dataset.uniformCells;
  base.finestCell = run.dataset.finestCell;
  base.visible = run.visible;
  base.views = static_cast<int>(run.views.size());
  {
    const render::DatasetRecord& d = run.dataset;
    std::ostringstream g;
    g << "domain " << d.domain.lo.x << "," << d.domain.lo.y << "," << d.domain.lo.z << " to "
      << d.domain.hi.x << "," << d.domain.hi.y << "," << d.domain.hi.z << ", " << d.levels
      << " levels, " << d.blocks << " blocks of " << d.blockSize.i << "x" << d.blockSize.j << "x"
      << d.blockSize.k;
    base.dataset = g.str();
  }
  base.var = s.var;
  base.transferFunction = "--tf " + s.tf + (s.cmap.empty() ? "" : " --cmap " + s.cmap) +
                          (s.opacity.empty() ? "" : " --opacity " + s.opacity) + " --scale " +
                          s.scale + (s.range.empty() ? "" : " --range " + s.range) +
                          " --reference-length " + std::to_string(s.referenceLength);
  {
    std::ostringstream o;
    o << "data " << base.data << ", step factor " << s.stepFactor << ", early termination "
      << s.earlyTermination << ", shade " << s.shade << ", max level " << s.maxLevel << ", threads "
      << s.threads << ", overlay '" << render::overlaySpec(s.overlay) << "', distribution "
      << base.distribution << ", compositor " << base.compositor << ", image partition "
      << base.imagePartition << ", segment buffer " << s.segmentBuffer << ", vertex mode "
      << s.vertexMode;
    base.otherSettings = o.str();
  }
  std::vector<ViewRun> out;
  for (std::size_t v = 0; v < run.views.size(); ++v) {
    const render::ViewRecord& vr = run.views[v];
    const std::string p = JsonFields::item("views", v);
    ViewRun r = base;
    r.view = static_cast<int>(v);
    r.output = vr.output;
    if (!r.output.empty() && r.output[0] != '/') {
      // Relative to where the renderer ran; if that is not here, beside the timings file.
      std::ifstream here(r.output);
      if (!here) r.output = folderOf(where) + "/" + r.output;
    }
    r.camera = render::Camera::parse(vr.cameraText, where + ": " + p, {});
    r.renderSeconds = vr.renderSeconds;
    r.compositeSeconds = vr.compositeSeconds;
    r.totalSeconds = vr.totalSeconds;
    r.samples = vr.samples;
    r.segments = vr.segments;
    r.rankRecords = vr.ranks;
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<ViewRun> parseTimings(const std::string& text, const std::string& where) {
  return viewRuns(render::RunRecord::parse(text, where), where);
}

std::vector<ViewRun> readTimings(const std::string& path) {
  return viewRuns(render::RunRecord::read(path), path);
}

}  // namespace amrcast::report
