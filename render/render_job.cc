// The typed render job; see render_job.h.
#include "render/render_job.h"

#include <cmath>
#include <sstream>

#include "common/error.h"
#include "common/name_table.h"
#include "render/compositing/schedule.h"

namespace amrcast::render {
namespace {

constexpr NameTable<Form, 2> kForms{"--form",
                                    {{Form::kAdaptive, "adaptive"}, {Form::kUniform, "uniform"}}};
constexpr NameTable<Sampling, 2> kSamplings{
    "--sampling", {{Sampling::kAdaptive, "adaptive"}, {Sampling::kUniform, "uniform"}}};
constexpr NameTable<DataKind, 2> kDataKinds{"--data",
                                            {{DataKind::kQ8, "q8"}, {DataKind::kFloat, "float"}}};

std::string radixText(const std::vector<int>& radices) {
  std::string s;
  for (int k : radices) s += (s.empty() ? "" : ",") + std::to_string(k);
  return s;
}

// Shell-quotes a word when it needs it.
std::string word(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789-_./,:=+") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

Form parseForm(const std::string& name) {
  return kForms.parse(name);
}
const char* toString(Form f) {
  return kForms.name(f);
}
Sampling parseSampling(const std::string& name) {
  return kSamplings.parse(name);
}
const char* toString(Sampling s) {
  return kSamplings.name(s);
}
DataKind parseDataKind(const std::string& name) {
  return kDataKinds.parse(name);
}
const char* toString(DataKind d) {
  return kDataKinds.name(d);
}

std::string RenderJob::validate() const {
  if (!(stepFactor > 0) || !std::isfinite(stepFactor))
    return "--step-factor must be a positive number";
  if (!(earlyTermination > 0)) return "--early-termination must be positive";
  if (!(referenceLength >= 0) || !std::isfinite(referenceLength))
    return "--reference-length must be a positive number";
  if (maxLevel < 0) return "--max-level must be a refine level (1 = root)";
  if (threads < 0) return "--threads must not be negative";
  if (ranks < 1) return "the number of ranks must be positive";
  if (compositor == Compositor::kRadixK) {
    try {
      compositing::radixKSchedule(ranks, radices);
    } catch (const UsageError& e) {
      return e.what();
    }
  }
  return "";
}

std::string RenderJob::toCommandLine() const {
  std::string c = "amrcast-render " + word(dataset) + " --var " + word(var) + " --form " +
                  toString(form) + " --sampling " + toString(sampling) + " --step-factor " +
                  number(stepFactor) + " --data " + toString(data) + " --tf " + word(tf);
  if (!camera.empty()) c += " " + camera;
  if (maxLevel > 0) c += " --max-level " + std::to_string(maxLevel);
  c += " --early-termination " + number(earlyTermination);
  if (referenceLength > 0) c += " --reference-length " + number(referenceLength);
  if (shade) c += " --shade";
  if (overlay) c += " --overlay blocks";
  if (!cull) c += " --no-cull";
  if (threads > 0) c += " --threads " + std::to_string(threads);
  if (ranks > 1) {
    c += std::string(" --compositor ") + render::toString(compositor) + " --distribution " +
         render::toString(distribution) + " --image-partition " + render::toString(partition) +
         " --segment-buffer " + std::to_string(segmentBuffer);
    if (!radices.empty()) c += " --radix " + radixText(radices);
  }
  return c;
}

nlohmann::json RenderJob::toJson() const {
  return {{"dataset", dataset},
          {"var", var},
          {"form", toString(form)},
          {"sampling", toString(sampling)},
          {"step_factor", stepFactor},
          {"data", toString(data)},
          {"tf", tf},
          {"camera", camera},
          {"max_level", maxLevel},
          {"early_termination", earlyTermination},
          {"shade", shade},
          {"overlay", overlay ? "blocks" : ""},
          {"reference", reference},
          {"cull", cull},
          {"ranks", ranks},
          {"compositor", render::toString(compositor)},
          {"distribution", render::toString(distribution)},
          {"image_partition", render::toString(partition)},
          {"segment_buffer", segmentBuffer},
          {"radix", radixText(radices)},
          {"vertex_mode", vertexMode},
          {"views", views}};
}

RenderJob RenderJob::fromJson(const nlohmann::json& j, const JsonFields& f,
                              const std::string& path) {
  RenderJob job;
  const std::string form = f.text(j, "form", path), sampling = f.text(j, "sampling", path);
  if ((form != "adaptive" && form != "uniform") ||
      (sampling != "adaptive" && sampling != "uniform")) {
    throw f.bad(path, "form and sampling must be adaptive or uniform");
  }
  job.form = parseForm(form);
  job.sampling = parseSampling(sampling);
  auto named = [&](const char* key, auto parse) {
    try {
      return parse(f.text(j, key, path));
    } catch (const UsageError&) {
      throw f.bad(JsonFields::join(path, key), "not a known name");
    }
  };
  job.data = named("data", parseDataKind);
  job.distribution = named("distribution", parseDistribution);
  job.compositor = named("compositor", parseCompositor);
  job.partition = named("image_partition", parseImagePartition);
  job.vertexMode = f.text(j, "vertex_mode", path);
  job.stepFactor = f.number(j, "step_factor", path, 0);
  job.earlyTermination = f.number(j, "early_termination", path, 0);
  job.segmentBuffer = static_cast<std::size_t>(f.number(j, "segment_buffer", path, 0));
  job.reference = f.boolean(j, "reference", path);
  const double ranks = f.number(j, "ranks", path, 1);
  if (ranks != std::floor(ranks) || ranks > 1e7) throw f.bad(path + ".ranks", "out of range");
  job.ranks = static_cast<int>(ranks);
  // Informational: read when present.
  if (f.has(j, "dataset")) job.dataset = f.text(j, "dataset", path);
  if (f.has(j, "var")) job.var = f.text(j, "var", path);
  if (f.has(j, "tf")) job.tf = f.text(j, "tf", path);
  if (f.has(j, "camera")) job.camera = f.text(j, "camera", path);
  if (f.has(j, "max_level"))
    job.maxLevel = static_cast<int>(f.integer(j, "max_level", path, 0, 64));
  if (f.has(j, "shade")) job.shade = f.boolean(j, "shade", path);
  if (f.has(j, "overlay")) job.overlay = f.text(j, "overlay", path) == "blocks";
  if (f.has(j, "cull")) job.cull = f.boolean(j, "cull", path);
  if (f.has(j, "views")) job.views = f.count(j, "views", path);
  if (f.has(j, "radix") && !f.text(j, "radix", path).empty()) {
    std::istringstream in(f.text(j, "radix", path));
    std::string k;
    while (std::getline(in, k, ',')) job.radices.push_back(std::atoi(k.c_str()));
  }
  return job;
}

// Aggregate initialisation, in the members' order (volume.h, raycaster.h, parallel_render.h).
LoadOptions RenderJob::loadOptions() const {
  return {form, data, maxLevel > 0 ? maxLevel - 1 : -1, cull, 0, 1, distribution};
}

RenderOptions RenderJob::renderOptions() const {
  RenderOptions r{sampling, stepFactor, earlyTermination, referenceLength, shade, overlay};
  r.threads = ranks > 1 && threads == 0 ? 1 : threads;
  return r;
}

ParallelOptions RenderJob::parallelOptions() const {
  return {compositor, radices, partition, segmentBuffer};
}

}  // namespace amrcast::render
