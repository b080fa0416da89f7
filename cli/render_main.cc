// amrcast-render: volume-renders a dataset folder (adaptive or uniform form) into EXR/PNG, in one
// process or, under mpirun, on P ranks (DESIGN §5–6).
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <future>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

#include "cli/cli_util.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/folder_handle.h"
#include "common/image.h"
#include "common/progress.h"
#include "dataset/manifest.h"
#include "dataset/series.h"
#include "render/colorbar.h"
#include "render/colormap.h"
#include "render/comm/mpi_communicator.h"
#include "render/parallel_render.h"
#include "render/plotfile.h"
#include "render/raycaster.h"
#include "render/render_job.h"
#include "render/run_record.h"
#include "render/slice.h"
#include "render/target.h"
#include "render/volume.h"

namespace {

using namespace amrcast;
using nlohmann::json;

// --integration auto's step factor for a sharp transfer function, when none is given.
constexpr double kSharpStepFactor = 0.5;

struct Options {
  // `folder` is the dataset folder as read: a FolderHandle's path, so that a conversion replacing
  // the folder meanwhile cannot mix its files (docs/conversion.md, "Concurrent use").
  std::string folder;
  std::string dataset, var = "dens", form = "adaptive", sampling = "adaptive", data = "q8", tf,
                       integration = "auto";
  std::string cmap, opacity, scale = "linear", range, slice;
  std::string cameraFile, eye, lookAt, up, size = "512x512", output, png, timings, overlay,
                                           overlayColor, background = "0,0,0";
  double targetPsnr = 0;
  double stepFactor = 1.0, fov = 0, ortho = 0, earlyTermination = 0.99, refLength = 0,
         overlayWidth = 1.5;
  int maxLevel = 0, threads = 0, orbit = 0;
  bool shade = false, reference = false, noCull = false, force = false, verbose = false,
       stepGiven = false, half = false, pngAlpha = false, colorbar = false, axes = false;
  std::set<std::string> given;  // the options on the command line (without dashes)
  // Parallel.
  std::string compositor = "binary-swap", distribution = "cost", partition = "pixel", radix;
  std::string subdomains = "balanced";
  std::string plotfile;  // the FLASH file named in place of a dataset folder
  std::string steps;     // a series' frames, A:B[:S]
  // A series' frame: the series' cell range of the variable and the domain all its steps share
  // the camera over (one picture's scale and view for every frame).
  std::optional<std::pair<double, double>> seriesRange;
  std::optional<Box3> seriesDomain;
  std::size_t segmentBuffer = 64 * 1024;
  std::string maxMemory;
};

// The long names (without dashes) of the options given on the command line.
std::set<std::string> givenOptions(const CLI::App& app) {
  std::set<std::string> given;
  for (const CLI::Option* opt : app.get_options()) {
    if (opt->count() > 0 && !opt->get_lnames().empty()) given.insert(opt->get_lnames().front());
  }
  for (const CLI::App* group : app.get_subcommands([](const CLI::App*) { return true; })) {
    for (const std::string& g : givenOptions(*group)) given.insert(g);
  }
  return given;
}

void addOptions(CLI::App& app, Options& o) {
  app.add_option("dataset", o.dataset,
                 "dataset folder, a series folder (every step a frame), or a FLASH plot file (its "
                 "variable converted for this render into a temporary folder, as amrcast-convert "
                 "would)")
      ->required();
  app.add_option("--var", o.var, "variable to render")->capture_default_str();
  app.add_option("--form", o.form, "adaptive | uniform")
      ->capture_default_str()
      ->check(CLI::IsMember({"adaptive", "uniform"}));
  app.add_option("--sampling", o.sampling, "adaptive | uniform")
      ->capture_default_str()
      ->check(CLI::IsMember({"adaptive", "uniform"}));
  app.add_option("--step-factor", o.stepFactor,
                 "sample step as a fraction of the cell size (0.5 where --integration auto "
                 "pre-integrates a sharp transfer function)")
      ->capture_default_str();
  app.add_option("--target-psnr", o.targetPsnr,
                 "pick the fastest sampling, step factor, integration and data predicted to reach "
                 "this PSNR (dB, against a converged render) on this view, from low-resolution "
                 "probes; prints the choice and its prediction");
  app.add_option("--integration", o.integration,
                 "point (each sample stands for the length around it) | preintegrated (each "
                 "interval between samples integrated over the values it crosses, chords from "
                 "their exact entry to their exact exit) | auto (preintegrated when the "
                 "opacity changes by more than 0.01 between neighbouring 8-bit values, else "
                 "point)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "point", "preintegrated"}));
  app.add_option("--data", o.data, "q8 (8-bit cache) | float (levels.vdb)")
      ->capture_default_str()
      ->check(CLI::IsMember({"q8", "float"}));
  app.add_option("--camera", o.cameraFile,
                 "camera file: eye/look_at/up/fov|ortho/size lines; 'view' lines start each of "
                 "several views (batch: rendered in one run, data read once)");
  app.add_option("--orbit", o.orbit,
                 "batch: N views on the circle the eye sweeps about --up through --look-at; "
                 "outputs are numbered NAME-0000.exr ..., or as a %04d in the name says");
  app.add_option("--eye", o.eye, "eye position X,Y,Z (default: a 3/4 view framing the domain)");
  app.add_option("--look-at", o.lookAt, "point looked at X,Y,Z");
  app.add_option("--up", o.up, "up vector X,Y,Z");
  app.add_option("--fov", o.fov, "vertical field of view in degrees (perspective, default 30)");
  app.add_option("--ortho", o.ortho, "orthographic view of this width");
  app.add_option("--size", o.size, "image size WxH")->capture_default_str();
  app.add_option("--tf", o.tf,
                 "transfer function: a preset, density (Fig. 5, the default) or contrast "
                 "(Fig. 6), spread over --range; or a file of 'value r g b a' lines (FILE:log "
                 "for log10 values)");
  app.add_option("--cmap,--colormap", o.cmap,
                 "colour map: viridis, magma, inferno, plasma, cividis, coolwarm (diverging), "
                 "grey; placed on --range in --scale (opacity from --opacity)");
  app.add_option("--opacity", o.opacity,
                 "opacity per --reference-length: ramp[:A] (0 to A, default 0.02), flat:A, or "
                 "peaks:V1,V2,...[@WIDTH] (tents of height 0.5 at data values, WIDTH a fraction "
                 "of --range, default 0.02); default: the --tf's, else ramp");
  app.add_option("--scale", o.scale,
                 "linear | log: where --cmap, presets and --opacity sit (default: log for a "
                 "variable converted with --quantize log, else linear)")
      ->capture_default_str()
      ->check(CLI::IsMember({"linear", "log"}));
  app.add_option("--range", o.range,
                 "LO,HI data values the map and presets span (default: the variable's cell "
                 "range)");
  app.add_option("--slice", o.slice,
                 "x=V | y=V | z=V: a map of the field on that plane instead of a volume render "
                 "(the transfer function's colours, opaque; the EXR keeps the values; only the "
                 "cut blocks are loaded)");
  app.add_option("--reference-length", o.refLength,
                 "opacity is given per this length (default: finest cell)");
  app.add_flag("--shade", o.shade, "shade with the analytic trilinear gradient");
  app.add_option("--overlay", o.overlay,
                 "draw block edges: blocks (the blocks the transfer function shows), "
                 "blocks:LMIN-LMAX (those refine levels), all (every block)");
  app.add_option("--overlay-color", o.overlayColor,
                 "overlay colour and opacity R,G,B,A in [0,1] (default 0.85,0.85,0.85,0.8)");
  app.add_option("--overlay-width", o.overlayWidth, "overlay line width in pixels")
      ->capture_default_str();
  app.add_option("--max-level", o.maxLevel,
                 "finest refine level to use (1 = root; parents stand in below)");
  app.add_option("--early-termination", o.earlyTermination, "stop rays at this opacity (1: never)")
      ->capture_default_str();
  app.add_flag("--reference", o.reference,
               "the reference renderer: float data, uniform step 0.1 (or --step-factor), point "
               "integration, no early "
               "termination");
  app.add_flag("--no-cull", o.noCull,
               "load every block and sample every cell of it (for checking that culling and "
               "empty-space skipping are exact)");
  app.add_option("-o,--output", o.output,
                 "image to write: NAME.exr (linear light, float RGBA) or NAME.png (8-bit sRGB); "
                 "a %d or %04d in the name is the view's (a series': the step's) number")
      ->required();
  app.add_flag("--half", o.half,
               "write the EXR with 16-bit half-float channels (half the size; ~3 significant "
               "digits)");
  app.add_option("--png", o.png, "also write a PNG beside the EXR");
  app.add_option("--background", o.background, "PNG background R,G,B, sRGB display values in [0,1]")
      ->capture_default_str();
  app.add_flag("--png-alpha", o.pngAlpha, "keep the alpha channel in the PNG (no background)");
  app.add_flag("--colorbar", o.colorbar,
               "add a colour bar to the PNG: the variable, its range and ticks in --scale");
  app.add_flag("--axes,!--no-axes", o.axes,
               "maps only: add axes with ticks to the PNG, named by the dataset's coordinates "
               "(x, y; r, z when cylindrical; r, phi when polar; r, theta when spherical). A map "
               "in a non-Cartesian geometry has them unless --no-axes");
  app.add_option("--timings", o.timings, "write timings and block counts (per rank) as JSON");
  app.add_option("--steps", o.steps,
                 "a series folder: render steps A to B (inclusive, positions in series.json), "
                 "every S-th: A, A:B or A:B:S (default: all); frames are numbered by step, "
                 "f-0000.exr");
  app.add_option("--max-memory", o.maxMemory,
                 "refuse a render needing more memory per rank (e.g. 4G; default: half of RAM)");
  app.add_option("--threads", o.threads,
                 "worker threads (default: all cores; 1 per rank under mpirun)");
  app.add_flag("--force", o.force, "replace existing outputs");
  app.add_flag("-v,--verbose", o.verbose,
               "print the settings, block counts and (under mpirun) the per-rank table");
  auto* par = app.add_option_group("parallel", "under mpirun -np P");
  par->add_option("--compositor", o.compositor, "uniform form: binary-swap | radix-k | direct-send")
      ->capture_default_str()
      ->check(CLI::IsMember({"binary-swap", "radix-k", "direct-send"}));
  par->add_option("--subdomains", o.subdomains,
                  "uniform form: balanced (equal shares of the tiles shown) | equal (equal "
                  "cells, the paper's)")
      ->capture_default_str()
      ->check(CLI::IsMember({"balanced", "equal"}));
  par->add_option("--distribution", o.distribution,
                  "adaptive form: cost (Morton ranges balanced by projected area) | round-robin "
                  "(the paper's) | morton")
      ->capture_default_str()
      ->check(CLI::IsMember({"cost", "round-robin", "morton"}));
  par->add_option("--image-partition", o.partition,
                  "adaptive form: pixel | scanline | tile ownership")
      ->capture_default_str()
      ->check(CLI::IsMember({"pixel", "scanline", "tile"}));
  par->add_option("--segment-buffer", o.segmentBuffer,
                  "bytes buffered per destination (0: one message per segment)")
      ->capture_default_str();
  par->add_option("--radix", o.radix,
                  "radix-k factors K[,K...] (powers of two; default 4s then 2)");
}

Vec3 parseVec(const std::string& s, const std::string& option) {
  Vec3 v;
  char c1 = 0, c2 = 0;
  std::istringstream in(s);
  if (!(in >> v.x >> c1 >> v.y >> c2 >> v.z) || c1 != ',' || c2 != ',')
    throw UsageError(option + ": '" + s + "' is not X,Y,Z");
  return v;
}

// A view number written as ffmpeg reads frames, "%d" or "%0Nd", in a path's file name: the
// match, or none.
std::optional<std::smatch> numberField(const std::string& path) {
  static const std::regex field("%(0([1-9][0-9]?))?d");
  const std::size_t slash = path.rfind('/');
  std::smatch m;
  if (!std::regex_search(path.begin() + (slash == std::string::npos ? 0 : slash + 1), path.end(), m,
                         field))
    return std::nullopt;
  return m;
}

// NAME_%04d.ext → NAME_0007.ext for view 7 (of any number of views); else NAME.ext →
// NAME-0007.ext for view 7 of a batch, and unchanged for a single view.
std::string numbered(const std::string& path, std::size_t view, std::size_t views) {
  if (const std::optional<std::smatch> m = numberField(path)) {
    char n[128];  // widths up to 99
    std::snprintf(n, sizeof n, "%0*zu", (*m)[2].matched ? std::stoi((*m)[2].str()) : 0, view);
    return std::string(path.begin(), (*m)[0].first) + n + std::string((*m)[0].second, path.end());
  }
  if (path.empty() || views == 1) return path;
  char n[32];
  std::snprintf(n, sizeof n, "-%04zu", view);
  const std::size_t slash = path.rfind('/');
  const std::size_t dot = path.rfind('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + n;
  return path.substr(0, dot) + n + path.substr(dot);
}

// The PNG background in linear light, from sRGB display values.
// The PNG background: linear light for compositing, 8-bit display values for the colour bar.
struct Background {
  float linear[3];
  unsigned char display[3];
};
Background background(const Options& o) {
  const Vec3 bg = parseVec(o.background, "--background");
  Background b{};
  for (int c = 0; c < 3; ++c) {
    if (!(bg[c] >= 0 && bg[c] <= 1))
      throw UsageError("--background: '" + o.background +
                       "' must be R,G,B with each in [0,1] (sRGB display values, not 0-255)");
    b.linear[c] = render::srgbToLinear(static_cast<float>(bg[c]));
    b.display[c] = static_cast<unsigned char>(std::lround(bg[c] * 255));
  }
  return b;
}

// What an output path writes, by its extension.
enum class ImageKind { kExr, kPng };
ImageKind imageKind(const std::string& path, const std::string& option) {
  const std::size_t slash = path.rfind('/'), dot = path.rfind('.');
  std::string ext = dot == std::string::npos || (slash != std::string::npos && dot < slash)
                        ? ""
                        : path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == "exr") return ImageKind::kExr;
  if (ext == "png") return ImageKind::kPng;
  throw UsageError(option + ": '" + path +
                   "' has no known image extension (amrcast-render writes NAME.exr or NAME.png)");
}

// Options that would change nothing in the mode chosen are refused, with the reason.
// A 2D dataset (twoD) is drawn as a map of its plane, like a --slice of a 3D one.
void refuseIneffective(const Options& o, bool underMpi, bool twoD) {
  auto has = [&](const char* name) { return o.given.count(name) > 0; };
  auto refuse = [](const std::string& option, const std::string& why) {
    throw UsageError(option + ": has no effect " + why);
  };
  const bool uniform = o.form == "uniform";
  if (twoD && !o.slice.empty()) {
    throw UsageError("--slice: " + (o.plotfile.empty() ? o.dataset : o.plotfile) +
                     " is a 2D dataset, drawn as a map of its plane without --slice");
  }
  if (has("axes") && o.slice.empty() && !twoD)
    refuse("--axes", "on a volume render (it labels maps: a 2D dataset, or --slice)");
  if (!o.slice.empty() || twoD) {
    const std::string why = twoD ? "on a 2D dataset (a map, not a volume render)"
                                 : "with --slice (a map, not a volume render)";
    for (const char* p : {"eye", "look-at", "up", "fov", "ortho", "orbit", "camera", "shade",
                          "sampling", "step-factor", "integration", "early-termination",
                          "reference-length", "reference", "no-cull"}) {
      if (has(p)) refuse(std::string("--") + p, why);
    }
    if (underMpi)
      throw UsageError(std::string(twoD ? "a 2D dataset: " : "--slice: ") +
                       "maps are drawn in one process, not under mpirun");
  }
  if (has("fov") && has("ortho")) refuse("--fov", "with --ortho (an orthographic view)");
  if (has("orbit") && o.orbit == 0) throw UsageError("--orbit must lie between 1 and 100000");
  for (const char* p :
       {"compositor", "radix", "subdomains", "distribution", "image-partition", "segment-buffer"}) {
    if (has(p) && !underMpi) refuse(std::string("--") + p, "in one process (only under mpirun)");
  }
  if (has("subdomains") && !uniform)
    refuse("--subdomains",
           "on the adaptive form, whose blocks are dealt by --distribution; it splits the "
           "uniform form");
  if (has("subdomains") && o.subdomains == "balanced" && (o.data == "float" || o.reference))
    refuse("--subdomains balanced",
           "with float data, whose uniform mesh is read in subdomains of equal cells");
  for (const char* p : {"compositor", "radix"}) {
    if (has(p) && !uniform)
      refuse(std::string("--") + p,
             "on the adaptive form, whose ray segments go to the pixels' owners "
             "(--image-partition); it composites the uniform form's subdomains");
  }
  for (const char* p : {"distribution", "image-partition", "segment-buffer"}) {
    if (has(p) && uniform)
      refuse(std::string("--") + p,
             "on the uniform form, which is split into k-d subdomains (see --compositor)");
  }
  if (has("radix") && o.compositor != "radix-k") refuse("--radix", "without --compositor radix-k");
  if (has("target-psnr")) {
    for (const char* p : {"data", "sampling", "integration", "early-termination", "step-factor",
                          "reference", "max-level"})
      if (has(p)) refuse(std::string("--") + p, "with --target-psnr, which chooses it");
    if (underMpi) throw UsageError("--target-psnr: probes in one process, not under mpirun");
    if (!(o.targetPsnr >= 1)) throw UsageError("--target-psnr must lie between 1 and 150 dB");
  }
  if (o.reference) {
    for (const char* p : {"data", "sampling", "integration", "early-termination"})
      if (has(p)) refuse(std::string("--") + p, "with --reference, which sets it");
  }
  for (const auto& [name, path] :
       {std::pair<const char*, const std::string&>{"-o", o.output}, {"--png", o.png}}) {
    const std::optional<std::smatch> m = numberField(path);
    if (m && numberField(std::string((*m)[0].second, path.end())))
      throw UsageError(std::string(name) + ": '" + path + "' holds more than one view number");
  }
  if (numberField(o.timings))
    throw UsageError("--timings: '" + o.timings +
                     "': a batch writes one timings file, so its name takes no view number (a "
                     "series numbers them by step)");
  const ImageKind main = imageKind(o.output, "-o");
  if (!o.png.empty()) {
    if (imageKind(o.png, "--png") != ImageKind::kPng)
      throw UsageError("--png: '" + o.png + "' must end in .png");
    if (main == ImageKind::kPng) refuse("--png", "when -o already writes a PNG");
  }
  const bool pngOut = !o.png.empty() || main == ImageKind::kPng;
  if (has("half") && main != ImageKind::kExr)
    refuse("--half", "without an EXR output (-o NAME.exr)");
  for (const char* p : {"background", "png-alpha", "colorbar", "axes"}) {
    if (has(p) && !pngOut) refuse(std::string("--") + p, "without a PNG output");
  }
  if (has("background") && o.pngAlpha) refuse("--background", "with --png-alpha");
  for (const char* p : {"overlay-color", "overlay-width"}) {
    if (has(p) && o.overlay.empty()) refuse(std::string("--") + p, "without --overlay");
  }
  const bool tfFile = !o.tf.empty() && !render::TransferFunction::isPreset(o.tf);
  if (has("range") && tfFile && o.cmap.empty() && o.opacity.empty())
    refuse("--range", "on a transfer-function file, whose values are data values");
}

struct Scene {
  dataset::Manifest manifest;
  std::vector<render::Camera> views;
  render::TransferFunction tf;
  render::RenderJob job;
  std::string command;
  std::string varName;
  double cellMin = 0, cellMax = 0;      // of the variable
  double rangeLo = 0, rangeHi = 0;      // what the transfer function spans (the colour bar's)
  std::optional<render::MapAxes> axes;  // a map's coordinates (drawn with --axes)
};

// The command line's strings as a typed job, checked once (every rank alike).
render::RenderJob makeJob(const Options& o, int ranks) {
  render::RenderJob j;
  j.dataset = o.plotfile.empty() ? o.dataset : o.plotfile;
  j.var = o.var;
  j.tf = o.tf.empty() ? "density" : o.tf;
  j.cmap = o.cmap;
  j.opacity = o.opacity;
  j.scale = o.scale;
  j.range = o.range;
  j.slice = o.slice;
  j.form = render::parseForm(o.form);
  j.sampling = render::parseSampling(o.sampling);
  j.data = render::parseDataKind(o.data);
  j.stepFactor = o.stepFactor;
  // auto is resolved once the transfer function is known (prepare).
  j.targetPsnr = o.targetPsnr;
  j.integration = o.integration == "auto" ? render::Integration::kPoint
                                          : render::parseIntegration(o.integration);
  j.earlyTermination = o.earlyTermination;
  j.referenceLength = o.refLength;
  j.maxLevel = o.maxLevel;
  j.shade = o.shade;
  j.overlay = render::parseOverlay(o.overlay, o.overlayColor, o.overlayWidth);
  j.reference = o.reference;
  j.cull = !o.noCull;
  j.threads = o.threads;
  j.ranks = ranks;
  j.compositor = render::parseCompositor(o.compositor);
  j.distribution = render::parseDistribution(o.distribution);
  // Float data's uniform mesh is read as one lattice, split into equal cells (what is recorded).
  j.subdomains = j.data == render::DataKind::kFloat ? render::Subdomains::kEqual
                                                    : render::parseSubdomains(o.subdomains);
  j.partition = render::parseImagePartition(o.partition);
  j.segmentBuffer = o.segmentBuffer;
  if (!o.radix.empty()) {
    std::istringstream in(o.radix);
    std::string k;
    while (std::getline(in, k, ',')) {
      if (k.empty() || k.find_first_not_of("0123456789") != std::string::npos || k.size() > 6) {
        throw UsageError("--radix: '" + o.radix + "' is not K[,K...]");
      }
      j.radices.push_back(std::stoi(k));
    }
  }
  const std::string problem = j.validate();
  if (!problem.empty()) throw UsageError(problem);
  return j;
}

// Memory, refused before anything is allocated: images (the final one, a partial one per rank),
// segment buffers, and the bricks this rank may load.
void checkMemory(const Options& o, const dataset::Manifest& m, const render::Camera& cam,
                 int ranks) {
  const std::uint64_t limit =
      o.maxMemory.empty() ? physicalMemory() / 2 : parseSize(o.maxMemory, "--max-memory");
  const double pixels = static_cast<double>(cam.width) * cam.height;
  double need = pixels * 16 * (ranks > 1 ? 2 : 1) + static_cast<double>(o.segmentBuffer) * ranks;
  const double brick =
      static_cast<double>((m.blockSize.i + 1) * (m.blockSize.j + 1) * (m.blockSize.k + 1));
  const double lattice =
      static_cast<double>(m.uniformLattice.i) * m.uniformLattice.j * m.uniformLattice.k;
  const double perValue = o.data == "float" ? 4.0 : 1.0;
  need += (o.form == "uniform" ? lattice / ranks : brick * static_cast<double>(m.blocks) / ranks) *
          perValue * (o.data == "float" ? 2.0 : 1.0);
  if (limit && need > static_cast<double>(limit)) {
    throw UsageError("--max-memory: this render needs about " + formatBytes(need) + " per rank (" +
                     std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                     " image), more than the limit of " + formatBytes(static_cast<double>(limit)));
  }
}

Scene prepare(Options& o, int argc, char** argv, int ranks, bool underMpi) {
  Scene s;
  s.manifest = dataset::readManifest(o.folder);
  refuseIneffective(o, underMpi, s.manifest.dims == 2);
  if (o.reference) {
    o.data = "float";
    o.sampling = "uniform";
    o.integration = "point";
    o.earlyTermination = 1.0;
    if (!o.stepGiven) o.stepFactor = 0.1;
  }
  if (!o.timings.empty() && !o.force && access(o.timings.c_str(), F_OK) == 0)
    throw UsageError(o.timings + ": exists (use --force to replace it)");
  const dataset::Manifest& m = s.manifest;
  render::Camera cam = render::Camera::frame(o.seriesDomain ? *o.seriesDomain : m.domain, 512, 512);
  Index3 sz = cli::parseTriple(o.size, "--size");
  if (o.size.find('x') == o.size.rfind('x')) sz.k = 1;
  if (sz.i < 1 || sz.j < 1 || sz.i > 100000 || sz.j > 100000)
    throw UsageError("--size: '" + o.size + "' must be WxH with 1..100000");
  cam.width = static_cast<int>(sz.i);
  cam.height = static_cast<int>(sz.j);
  std::vector<render::Camera> views{cam};
  if (!o.cameraFile.empty()) views = render::Camera::loadViews(o.cameraFile, cam);
  for (render::Camera& c : views) {
    if (!o.eye.empty()) c.eye = parseVec(o.eye, "--eye");
    if (!o.lookAt.empty()) c.lookAt = parseVec(o.lookAt, "--look-at");
    if (!o.up.empty()) c.up = parseVec(o.up, "--up");
    // Given, they are checked with the camera (a --fov 0 or --ortho -1 is refused, not ignored).
    if (o.given.count("fov")) c.fovDeg = o.fov, c.ortho = false;
    if (o.given.count("ortho")) c.orthoWidth = o.ortho, c.ortho = true;
    c.validate();
  }
  if (o.orbit != 0 || o.given.count("orbit")) {
    if (o.orbit < 1 || o.orbit > 100000) throw UsageError("--orbit must lie between 1 and 100000");
    if (views.size() > 1)
      throw UsageError("--orbit: " + o.cameraFile + " already holds several views");
    views = render::Camera::orbit(views.front(), o.orbit);
    for (const render::Camera& c : views) c.validate();
  }
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (views[v].width != views[0].width || views[v].height != views[0].height)
      throw UsageError("--camera: " + o.cameraFile + ": every view must have the same size");
  }
  for (const std::string& out : {o.output, o.png, o.timings}) {
    // A missing folder is found before the render, not after it.
    const std::size_t slash = out.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : out.substr(0, slash + 1);
    if (!out.empty() && access(dir.c_str(), W_OK) != 0)
      throw UsageError(out + ": cannot write into " + dir + " (" + std::strerror(errno) + ")");
  }
  for (const std::string& out : {o.output, o.png}) {
    for (std::size_t v = 0; v < views.size() && !out.empty(); ++v) {
      const std::string name = numbered(out, v, views.size());
      if (!o.force && access(name.c_str(), F_OK) == 0)
        throw UsageError(name + ": exists (use --force to replace it)");
    }
  }
  cam = views.front();
  s.views = views;
  const dataset::ManifestVariable* mv = m.variable(o.var);
  if (!mv) {
    std::string names;
    for (const dataset::ManifestVariable& v : m.variables)
      names += (names.empty() ? "" : ", ") + v.name;
    throw UsageError("--var: " + (o.plotfile.empty() ? o.dataset : o.plotfile) +
                     " has no variable '" + o.var + "' (it has: " + names + ")");
  }
  // A variable quantized on a log scale is coloured on one unless --scale says otherwise.
  if (!o.given.count("scale") && mv->mapping == "log" && mv->cellMin > 0) o.scale = "log";
  render::TransferFunctionSpec spec{o.tf, o.cmap, o.opacity, o.scale, std::nullopt};
  if (!o.range.empty()) {
    double lo = 0, hi = 0;
    char comma = 0, extra = 0;
    std::istringstream in(o.range);
    if (!(in >> lo >> comma >> hi) || comma != ',' || (in >> extra))
      throw UsageError("--range: '" + o.range + "' is not LO,HI");
    spec.range = std::pair{lo, hi};
  }
  s.varName = o.var;
  s.cellMin = o.seriesRange ? o.seriesRange->first : mv->cellMin;
  s.cellMax = o.seriesRange ? o.seriesRange->second : mv->cellMax;
  s.tf = render::buildTransferFunction(spec, o.var, s.cellMin, s.cellMax);
  background(o);  // checked before the render
  if (spec.range) {
    std::tie(s.rangeLo, s.rangeHi) = *spec.range;
  } else if (o.colorbar && !o.tf.empty() && !render::TransferFunction::isPreset(o.tf) &&
             o.cmap.empty() && o.opacity.empty()) {
    // A file's own span.
    s.rangeLo = s.tf.fromScale(s.tf.points().front().value);
    s.rangeHi = s.tf.fromScale(s.tf.points().back().value);
  } else {
    s.rangeLo = s.cellMin;
    s.rangeHi = s.cellMax;
  }
  if (o.colorbar && !(s.rangeHi > s.rangeLo))
    throw UsageError("--colorbar: the range [" + std::to_string(s.rangeLo) + ", " +
                     std::to_string(s.rangeHi) + "] is empty (give --range LO,HI)");
  s.job = makeJob(o, ranks);
  if (o.integration == "auto") {
    const dataset::Quantizer q = dataset::Quantizer::make(
        mv->mapping == "log" ? dataset::Mapping::kLog : dataset::Mapping::kLinear, mv->quantMin,
        mv->quantMax, mv->quantFloor);
    // A sharp transfer function: pre-integrated at step 0.5 unless a step is given, which on
    // the bow shock's two 2%-wide peaks reaches 40 dB where step 1 reaches 34.5
    // (docs/rendering.md).
    if (render::sharpOpacity(s.tf, q)) {
      s.job.integration = render::Integration::kPreintegrated;
      if (!o.stepGiven) s.job.stepFactor = kSharpStepFactor;
    }
  }
  if ((o.maxLevel != 0 || o.given.count("max-level")) &&
      (o.maxLevel < 1 || o.maxLevel > m.levels)) {
    throw UsageError("--max-level must lie between 1 and " + std::to_string(m.levels) +
                     " (the refine levels)");
  }
  if (s.job.maxLevel == 0) s.job.maxLevel = m.levels;  // levels count from 1 everywhere
  s.job.camera = cam.describe();
  s.job.views = views.size();
  s.job.vertexMode = m.vertexMode;
  checkMemory(o, m, cam, ranks);
  s.command = "amrcast-render";
  for (int i = 1; i < argc; ++i) s.command += std::string(" ") + argv[i];
  return s;
}

// Warnings that save a wasted render (the picture would be empty, opaque or miss the data).
std::vector<std::string> warnings(const Options& o, const Scene& s) {
  std::vector<std::string> w;
  const render::TransferFunction& tf = s.tf;
  std::ostringstream range;
  range << "the cell range of '" << s.varName << "', [" << s.cellMin << ", " << s.cellMax << "]";
  const std::vector<render::ControlPoint>& pts = tf.points();
  const double first = tf.fromScale(pts.front().value), last = tf.fromScale(pts.back().value);
  const dataset::Manifest& m = s.manifest;
  if (last < s.cellMin || first > s.cellMax) {
    std::ostringstream msg;
    msg << "the transfer function's points span [" << first << ", " << last << "], outside "
        << range.str() << ": every sample takes its end colour (see --range)";
    w.push_back(msg.str());
  }
  if (tf.maxOpacity(s.cellMin, s.cellMax) <= 0) {
    w.push_back("the transfer function is transparent over " + range.str() +
                ": the image will be empty");
  } else {
    // Opaque: even the least opacity on the data range stops every ray within the domain's
    // thinnest extent.
    const Vec3 ext = m.domain.hi - m.domain.lo;
    double finest = 0;
    for (int a = 0; a < 3; ++a) {
      if (m.uniformLattice[a] > 1) {
        const double h = ext[a] / static_cast<double>(m.uniformLattice[a] - 1);
        finest = finest > 0 ? std::min(finest, h) : h;
      }
    }
    const double ref = o.refLength > 0 ? o.refLength : finest;
    const double thinnest = std::min({ext.x, ext.y, ext.z});
    const double amin = std::min(1.0, static_cast<double>(tf.minOpacity(s.cellMin, s.cellMax)));
    if (ref > 0 && amin > 0 &&
        1 - std::pow(1.0 - amin, thinnest / ref) >= std::min(0.99, o.earlyTermination))
      w.push_back("the transfer function is opaque over " + range.str() +
                  ": only the domain's outer faces will show (lower --opacity)");
  }
  for (std::size_t v = 0; v < s.views.size(); ++v) {
    const render::Camera& c = s.views[v];
    const bool inside = c.eye.x >= m.domain.lo.x && c.eye.x <= m.domain.hi.x &&
                        c.eye.y >= m.domain.lo.y && c.eye.y <= m.domain.hi.y &&
                        c.eye.z >= m.domain.lo.z && c.eye.z <= m.domain.hi.z;
    double x0, y0, x1, y1;
    const int front = c.screenBounds(m.domain, &x0, &y0, &x1, &y1);
    const bool outside = x1 < 0 || y1 < 0 || x0 > c.width || y0 > c.height;
    if (!inside && (front == 0 || (front == 8 && outside))) {
      w.push_back((s.views.size() > 1 ? "view " + std::to_string(v) + ": " : std::string()) +
                  "the view misses the domain (check --eye, --look-at and --up)");
    }
  }
  return w;
}

void printWarnings(const std::vector<std::string>& w) {
  for (const std::string& line : w)
    std::fprintf(stderr, "amrcast-render: warning: %s\n", line.c_str());
}

// One view's record in timings.json: its outputs, camera and per-rank timings.
render::ViewRecord viewRecord(const Options& o, const Scene& s, std::size_t v,
                              std::vector<render::RankTimings> ranks) {
  render::ViewRecord r;
  const render::Camera& c = s.views[v];
  r.view = static_cast<int>(v);
  r.output = numbered(o.output, v, s.views.size());
  r.png = numbered(o.png, v, s.views.size());
  r.camera = c.describe();
  r.cameraText = c.toText();
  r.ranks = std::move(ranks);
  r.summarize();
  return r;
}

// A view's images (the EXR and/or PNG) into `out`, committed by the caller with the rest.
void writeImages(const Options& o, const Scene& s, std::size_t v, const Image& img,
                 AtomicFileSet& out) {
  const std::string main = numbered(o.output, v, s.views.size());
  std::string png = numbered(o.png, v, s.views.size());
  if (imageKind(o.output, "-o") == ImageKind::kExr) {
    std::map<std::string, std::string> attributes = {{"amrcast:command", s.command},
                                                     {"amrcast:settings", s.job.toJson().dump()},
                                                     {"amrcast:camera", s.views[v].describe()},
                                                     {"amrcast:transfer_function", s.tf.toText()}};
    if (s.axes) {
      // A map: its coordinates, left to right and bottom to top.
      std::ostringstream a;
      a.precision(17);
      a << s.axes->uName << " " << s.axes->u0 << " " << s.axes->u1 << "; " << s.axes->vName << " "
        << s.axes->v0 << " " << s.axes->v1;
      attributes["amrcast:map_axes"] = a.str();
    }
    writeExr(out.add(main, ".exr"), img, attributes, o.half);
  } else {
    png = main;
  }
  if (!png.empty()) {
    const Background bg = background(o);
    Image8 display = toDisplay(img, bg.linear, o.pngAlpha);
    if (o.axes) display = render::addAxes(display, *s.axes, bg.display);
    if (o.colorbar)
      display = render::addColorbar(display, s.tf, s.rangeLo, s.rangeHi, s.varName, bg.display);
    writePng(out.add(png, ".png"), display);
  }
}

// timings.json: the run (command, settings, dataset geometry, the visible blocks the scaling
// model redistributes), then one record per view.
std::string timingsText(const Scene& s, const render::Volume& vol, const render::LoadStats& ls,
                        std::uint64_t bytesRead, std::vector<render::ViewRecord> views) {
  const dataset::Manifest& m = s.manifest;
  render::RunRecord run;
  run.command = s.command;
  run.settings = s.job;
  run.blocks = ls;
  run.bytesRead = bytesRead;
  run.loadSeconds = ls.seconds;
  // Cells of the uniform mesh (the manifest counts its vertices).
  const Index3 lattice = vol.form == render::Form::kUniform
                             ? vol.uniformCells
                             : Index3{m.uniformLattice.i - 1, m.uniformLattice.j - 1,
                                      std::max<std::int64_t>(1, m.uniformLattice.k - 1)};
  run.dataset = {m.domain, m.levels, m.blocks, m.blockSize, lattice, vol.finestCell, m.vertexMode};
  if (vol.form == render::Form::kAdaptive) {
    for (std::size_t i = 0; i < vol.blocks.size(); ++i) {
      const render::VolumeBlock& b = vol.blocks[i];
      if (b.visible) run.visible.push_back({static_cast<int>(i), b.level, b.coord, b.box});
    }
  }
  run.views = std::move(views);
  return run.toText();
}

void writeTimings(const Options& o, const Scene& s, const render::Volume& vol,
                  const render::LoadStats& ls, std::uint64_t bytesRead,
                  std::vector<render::ViewRecord> views, AtomicFileSet& out) {
  if (o.timings.empty()) return;
  writeTextFile(out.add(o.timings), timingsText(s, vol, ls, bytesRead, std::move(views)));
}

const char* kAbout =
    "Volume-renders a dataset folder written by amrcast-convert, or a FLASH plot file directly,\n"
    "or every step of a series folder as numbered frames (--steps). A 2D dataset, or --slice\n"
    "of a 3D one, is drawn as a map of the field (--axes labels its coordinates).\n"
    "Forms: adaptive (the AMR blocks, from <var>.q8 or levels.vdb) or uniform (the uniform mesh,\n"
    "from uniform-<var>.q8 or .vdb). Sampling: uniform (one step, the finest cell x factor) or\n"
    "adaptive (each level's cell x factor). Only what the scene needs is loaded: that variable,\n"
    "blocks down to --max-level, inside the view, and visible under the transfer function.\n"
    "Under mpirun -np P the uniform form is split into k-d subdomains composited by\n"
    "--compositor; the adaptive form's blocks are dealt by --distribution and their ray segments\n"
    "sent to the pixels' owners (--image-partition), buffered by --segment-buffer.";

// --slice: a map of the field on a plane, drawn from the cut blocks only; a 2D dataset: the map
// of its one layer.
int sliceMain(Options& o, Scene& s) {
  const bool twoD = s.manifest.dims == 2;
  render::Slice slice;
  if (twoD) {
    slice.value = s.manifest.domain.lo.z;
  } else {
    slice = render::parseSlice(o.slice);
  }
  render::Camera& view = s.views.front();
  if (!o.given.count("size")) {
    std::tie(view.width, view.height) = render::sliceSize(s.manifest.domain, slice, view.width);
  }
  {
    const std::array<std::string, 3> names = dataset::coordinateNames(s.manifest.geometry);
    const Box3& d = s.manifest.domain;
    const int u = slice.u(), v = slice.v();
    s.axes = render::MapAxes{names[u], names[v], d.lo[u], d.hi[u], d.lo[v], d.hi[v]};
    // A map in r, z (or r, phi ...) is labelled unless asked not to be: unlabelled, it reads as
    // x, y.
    if (s.manifest.geometry != "cartesian" && !o.given.count("axes")) o.axes = true;
  }
  render::LoadOptions lo = s.job.loadOptions();
  lo.sliceAxis = slice.axis;
  lo.sliceValue = slice.value;
  render::LoadStats ls;
  const render::Volume vol = render::loadVolume(o.folder, o.var, lo, s.tf, s.views, &ls);
  const double cpu0 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
  render::SliceStats ss;
  const Image img =
      render::renderSlice(vol, slice, view.width, view.height, s.tf, o.var, s.job.overlay, &ss);
  render::RankTimings t;
  t.cpuSeconds = static_cast<double>(std::clock()) / CLOCKS_PER_SEC - cpu0;
  t.loadSeconds = ls.seconds;
  t.renderSeconds = t.totalSeconds = ss.seconds;
  t.samples = ss.pixels;
  t.bytesRead = ls.bytesRead;
  t.blocksHeld = ls.loaded;
  AtomicFileSet pending;
  writeImages(o, s, 0, img, pending);
  writeTimings(o, s, vol, ls, ls.bytesRead, {viewRecord(o, s, 0, {t})}, pending);
  pending.commitAll();
  if (o.verbose) {
    std::fprintf(stderr,
                 "%s%s: %dx%d, %lld of %lld blocks loaded (the cut ones), %llu pixels, "
                 "%.3f s\n",
                 twoD ? "map" : "slice ", o.slice.c_str(), view.width, view.height,
                 static_cast<long long>(ls.loaded), static_cast<long long>(ls.blocks),
                 static_cast<unsigned long long>(ss.pixels), ss.seconds);
  }
  return 0;
}

// --target-psnr: the probes' choice replaces the job's sampling settings, and is printed; the
// volume it was probed on is the render's.
void chooseForTarget(const Options& o, Scene& s, render::ProbedVolume* probed) {
  const render::TargetChoice c =
      render::chooseForTarget(o.folder, o.var, s.job.loadOptions(), s.tf, s.views,
                              s.job.renderOptions(), o.targetPsnr, probed);
  s.job.sampling = c.sampling;
  s.job.stepFactor = c.stepFactor;
  s.job.integration = c.integration;
  s.job.data = c.data;
  s.job.earlyTermination = c.earlyTermination;
  s.job.predictedPsnr = c.predictedPsnr;
  s.job.targetProbeSeconds = c.probeSeconds;
  std::fprintf(stderr,
               "amrcast-render: --target-psnr %g: %s; predicted %.1f dB (%d probes, %.3f s; the "
               "8-bit cache's error %s at %.1f dB)\n",
               o.targetPsnr, c.describe().c_str(), c.predictedPsnr, c.probes, c.probeSeconds,
               c.cacheMeasured ? "measured" : "estimated", c.cacheErrorDb);
}

// A batch's images (or a series' frames) written on a thread of their own while the next view
// renders (a 512² EXR takes about 7 ms to write here, on one core). One write at a time: submit
// waits for the one before. A failed write's error comes out of the next submit or of finish():
// rethrown, so that a batch stops there with every view before it written whole; or, given
// `onError`, handed to it with the failed write's `what` (a series reports the frame and goes on).
class ViewWriter {
 public:
  using ErrorHandler = std::function<void(const std::string& what, const std::exception& e)>;
  ViewWriter() = default;
  explicit ViewWriter(ErrorHandler onError) : onError_(std::move(onError)) {}

