// amrcast-render: volume-renders a dataset folder (adaptive or uniform form) into EXR/PNG.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/cli_util.h"
#include "common/error.h"
#include "common/image.h"
#include "common/manifest.h"
#include "common/progress.h"
#include "render/raycaster.h"
#include "render/volume.h"

namespace {

using namespace amrcast;
using nlohmann::json;

Vec3 parseVec(const std::string& s, const std::string& option) {
  Vec3 v;
  char c1 = 0, c2 = 0;
  std::istringstream in(s);
  if (!(in >> v.x >> c1 >> v.y >> c2 >> v.z) || c1 != ',' || c2 != ',') throw UsageError(option + ": '" + s + "' is not X,Y,Z");
  return v;
}

int run(int argc, char** argv) {
  std::string dataset, var = "dens", form = "adaptive", sampling = "adaptive", data = "q8", tfName = "density";
  std::string cameraFile, eye, lookAt, up, size = "512x512", output, png, timings, overlay, background = "0,0,0";
  double stepFactor = 1.0, fov = 0, ortho = 0, earlyTermination = 0.99, refLength = 0;
  int maxLevel = 0, threads = 0;
  bool shade = false, reference = false, noCull = false, force = false, verbose = false;
  CLI::App app{
      "Volume-renders a dataset folder written by amrcast-convert, in one process.\n"
      "Forms: adaptive (the AMR blocks, from <var>.q8 or levels.vdb) or uniform (the uniform mesh,\n"
      "from uniform-<var>.q8 or .vdb). Sampling: uniform (one step, the finest cell x factor) or\n"
      "adaptive (each level's cell x factor). Only what the scene needs is loaded: that variable,\n"
      "blocks down to --max-level, inside the view, and visible under the transfer function.",
      "amrcast-render"};
  app.add_option("dataset", dataset, "dataset folder")->required();
  app.add_option("--var", var, "variable to render")->capture_default_str();
  app.add_option("--form", form, "adaptive | uniform")->capture_default_str()->check(CLI::IsMember({"adaptive", "uniform"}));
  app.add_option("--sampling", sampling, "adaptive | uniform")->capture_default_str()->check(CLI::IsMember({"adaptive", "uniform"}));
  app.add_option("--step-factor", stepFactor, "sample step as a fraction of the cell size")->capture_default_str();
  app.add_option("--data", data, "q8 (8-bit cache) | float (levels.vdb)")->capture_default_str()->check(CLI::IsMember({"q8", "float"}));
  app.add_option("--camera", cameraFile, "camera file: eye/look_at/up/fov|ortho/size lines");
  app.add_option("--eye", eye, "eye position X,Y,Z (default: a 3/4 view framing the domain)");
  app.add_option("--look-at", lookAt, "point looked at X,Y,Z");
  app.add_option("--up", up, "up vector X,Y,Z");
  app.add_option("--fov", fov, "vertical field of view in degrees (perspective, default 30)");
  app.add_option("--ortho", ortho, "orthographic view of this width");
  app.add_option("--size", size, "image size WxH")->capture_default_str();
  app.add_option("--tf", tfName, "transfer function file, or a preset: density (Fig. 5), contrast (Fig. 6)")->capture_default_str();
  app.add_option("--reference-length", refLength, "opacity is given per this length (default: finest cell)");
  app.add_flag("--shade", shade, "shade with the analytic trilinear gradient");
  app.add_option("--overlay", overlay, "draw 'blocks' edges into the image")->check(CLI::IsMember({"blocks"}));
  app.add_option("--max-level", maxLevel, "finest refine level to use (1 = root; parents stand in below)");
  app.add_option("--early-termination", earlyTermination, "stop rays at this opacity (1: never)")->capture_default_str();
  app.add_flag("--reference", reference, "the reference renderer: float data, uniform step 0.1 (or --step-factor), no early termination");
  app.add_flag("--no-cull", noCull, "load every block (for checking that culling is exact)");
  app.add_option("-o,--output", output, "EXR image to write")->required();
  app.add_option("--png", png, "also write a PNG over --background");
  app.add_option("--background", background, "PNG background R,G,B in [0,1]")->capture_default_str();
  app.add_option("--timings", timings, "write timings and block counts as JSON");
  app.add_option("--threads", threads, "worker threads (default: all cores)");
  app.add_flag("--force", force, "replace existing outputs");
  app.add_flag("-v,--verbose", verbose, "print the settings as a command line, and block counts");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  bool stepGiven = app.count("--step-factor") > 0;
  if (reference) {
    data = "float";
    sampling = "uniform";
    earlyTermination = 1.0;
    if (!stepGiven) stepFactor = 0.1;
  }
  for (const std::string& out : {output, png, timings}) {
    if (!out.empty() && !force && access(out.c_str(), F_OK) == 0) throw UsageError(out + ": exists (use --force to replace it)");
  }
  if (!(earlyTermination > 0)) throw UsageError("--early-termination must be positive");

  const Manifest m = readManifest(dataset);
  render::Camera cam = render::Camera::frame(m.domain, 512, 512);
  {
    Index3 s = cli::parseTriple(size, "--size");
    if (s.k != 1 && size.find('x') == size.rfind('x')) s.k = 1;
    if (s.i < 1 || s.j < 1 || s.i > 100000 || s.j > 100000) throw UsageError("--size: '" + size + "' must be WxH with 1..100000");
    cam.width = static_cast<int>(s.i);
    cam.height = static_cast<int>(s.j);
  }
  if (!cameraFile.empty()) cam = render::Camera::load(cameraFile, cam);
  if (!eye.empty()) cam.eye = parseVec(eye, "--eye");
  if (!lookAt.empty()) cam.lookAt = parseVec(lookAt, "--look-at");
  if (!up.empty()) cam.up = parseVec(up, "--up");
  if (fov > 0) cam.fovDeg = fov, cam.ortho = false;
  if (ortho > 0) cam.orthoWidth = ortho, cam.ortho = true;
  cam.validate();

  const ManifestVariable* mv = m.variable(var);
  if (!mv) throw UsageError("--var: " + dataset + " has no variable '" + var + "'");
  if (!render::TransferFunction::isPreset(tfName) && access(tfName.c_str(), R_OK) != 0 &&
      tfName.find('/') == std::string::npos && tfName.find('.') == std::string::npos) {
    throw UsageError("--tf: '" + tfName + "' is neither a preset (density, contrast) nor a readable file");
  }
  const render::TransferFunction tf = render::TransferFunction::isPreset(tfName)
                                          ? render::TransferFunction::preset(tfName, mv->vertexMin, mv->vertexMax)
                                          : render::TransferFunction::load(tfName);
  render::LoadOptions lo;
  lo.form = form == "uniform" ? render::Form::kUniform : render::Form::kAdaptive;
  lo.data = data == "float" ? render::DataKind::kFloat : render::DataKind::kQ8;
  if (maxLevel != 0) {
    if (maxLevel < 1 || maxLevel > m.levels) {
      throw UsageError("--max-level must lie between 1 and " + std::to_string(m.levels) + " (the refine levels)");
    }
    lo.maxLevel = maxLevel - 1;
  }
  lo.cull = !noCull;
  render::LoadStats ls;
  render::Volume vol = render::loadVolume(dataset, var, lo, tf, cam, &ls);

  render::RenderOptions ro;
  ro.sampling = sampling == "uniform" ? render::Sampling::kUniform : render::Sampling::kAdaptive;
  ro.stepFactor = stepFactor;
  ro.earlyTermination = earlyTermination;
  ro.referenceLength = refLength;
  ro.shade = shade;
  ro.overlay = overlay == "blocks";
  ro.threads = threads;
  render::RenderStats rs;
  Image img = render::renderVolume(vol, cam, tf, ro, &rs);

  std::string cmd = "amrcast-render";
  for (int i = 1; i < argc; ++i) cmd += std::string(" ") + argv[i];
  json settings = {{"dataset", dataset}, {"var", var}, {"form", form}, {"sampling", sampling},
                   {"step_factor", stepFactor}, {"data", data}, {"tf", tfName}, {"camera", cam.describe()},
                   {"max_level", maxLevel}, {"early_termination", earlyTermination}, {"shade", shade},
                   {"overlay", overlay}, {"reference", reference}, {"cull", !noCull},
                   {"reference_length", refLength > 0 ? refLength : vol.finestCell}};
  json blocks = {{"total", ls.blocks}, {"candidates", ls.candidates}, {"loaded", ls.loaded},
                 {"culled_opacity", ls.culledOpacity}, {"culled_view", ls.culledView}, {"below_level_cap", ls.belowCap}};
  writeExr(output, img, {{"amrcast:command", cmd}, {"amrcast:settings", settings.dump()}, {"amrcast:transfer_function", tf.toText()}});
  if (!png.empty()) {
    const Vec3 bg = parseVec(background, "--background");
    const float b[3] = {static_cast<float>(bg.x), static_cast<float>(bg.y), static_cast<float>(bg.z)};
    writePng(png, img, b);
  }
  if (!timings.empty()) {
    json t = {{"command", cmd},
              {"settings", settings},
              {"ranks", json::array({{{"rank", 0}, {"load_s", ls.seconds}, {"render_s", rs.seconds}, {"composite_s", 0.0},
                                      {"wait_s", 0.0}, {"bytes_read", ls.bytesRead}, {"blocks_loaded", ls.loaded},
                                      {"samples", rs.samples}, {"segments", rs.segments}}})},
              {"blocks", blocks},
              {"bytes_read", ls.bytesRead},
              {"samples", rs.samples},
              {"segments", rs.segments},
              {"render_s", rs.seconds},
              {"load_s", ls.seconds}};
    std::ofstream f(timings + ".tmp");
    f << t.dump(2) << "\n";
    f.close();
    if (!f || std::rename((timings + ".tmp").c_str(), timings.c_str()) != 0) throw Error(timings + ": cannot write");
  }
  if (verbose) {
    std::fprintf(stderr, "settings: %s\n", settings.dump().c_str());
    std::fprintf(stderr,
                 "blocks: %lld in the dataset, %lld at this level cap, %lld loaded, %lld culled by opacity, %lld culled by "
                 "view; %s read; %llu samples, %llu segments; load %.3f s, render %.3f s\n",
                 static_cast<long long>(ls.blocks), static_cast<long long>(ls.candidates), static_cast<long long>(ls.loaded),
                 static_cast<long long>(ls.culledOpacity), static_cast<long long>(ls.culledView),
                 formatBytes(static_cast<double>(ls.bytesRead)).c_str(), static_cast<unsigned long long>(rs.samples),
                 static_cast<unsigned long long>(rs.segments), ls.seconds, rs.seconds);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return amrcast::cli::runTool("amrcast-render", run, argc, argv); }
