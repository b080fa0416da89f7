// amrcast-render: volume-renders a dataset folder (adaptive or uniform form) into EXR/PNG, in one
// process or, under mpirun, on P ranks (DESIGN §5–6).
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "cli/cli_util.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/image.h"
#include "common/progress.h"
#include "dataset/manifest.h"
#include "render/comm/mpi_communicator.h"
#include "render/parallel_render.h"
#include "render/plotfile.h"
#include "render/raycaster.h"
#include "render/render_job.h"
#include "render/run_record.h"
#include "render/volume.h"

namespace {

using namespace amrcast;
using nlohmann::json;

struct Options {
  std::string dataset, var = "dens", form = "adaptive", sampling = "adaptive", data = "q8",
                       tf = "density";
  std::string cameraFile, eye, lookAt, up, size = "512x512", output, png, timings, overlay,
                                           background = "0,0,0";
  double stepFactor = 1.0, fov = 0, ortho = 0, earlyTermination = 0.99, refLength = 0;
  int maxLevel = 0, threads = 0, orbit = 0;
  bool shade = false, reference = false, noCull = false, force = false, verbose = false,
       stepGiven = false, half = false;
  // Parallel.
  std::string compositor = "binary-swap", distribution = "round-robin", partition = "pixel", radix;
  std::string plotfile;  // the FLASH file named in place of a dataset folder
  std::size_t segmentBuffer = 64 * 1024;
  std::string maxMemory;
};

void addOptions(CLI::App& app, Options& o) {
  app.add_option("dataset", o.dataset,
                 "dataset folder, or a FLASH plot file (its variable converted for this render "
                 "into a temporary folder, as amrcast-convert would)")
      ->required();
  app.add_option("--var", o.var, "variable to render")->capture_default_str();
  app.add_option("--form", o.form, "adaptive | uniform")
      ->capture_default_str()
      ->check(CLI::IsMember({"adaptive", "uniform"}));
  app.add_option("--sampling", o.sampling, "adaptive | uniform")
      ->capture_default_str()
      ->check(CLI::IsMember({"adaptive", "uniform"}));
  app.add_option("--step-factor", o.stepFactor, "sample step as a fraction of the cell size")
      ->capture_default_str();
  app.add_option("--data", o.data, "q8 (8-bit cache) | float (levels.vdb)")
      ->capture_default_str()
      ->check(CLI::IsMember({"q8", "float"}));
  app.add_option("--camera", o.cameraFile,
                 "camera file: eye/look_at/up/fov|ortho/size lines; 'view' lines start each of "
                 "several views (batch: rendered in one run, data read once)");
  app.add_option("--orbit", o.orbit,
                 "batch: N views on the circle the eye sweeps about --up through --look-at; "
                 "outputs are numbered NAME-0000.exr ...");
  app.add_option("--eye", o.eye, "eye position X,Y,Z (default: a 3/4 view framing the domain)");
  app.add_option("--look-at", o.lookAt, "point looked at X,Y,Z");
  app.add_option("--up", o.up, "up vector X,Y,Z");
  app.add_option("--fov", o.fov, "vertical field of view in degrees (perspective, default 30)");
  app.add_option("--ortho", o.ortho, "orthographic view of this width");
  app.add_option("--size", o.size, "image size WxH")->capture_default_str();
  app.add_option("--tf", o.tf,
                 "transfer function file, or a preset: density (Fig. 5), contrast (Fig. 6)")
      ->capture_default_str();
  app.add_option("--reference-length", o.refLength,
                 "opacity is given per this length (default: finest cell)");
  app.add_flag("--shade", o.shade, "shade with the analytic trilinear gradient");
  app.add_option("--overlay", o.overlay, "draw 'blocks' edges into the image")
      ->check(CLI::IsMember({"blocks"}));
  app.add_option("--max-level", o.maxLevel,
                 "finest refine level to use (1 = root; parents stand in below)");
  app.add_option("--early-termination", o.earlyTermination, "stop rays at this opacity (1: never)")
      ->capture_default_str();
  app.add_flag("--reference", o.reference,
               "the reference renderer: float data, uniform step 0.1 (or --step-factor), no early "
               "termination");
  app.add_flag("--no-cull", o.noCull, "load every block (for checking that culling is exact)");
  app.add_option("-o,--output", o.output, "EXR image to write")->required();
  app.add_flag("--half", o.half,
               "write the EXR with 16-bit half-float channels (half the size; ~3 significant "
               "digits)");
  app.add_option("--png", o.png, "also write a PNG over --background");
  app.add_option("--background", o.background, "PNG background R,G,B in [0,1]")
      ->capture_default_str();
  app.add_option("--timings", o.timings, "write timings and block counts (per rank) as JSON");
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
  par->add_option("--distribution", o.distribution, "adaptive form: round-robin | morton | cost")
      ->capture_default_str()
      ->check(CLI::IsMember({"round-robin", "morton", "cost"}));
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

// NAME.ext → NAME-0007.ext for view 7 of a batch; unchanged for a single view.
std::string numbered(const std::string& path, std::size_t view, std::size_t views) {
  if (path.empty() || views == 1) return path;
  char n[32];
  std::snprintf(n, sizeof n, "-%04zu", view);
  const std::size_t slash = path.rfind('/');
  const std::size_t dot = path.rfind('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + n;
  return path.substr(0, dot) + n + path.substr(dot);
}

struct Scene {
  dataset::Manifest manifest;
  std::vector<render::Camera> views;
  render::TransferFunction tf;
  render::RenderJob job;
  std::string command;
};

// The command line's strings as a typed job, checked once (every rank alike).
render::RenderJob makeJob(const Options& o, int ranks) {
  render::RenderJob j;
  j.dataset = o.plotfile.empty() ? o.dataset : o.plotfile;
  j.var = o.var;
  j.tf = o.tf;
  j.form = render::parseForm(o.form);
  j.sampling = render::parseSampling(o.sampling);
  j.data = render::parseDataKind(o.data);
  j.stepFactor = o.stepFactor;
  j.earlyTermination = o.earlyTermination;
  j.referenceLength = o.refLength;
  j.maxLevel = o.maxLevel;
  j.shade = o.shade;
  j.overlay = o.overlay == "blocks";
  j.reference = o.reference;
  j.cull = !o.noCull;
  j.threads = o.threads;
  j.ranks = ranks;
  j.compositor = render::parseCompositor(o.compositor);
  j.distribution = render::parseDistribution(o.distribution);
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

Scene prepare(Options& o, int argc, char** argv, int ranks) {
  if (o.reference) {
    o.data = "float";
    o.sampling = "uniform";
    o.earlyTermination = 1.0;
    if (!o.stepGiven) o.stepFactor = 0.1;
  }
  if (!o.timings.empty() && !o.force && access(o.timings.c_str(), F_OK) == 0)
    throw UsageError(o.timings + ": exists (use --force to replace it)");
  Scene s;
  s.manifest = dataset::readManifest(o.dataset);
  const dataset::Manifest& m = s.manifest;
  render::Camera cam = render::Camera::frame(m.domain, 512, 512);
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
    if (o.fov > 0) c.fovDeg = o.fov, c.ortho = false;
    if (o.ortho > 0) c.orthoWidth = o.ortho, c.ortho = true;
    c.validate();
  }
  if (o.orbit != 0) {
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
  if (!mv) throw UsageError("--var: " + o.dataset + " has no variable '" + o.var + "'");
  if (!render::TransferFunction::isPreset(o.tf) && access(o.tf.c_str(), R_OK) != 0 &&
      o.tf.find('/') == std::string::npos && o.tf.find('.') == std::string::npos) {
    throw UsageError("--tf: '" + o.tf +
                     "' is neither a preset (density, contrast) nor a readable file");
  }
  s.tf = render::TransferFunction::isPreset(o.tf)
             ? render::TransferFunction::preset(o.tf, mv->vertexMin, mv->vertexMax)
             : render::TransferFunction::load(o.tf);
  s.job = makeJob(o, ranks);
  if (o.maxLevel != 0 && (o.maxLevel < 1 || o.maxLevel > m.levels)) {
    throw UsageError("--max-level must lie between 1 and " + std::to_string(m.levels) +
                     " (the refine levels)");
  }
  s.job.camera = cam.describe();
  s.job.views = views.size();
  s.job.vertexMode = m.vertexMode;
  checkMemory(o, m, cam, ranks);
  s.command = "amrcast-render";
  for (int i = 1; i < argc; ++i) s.command += std::string(" ") + argv[i];
  return s;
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

void writeImages(const Options& o, const Scene& s, std::size_t v, const Image& img) {
  writeExr(numbered(o.output, v, s.views.size()), img,
           {{"amrcast:command", s.command},
            {"amrcast:settings", s.job.toJson().dump()},
            {"amrcast:camera", s.views[v].describe()},
            {"amrcast:transfer_function", s.tf.toText()}},
           o.half);
  if (!o.png.empty()) {
    const Vec3 bg = parseVec(o.background, "--background");
    const float b[3] = {static_cast<float>(bg.x), static_cast<float>(bg.y),
                        static_cast<float>(bg.z)};
    writePng(numbered(o.png, v, s.views.size()), img, b);
  }
}

// timings.json: the run (command, settings, dataset geometry, the visible blocks the scaling
// model redistributes), then one record per view.
void writeTimings(const Options& o, const Scene& s, const render::Volume& vol,
                  const render::LoadStats& ls, std::uint64_t bytesRead,
                  std::vector<render::ViewRecord> views) {
  if (o.timings.empty()) return;
  const dataset::Manifest& m = s.manifest;
  render::RunRecord run;
  run.command = s.command;
  run.settings = s.job;
  run.blocks = ls;
  run.bytesRead = bytesRead;
  run.loadSeconds = ls.seconds;
  // Cells of the uniform mesh (the manifest counts its vertices).
  const Index3 lattice =
      vol.form == render::Form::kUniform
          ? vol.uniformCells
          : Index3{m.uniformLattice.i - 1, m.uniformLattice.j - 1, m.uniformLattice.k - 1};
  run.dataset = {m.domain, m.levels, m.blocks, m.blockSize, lattice, vol.finestCell, m.vertexMode};
  if (vol.form == render::Form::kAdaptive) {
    for (std::size_t i = 0; i < vol.blocks.size(); ++i) {
      const render::VolumeBlock& b = vol.blocks[i];
      if (b.visible) run.visible.push_back({static_cast<int>(i), b.level, b.coord, b.box});
    }
  }
  run.views = std::move(views);
  writeTextFile(o.timings, run.toText());
}

const char* kAbout =
    "Volume-renders a dataset folder written by amrcast-convert, or a FLASH plot file directly.\n"
    "Forms: adaptive (the AMR blocks, from <var>.q8 or levels.vdb) or uniform (the uniform mesh,\n"
    "from uniform-<var>.q8 or .vdb). Sampling: uniform (one step, the finest cell x factor) or\n"
    "adaptive (each level's cell x factor). Only what the scene needs is loaded: that variable,\n"
    "blocks down to --max-level, inside the view, and visible under the transfer function.\n"
    "Under mpirun -np P the uniform form is split into k-d subdomains composited by\n"
    "--compositor; the adaptive form's blocks are dealt by --distribution and their ray segments\n"
    "sent to the pixels' owners (--image-partition), buffered by --segment-buffer.";

int serialMain(int argc, char** argv) {
  Options o;
  CLI::App app{kAbout, "amrcast-render"};
  addOptions(app, o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  o.stepGiven = app.count("--step-factor") > 0;
  std::optional<render::PlotfileDataset> converted;
  if (render::isPlotfile(o.dataset)) {
    converted.emplace(o.dataset, o.var, o.form == "uniform", o.threads);
    o.plotfile = o.dataset;
    o.dataset = converted->folder();
  }
  Scene s = prepare(o, argc, argv, 1);
  render::LoadStats ls;
  render::Volume vol =
      render::loadVolume(o.dataset, o.var, s.job.loadOptions(), s.tf, s.views, &ls);
  std::vector<render::ViewRecord> views;
  Progress progress(s.views.size() > 1);
  progress.begin("rendering views", s.views.size());
  for (std::size_t v = 0; v < s.views.size(); ++v) {
    render::RenderStats rs;
    const double cpu0 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
    Image img = render::renderVolume(vol, s.views[v], s.tf, s.job.renderOptions(), &rs);
    render::RankTimings t;
    t.cpuSeconds = static_cast<double>(std::clock()) / CLOCKS_PER_SEC - cpu0;
    t.loadSeconds = ls.seconds;
    t.renderSeconds = rs.seconds;
    t.totalSeconds = rs.seconds;
    t.samples = rs.samples;
    t.segments = rs.segments;
    t.bytesRead = ls.bytesRead;
    t.blocksHeld = ls.loaded;
    writeImages(o, s, v, img);
    views.push_back(viewRecord(o, s, v, {t}));
    if (o.verbose) {
      std::fprintf(stderr, "view %zu: %llu samples, %llu segments, render %.3f s\n", v,
                   static_cast<unsigned long long>(rs.samples),
                   static_cast<unsigned long long>(rs.segments), rs.seconds);
    }
    progress.update(v + 1);
  }
  progress.end();
  writeTimings(o, s, vol, ls, ls.bytesRead, std::move(views));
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return root ? app.exit(e) : e.get_exit_code();
  }
  o.stepGiven = app.count("--step-factor") > 0;
  try {
    Scene s;
    std::string error;
    try {
      if (render::isPlotfile(o.dataset)) {
        throw UsageError(o.dataset +
                         ": under mpirun, render a dataset folder (amrcast-convert it first); "
                         "a FLASH file is rendered in one process");
      }
      s = prepare(o, argc, argv, comm.size());
    } catch (const std::exception& e) {
      error = e.what();
    }
    render::agree(comm, error);
    if (root && o.verbose) std::fprintf(stderr, "job: %s\n", s.job.toCommandLine().c_str());
    render::RankTimings loaded;
    const render::Volume vol =
        render::loadShare(comm, o.dataset, o.var, s.job.loadOptions(), s.tf, s.views, &loaded);
    std::uint64_t bytesRead = 0;
    {
      const std::string mine = std::to_string(loaded.bytesRead);
      for (const render::Bytes& b : comm.gather(render::Bytes(mine.begin(), mine.end()), 0))
        bytesRead += std::stoull(std::string(b.begin(), b.end()));
    }
    std::vector<render::ViewRecord> views;
    Progress progress(root && s.views.size() > 1);
    progress.begin("rendering views", s.views.size());
    for (std::size_t v = 0; v < s.views.size(); ++v) {
      render::RankTimings mine = loaded;
      const Image img = render::renderShare(comm, vol, s.tf, s.views[v], s.job.renderOptions(),
                                            s.job.parallelOptions(), &mine);
      const std::string js = render::toJson(mine).dump();
      std::vector<render::Bytes> all = comm.gather(render::Bytes(js.begin(), js.end()), 0);
      error.clear();
      if (root) {
        std::vector<render::RankTimings> ranks;
        for (const render::Bytes& b : all)
          ranks.push_back(
              render::rankFromJson(std::string(b.begin(), b.end()), "a rank's timings"));
        try {
          writeImages(o, s, v, img);
          views.push_back(viewRecord(o, s, v, ranks));
          if (v + 1 == s.views.size()) writeTimings(o, s, vol, loaded.load, bytesRead, views);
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
    if (f.reporter()) std::fprintf(stderr, "amrcast-render: %s\n", f.what());
    return 1;
  } catch (const std::exception& e) {
    // A failure inside a collective phase: end every rank at once.
    std::fprintf(stderr, "amrcast-render: rank %d: %s\n", comm.rank(), e.what());
    std::fflush(stderr);
    render::MpiSession::abort(1);
  }
  return 0;
}

bool launchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"}) {
    if (std::getenv(v)) return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  // Without mpirun this is the one-process (multithreaded) renderer and MPI is never
  // initialized.
  if (!launchedByMpi()) return amrcast::cli::runTool("amrcast-render", serialMain, argc, argv);
  amrcast::render::MpiSession mpi(&argc, &argv);
  amrcast::render::Communicator& comm = mpi.world();
  // P = 1 under mpirun takes the parallel path too (blocks cast one by one, per-block costs in
  // timings.json), so that a scaling study starts from the same algorithm it scales.
  return parallelMain(comm, argc, argv);
}