  void submit(std::function<void()> write, std::string what = {}) {
    finish();
    what_ = std::move(what);
    pending_ = std::async(std::launch::async, std::move(write));
  }
  void finish() {
    if (!pending_.valid()) return;
    if (!onError_) return pending_.get();
    try {
      pending_.get();
    } catch (const std::exception& e) {
      onError_(what_, e);
    }
  }

 private:
  ErrorHandler onError_;
  std::string what_;           // the pending write's, for onError_
  std::future<void> pending_;  // its destructor waits for the write
};

// One dataset folder in one process: its views, images and timings. With `frames` (a series'
// frame, one view), its outputs are handed to that writer as one write, named `frame`, and
// written while the next frame loads and renders.
int renderOne(Options& o, int argc, char** argv, ViewWriter* frames = nullptr,
              const std::string& frame = {}) {
  const render::ThreadPoolWarmUp warmUp(o.threads);
  // Shared with a frame's write, which may outlive this call.
  const auto scene = std::make_shared<Scene>(prepare(o, argc, argv, 1, false));
  Scene& s = *scene;
  if (!o.slice.empty() || s.manifest.dims == 2) return sliceMain(o, s);
  render::ProbedVolume probed;
  if (o.targetPsnr > 0) chooseForTarget(o, s, &probed);
  printWarnings(warnings(o, s));
  render::LoadStats ls = probed.stats;
  const render::Volume vol =
      probed.volume ? std::move(*probed.volume)
                    : render::loadVolume(o.folder, o.var, s.job.loadOptions(), s.tf, s.views, &ls);
  std::vector<render::ViewRecord> views;
  Progress progress(s.views.size() > 1);
  progress.begin("rendering views", s.views.size());
  // One view's outputs appear together with the timings; a batch's views each on their own.
  AtomicFileSet pending;
  ViewWriter writer;
  Image one;                  // the one view's image, written with the timings
  render::RenderCache cache;  // the views share their tables
  for (std::size_t v = 0; v < s.views.size(); ++v) {
    render::RenderStats rs;
    const double cpu0 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
    Image img = render::renderVolume(vol, s.views[v], s.tf, s.job.renderOptions(), &rs, &cache);
    render::RankTimings t;
    t.cpuSeconds = static_cast<double>(std::clock()) / CLOCKS_PER_SEC - cpu0;
    t.loadSeconds = ls.seconds;
    t.renderSeconds = rs.seconds;
    t.totalSeconds = rs.seconds;
    t.samples = rs.samples;
    t.segments = rs.segments;
    t.bytesRead = ls.bytesRead;
    t.blocksHeld = ls.loaded;
    if (s.views.size() > 1) {
      writer.submit([&o, &s, v, img = std::move(img)] {
        AtomicFileSet files;
        writeImages(o, s, v, img, files);
        files.commitAll();
      });
    } else {
      one = std::move(img);
    }
    views.push_back(viewRecord(o, s, v, {t}));
    if (o.verbose) {
      std::fprintf(stderr, "view %zu: %llu samples, %llu segments, render %.3f s\n", v,
                   static_cast<unsigned long long>(rs.samples),
                   static_cast<unsigned long long>(rs.segments), rs.seconds);
    }
    progress.update(v + 1);
  }
  writer.finish();
  progress.end();
  if (frames && s.views.size() == 1) {
    const std::string timings =
        o.timings.empty() ? std::string() : timingsText(s, vol, ls, ls.bytesRead, std::move(views));
    frames->submit(
        [o, scene, img = std::move(one), timings] {
          AtomicFileSet files;
          writeImages(o, *scene, 0, img, files);
          if (!o.timings.empty()) writeTextFile(files.add(o.timings), timings);
          files.commitAll();
        },
        frame);
  } else {
    if (s.views.size() == 1) writeImages(o, s, 0, one, pending);
    writeTimings(o, s, vol, ls, ls.bytesRead, std::move(views), pending);
    pending.commitAll();
  }
  if (o.verbose) {
    std::fprintf(stderr, "job: %s\n", s.job.toCommandLine().c_str());
    std::fprintf(stderr,
                 "blocks: %lld in the dataset, %lld at this level cap, %lld loaded, %lld culled by "
                 "opacity, %lld culled by view; %s read; load %.3f s; %zu view(s)\n",
                 static_cast<long long>(ls.blocks), static_cast<long long>(ls.candidates),
                 static_cast<long long>(ls.loaded), static_cast<long long>(ls.culledOpacity),
                 static_cast<long long>(ls.culledView),
                 formatBytes(static_cast<double>(ls.bytesRead)).c_str(), ls.seconds,
                 s.views.size());
  }
  return 0;
}

// --steps A:B[:S] (inclusive, positions in series.json) over n steps; all of them when empty.
std::vector<std::size_t> seriesFrames(const std::string& spec, std::size_t n) {
  std::vector<std::size_t> frames;
  long long a = 0, b = static_cast<long long>(n) - 1, step = 1;
  if (!spec.empty()) {
    char c1 = 0, c2 = 0, extra = 0;
    std::istringstream in(spec);
    bool ok = static_cast<bool>(in >> a);
    if (ok && (in >> c1)) {
      ok = c1 == ':' && static_cast<bool>(in >> b);
      if (ok && (in >> c2)) ok = c2 == ':' && static_cast<bool>(in >> step) && !(in >> extra);
    } else {
      b = a;
    }
    if (!ok || step < 1)
      throw UsageError("--steps: '" + spec + "' is not A, A:B or A:B:S (S >= 1)");
    if (a < 0 || b < a || b >= static_cast<long long>(n))
      throw UsageError("--steps: '" + spec + "' is not within the series' steps 0.." +
                       std::to_string(n - 1));
  }
  for (long long i = a; i <= b; i += step) frames.push_back(static_cast<std::size_t>(i));
  return frames;
}

// A series folder: each chosen step rendered as a frame, numbered by its position in the series
// (f-0000.exr, and the PNG and timings alike), with one camera over all steps' domains, the
// series' cell range of the variable and one reference length (the series' finest cell), so
// that colour and opacity do not flicker as the mesh regrids. Under mpirun the frames are dealt
// to the ranks, each rendering its own in one process. A failed frame is reported and the others
// are still written; the exit code is then 1.
int seriesMain(Options& o, int argc, char** argv, render::Communicator* comm) {
  const dataset::Series series = dataset::readSeries(o.dataset);
  if (series.steps.empty()) throw UsageError(o.dataset + ": the series has no steps");
  if (o.given.count("orbit"))
    throw UsageError("--orbit: has no effect on a series (one view per step)");
  const dataset::SeriesVariable* sv = series.variable(o.var);
  if (!sv) throw UsageError("--var: the series " + o.dataset + " has no variable '" + o.var + "'");
  const std::vector<std::size_t> frames = seriesFrames(o.steps, series.steps.size());
  Box3 domain;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Box3 d = dataset::readManifest(series.stepFolder(frames[k])).domain;
    for (int a = 0; a < 3; ++a) {
      domain.lo[a] = k == 0 ? d.lo[a] : std::min(domain.lo[a], d.lo[a]);
      domain.hi[a] = k == 0 ? d.hi[a] : std::max(domain.hi[a], d.hi[a]);
    }
  }
  const int rank = comm ? comm->rank() : 0, ranks = comm ? comm->size() : 1;
  Progress progress(rank == 0 && frames.size() > 1 && !o.verbose);
  progress.begin("rendering frames", frames.size());
  int failed = 0;
  auto report = [&](const std::string& frame, const std::exception& e) {
    std::fprintf(stderr, "amrcast-render: %s: %s\n", frame.c_str(),
                 showUserPaths(e.what()).c_str());
    ++failed;
  };
  // Each frame is written while the next one loads and renders; a frame whose write fails is
  // reported as one whose render fails.
  ViewWriter writer(report);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (static_cast<int>(k % static_cast<std::size_t>(ranks)) != rank) continue;
    const std::size_t i = frames[k];
    Options f = o;
    f.dataset = series.stepFolder(i);
    f.seriesRange = std::pair{sv->cellMin, sv->cellMax};
    f.seriesDomain = domain;
    if (!o.given.count("reference-length")) f.refLength = series.finestCell;
    if (comm && !o.given.count("threads")) f.threads = 1;
    f.output = numbered(o.output, i, 2);
    f.png = numbered(o.png, i, 2);
    f.timings = numbered(o.timings, i, 2);
    const std::string frame = "frame " + std::to_string(i) + " (" + series.steps[i].dataset + ")";
    std::optional<FolderHandle> step;
    try {
      step.emplace(f.dataset);
      f.folder = step->path();
      renderOne(f, argc, argv, &writer, frame);
      if (o.verbose) std::fprintf(stderr, "frame %zu: %s\n", i, f.output.c_str());
    } catch (const std::exception& e) {
      writer.finish();  // the frame before reports first
      report(frame, e);
    }
    if (rank == 0) progress.update(k + 1);
  }
  writer.finish();
  progress.end();
  const double anyFailed = comm ? comm->allreduceMax(failed) : failed;
  // Under mpirun each rank counts the frames it was dealt.
  std::size_t dealt = 0;
  for (std::size_t k = 0; k < frames.size(); ++k)
    dealt += static_cast<int>(k % static_cast<std::size_t>(ranks)) == rank;
  const std::string whose = comm ? "rank " + std::to_string(rank) + ": " : "";
  if (failed > 0 && static_cast<std::size_t>(failed) == dealt) {
    if (dealt == 1) {
      std::fprintf(stderr, "amrcast-render: %sthe one frame failed\n", whose.c_str());
    } else {
      std::fprintf(stderr, "amrcast-render: %sall %zu frames failed\n", whose.c_str(), dealt);
    }
  } else if (failed > 0) {
    std::fprintf(stderr, "amrcast-render: %s%d of %zu frames failed; the others are written\n",
                 whose.c_str(), failed, dealt);
  }
  return anyFailed > 0 ? 1 : 0;
}

