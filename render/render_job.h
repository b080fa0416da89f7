// A render job, typed (STYLE: options as a struct with defaults, validate() returning a message,
// printed back as a command line): what amrcast-render was asked to do, checked once before any
// work or collective, echoed by -v, stored in the EXR header and in timings.json.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/json_fields.h"
#include "render/compositing/compositing.h"
#include "render/parallel_render.h"
#include "render/partition.h"
#include "render/raycaster.h"
#include "render/segment_exchange.h"
#include "render/volume.h"

namespace amrcast::render {

// The name tables of the job's enums (the others beside their enums: parseCompositor, ...).
Form parseForm(const std::string& name);
const char* toString(Form f);
Sampling parseSampling(const std::string& name);
const char* toString(Sampling s);
DataKind parseDataKind(const std::string& name);
const char* toString(DataKind d);

// --overlay blocks[:LMIN-LMAX] | all, --overlay-color R,G,B,A, --overlay-width W; levels are
// refine levels (1 = root). Throws UsageError naming the option.
Overlay parseOverlay(const std::string& spec, const std::string& color, double width);
std::string overlaySpec(const Overlay& o);  // the --overlay text; "" when off

struct RenderJob {
  std::string dataset, var = "dens", tf = "density";
  // How the transfer function was composed (colormap.h): "" when not given.
  std::string cmap, opacity, scale = "linear", range;
  std::string slice;  // --slice x=V|y=V|z=V: a map; "" for a volume render
  Form form = Form::kAdaptive;
  Sampling sampling = Sampling::kAdaptive;
  DataKind data = DataKind::kQ8;
  double stepFactor = 1.0;
  Integration integration = Integration::kPoint;
  // --target-psnr (dB; 0: none) and what the chosen settings are predicted to reach (target.h).
  double targetPsnr = 0, predictedPsnr = 0, targetProbeSeconds = 0;
  double earlyTermination = 0.99;  // ≥ 1: never
  double referenceLength = 0;      // 0: the finest cell
  int maxLevel = 0;                // 1-based refine level cap; 0: none
  bool shade = false, reference = false, cull = true;
  Overlay overlay;
  int threads = 0;  // 0: all cores (1 per rank under mpirun)
  // Parallel (under mpirun -np ranks).
  int ranks = 1;
  Compositor compositor = Compositor::kBinarySwap;
  std::vector<int> radices;  // radix-k factors; empty: the default
  Distribution distribution = Distribution::kCost;
  Subdomains subdomains = Subdomains::kBalanced;
  ImagePartition partition = ImagePartition::kPixel;
  std::size_t segmentBuffer = 64 * 1024;
  // The scene, as resolved: the first view's camera options and the number of views; the
  // dataset's vertex mode (for the reports).
  std::string camera;
  std::size_t views = 1;
  std::string vertexMode;

  // Every check that needs no data: "" or the message (naming the option). Run once by every
  // rank before any collective, so that a bad job fails everywhere alike.
  std::string validate() const;
  // The options that reproduce this job (amrcast-render …).
  std::string toCommandLine() const;
  // timings.json "settings" and the EXR header's amrcast:settings.
  nlohmann::json toJson() const;
  // Reads what toJson wrote; the fields the reports use are required, the others optional.
  static RenderJob fromJson(const nlohmann::json& j, const JsonFields& f, const std::string& path);

  LoadOptions loadOptions() const;
  RenderOptions renderOptions() const;
  ParallelOptions parallelOptions() const;
};

}  // namespace amrcast::render
