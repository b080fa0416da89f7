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

std::string colorText(const float c[4]) {
  std::ostringstream s;
  for (int i = 0; i < 4; ++i) s << (i ? "," : "") << c[i];
  return s.str();
}

}  // namespace

Overlay parseOverlay(const std::string& spec, const std::string& color, double width) {
  Overlay o;
  if (spec.empty()) return o;
  o.on = true;
  if (spec == "all") {
    o.all = true;
  } else if (spec.rfind("blocks:", 0) == 0) {
    const std::string range = spec.substr(7);
    int lo = 0, hi = 0;
    char dash = 0, extra = 0;
    std::istringstream in(range);
    if (!(in >> lo >> dash >> hi) || dash != '-' || (in >> extra) || lo < 1 || hi < lo)
      throw UsageError("--overlay: '" + spec +
                       "' is not blocks:LMIN-LMAX (refine levels, 1 = root, LMIN <= LMAX)");
    o.minLevel = lo - 1;
    o.maxLevel = hi - 1;
  } else if (spec != "blocks") {
    throw UsageError("--overlay: '" + spec + "' is not blocks, blocks:LMIN-LMAX or all");
  }
  if (!color.empty()) {
    std::istringstream in(color);
    std::string part;
    int n = 0;
    while (std::getline(in, part, ',')) {
      std::size_t used = 0;
      double v = -1;
      try {
        v = std::stod(part, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (n >= 4 || used == 0 || used != part.size() || !(v >= 0 && v <= 1))
        throw UsageError("--overlay-color: '" + color +
                         "' is not R,G,B,A with each in [0, 1] (sRGB colour, opacity)");
      o.color[n++] = static_cast<float>(v);
    }
    if (n != 4)
      throw UsageError("--overlay-color: '" + color +
                       "' is not R,G,B,A with each in [0, 1] (sRGB colour, opacity)");
  }
  if (!(width > 0 && width <= 100))
    throw UsageError("--overlay-width: " + number(width) + " is not in (0, 100] pixels");
  o.width = width;
  return o;
}

std::string overlaySpec(const Overlay& o) {
  if (!o.on) return "";
  if (o.all) return "all";
  if (o.minLevel == 0 && o.maxLevel >= (1 << 20)) return "blocks";
  return "blocks:" + std::to_string(o.minLevel + 1) + "-" + std::to_string(o.maxLevel + 1);
}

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
  if (!(targetPsnr >= 0) || targetPsnr > 150) return "--target-psnr must lie between 1 and 150 dB";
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
                  number(stepFactor) + " --integration " + render::toString(integration) +
                  " --data " + toString(data) + " --tf " + word(tf);
  if (!cmap.empty()) c += " --cmap " + word(cmap);
  if (!opacity.empty()) c += " --opacity " + word(opacity);
  if (scale != "linear") c += " --scale " + word(scale);
  if (!range.empty()) c += " --range " + word(range);
  if (!slice.empty()) c += " --slice " + word(slice);
  if (!camera.empty()) c += " " + camera;
  if (maxLevel > 0) c += " --max-level " + std::to_string(maxLevel);
  c += " --early-termination " + number(earlyTermination);
  if (referenceLength > 0) c += " --reference-length " + number(referenceLength);
  if (shade) c += " --shade";
  if (overlay.on) {
    c += " --overlay " + overlaySpec(overlay) + " --overlay-color " + colorText(overlay.color) +
         " --overlay-width " + number(overlay.width);
  }
  if (!cull) c += " --no-cull";
  if (threads > 0) c += " --threads " + std::to_string(threads);
  if (ranks > 1) {
    c += std::string(" --compositor ") + render::toString(compositor) + " --subdomains " +
         render::toString(subdomains) + " --distribution " + render::toString(distribution) +
         " --image-partition " + render::toString(partition) + " --segment-buffer " +
         std::to_string(segmentBuffer);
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
          {"integration", render::toString(integration)},
          {"target_psnr", targetPsnr},
          {"predicted_psnr", predictedPsnr},
          {"target_probe_s", targetProbeSeconds},
          {"data", toString(data)},
          {"tf", tf},
          {"cmap", cmap},
          {"opacity", opacity},
          {"scale", scale},
          {"range", range},
          {"slice", slice},
          {"camera", camera},
          {"max_level", maxLevel},
          {"early_termination", earlyTermination},
          {"shade", shade},
          {"overlay", overlaySpec(overlay)},
          {"overlay_color", colorText(overlay.color)},
          {"overlay_width", overlay.width},
          {"reference", reference},
          {"cull", cull},
          {"ranks", ranks},
          {"compositor", render::toString(compositor)},
          {"distribution", render::toString(distribution)},
          {"subdomains", render::toString(subdomains)},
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
  if (f.has(j, "integration")) job.integration = named("integration", parseIntegration);
  if (f.has(j, "target_psnr")) job.targetPsnr = f.number(j, "target_psnr", path, 0);
  if (f.has(j, "predicted_psnr")) job.predictedPsnr = f.number(j, "predicted_psnr", path, 0);
  if (f.has(j, "target_probe_s")) job.targetProbeSeconds = f.number(j, "target_probe_s", path, 0);
  for (auto [key, field] : {std::pair{"cmap", &job.cmap}, std::pair{"opacity", &job.opacity},
                            std::pair{"scale", &job.scale}, std::pair{"range", &job.range},
                            std::pair{"slice", &job.slice}}) {
    if (f.has(j, key)) *field = f.text(j, key, path);
  }
  if (f.has(j, "overlay")) {
    try {
      job.overlay = parseOverlay(
          f.text(j, "overlay", path),
          f.has(j, "overlay_color") ? f.text(j, "overlay_color", path) : "",
          f.has(j, "overlay_width") ? f.number(j, "overlay_width", path, 0) : Overlay().width);
    } catch (const UsageError& e) {
      throw f.bad(JsonFields::join(path, "overlay"), e.what());
    }
  }
  if (f.has(j, "cull")) job.cull = f.boolean(j, "cull", path);
  // Records written before --subdomains had equal cells.
  job.subdomains =
      f.has(j, "subdomains") ? named("subdomains", parseSubdomains) : Subdomains::kEqual;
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
  return {form, data, maxLevel > 0 ? maxLevel - 1 : -1, cull, 0, 1, distribution, subdomains};
}

RenderOptions RenderJob::renderOptions() const {
  RenderOptions r{sampling,        stepFactor, integration, earlyTermination,
                  referenceLength, shade,      overlay};
  r.threads = ranks > 1 && threads == 0 ? 1 : threads;
  r.skipEmpty = cull;
  return r;
}

ParallelOptions RenderJob::parallelOptions() const {
  return {compositor, radices, partition, segmentBuffer};
}

}  // namespace amrcast::render