int serialMain(int argc, char** argv) {
  Options o;
  CLI::App app{kAbout, "amrcast-render"};
  addOptions(app, o);
  if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
  o.stepGiven = app.count("--step-factor") > 0;
  o.given = givenOptions(app);
  if (dataset::isSeriesFolder(o.dataset)) return seriesMain(o, argc, argv, nullptr);
  if (o.given.count("steps"))
    throw UsageError("--steps: has no effect on a dataset folder (it picks a series' frames)");
  std::optional<render::PlotfileDataset> converted;
  if (render::isPlotfile(o.dataset)) {
    converted.emplace(o.dataset, o.var, o.form == "uniform", o.data == "float" || o.reference,
                      o.threads);
    o.plotfile = o.dataset;
    o.dataset = converted->folder();
  }
  std::optional<FolderHandle> held;
  if (!converted) held.emplace(o.dataset);
  o.folder = converted ? o.dataset : held->path();
  return renderOne(o, argc, argv);
}

void printRankTable(const std::vector<render::RankTimings>& ranks) {
  std::printf(
      "| rank | read s | render s | composite s | wait s | CPU s | sent MB | msgs sent | "
      "recv MB | msgs recv | segments | blocks |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const render::RankTimings& r : ranks) {
    std::printf(
        "| %d | %.3f | %.3f | %.3f | %.3f | %.3f | %.2f | %llu | %.2f | %llu | %llu | %lld |\n",
        r.rank, r.loadSeconds, r.renderSeconds, r.compositeSeconds, r.waitSeconds, r.cpuSeconds,
        static_cast<double>(r.comm.bytesSent) / 1e6,
        static_cast<unsigned long long>(r.comm.messagesSent),
        static_cast<double>(r.comm.bytesReceived) / 1e6,
        static_cast<unsigned long long>(r.comm.messagesReceived),
        static_cast<unsigned long long>(r.segments), static_cast<long long>(r.blocksHeld));
  }
}

// Under mpirun: every rank parses and prepares; failures are agreed on so that all ranks exit
// with one message from rank 0 and code 1, never a hang. The data is read once for all views.
int parallelMain(render::Communicator& comm, int argc, char** argv) {
  const bool root = comm.rank() == 0;
  Options o;
  CLI::App app{kAbout, "amrcast-render"};
  addOptions(app, o);
  if (const int code = cli::parse(app, argc, argv, root); code >= 0) return code;
  o.stepGiven = app.count("--step-factor") > 0;
  o.given = givenOptions(app);
  if (dataset::isSeriesFolder(o.dataset)) {
    try {
      return seriesMain(o, argc, argv, &comm);
    } catch (const std::exception& e) {  // before any frame: every rank fails alike
      if (root) std::fprintf(stderr, "amrcast-render: %s\n", e.what());
      return 1;
    }
  }
  std::optional<FolderHandle> held;
  try {
    Scene s;
    std::string error;
    try {
      if (render::isPlotfile(o.dataset)) {
        throw UsageError(o.dataset +
                         ": under mpirun, render a dataset folder (amrcast-convert it first); "
                         "a FLASH file is rendered in one process");
      }
      held.emplace(o.dataset);
      o.folder = held->path();
      s = prepare(o, argc, argv, comm.size(), true);
    } catch (const std::exception& e) {
      error = e.what();  // the user's paths are put back where it is printed
    }
    render::agree(comm, error);
    if (root) printWarnings(warnings(o, s));
    if (root && o.verbose) std::fprintf(stderr, "job: %s\n", s.job.toCommandLine().c_str());
    render::RankTimings loaded;
    const render::Volume vol =
        render::loadShare(comm, o.folder, o.var, s.job.loadOptions(), s.tf, s.views, &loaded);
    if (vol.form == render::Form::kUniform && vol.subdomains != s.job.subdomains) {
      // One brick (a cache written before tiling) is split into equal cells: the record says so.
      if (root && o.given.count("subdomains"))
        std::fprintf(stderr,
                     "amrcast-render: note: %s holds the uniform mesh as one brick (converted "
                     "before tiling), split into subdomains of equal cells, not balanced\n",
                     o.dataset.c_str());
      s.job.subdomains = vol.subdomains;
    }
    std::uint64_t bytesRead = 0;
    {
      const std::string mine = std::to_string(loaded.bytesRead);
      for (const render::Bytes& b : comm.gather(render::Bytes(mine.begin(), mine.end()), 0))
        bytesRead += std::stoull(std::string(b.begin(), b.end()));
    }
    std::vector<render::ViewRecord> views;
    Progress progress(root && s.views.size() > 1);
    progress.begin("rendering views", s.views.size());
    render::RenderCache cache;  // the views share their tables
    for (std::size_t v = 0; v < s.views.size(); ++v) {
      render::RankTimings mine = loaded;
      const Image img = render::renderShare(comm, vol, s.tf, s.views[v], s.job.renderOptions(),
                                            s.job.parallelOptions(), &mine, &cache);
      const std::string js = render::toJson(mine).dump();
      std::vector<render::Bytes> all = comm.gather(render::Bytes(js.begin(), js.end()), 0);
      error.clear();
      if (root) {
        std::vector<render::RankTimings> ranks;
        for (const render::Bytes& b : all)
          ranks.push_back(
              render::rankFromJson(std::string(b.begin(), b.end()), "a rank's timings"));
        try {
          AtomicFileSet pending;
          writeImages(o, s, v, img, pending);
          if (s.views.size() > 1) pending.commitAll();
          views.push_back(viewRecord(o, s, v, ranks));
          if (v + 1 == s.views.size())
            writeTimings(o, s, vol, loaded.load, bytesRead, views, pending);
          pending.commitAll();
        } catch (const std::exception& e) {
          error = e.what();
        }
        if (error.empty() && (o.verbose || s.views.size() == 1)) printRankTable(ranks);
        progress.update(v + 1);
      }
      render::agree(comm, error);
    }
    progress.end();
  } catch (const render::AgreedFailure& f) {
    if (f.reporter()) std::fprintf(stderr, "amrcast-render: %s\n", showUserPaths(f.what()).c_str());
    return 1;
  } catch (const std::exception& e) {
    // A failure inside a collective phase: end every rank at once.
    std::fprintf(stderr, "amrcast-render: rank %d: %s\n", comm.rank(),
                 showUserPaths(e.what()).c_str());
    std::fflush(stderr);
    render::MpiSession::abort(1);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Without mpirun this is the one-process (multithreaded) renderer and MPI is never
  // initialized.
  if (!amrcast::cli::launchedByMpi())
    return amrcast::cli::runTool("amrcast-render", serialMain, argc, argv);
  amrcast::render::MpiSession mpi(&argc, &argv);
  amrcast::render::Communicator& comm = mpi.world();
  // P = 1 under mpirun takes the parallel path too (blocks cast one by one, per-block costs in
  // timings.json), so that a scaling study starts from the same algorithm it scales.
  return parallelMain(comm, argc, argv);
}
