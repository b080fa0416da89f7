// amrcast-convert: FLASH file → dataset folder (vertex grids, 8-bit cache, optional uniform mesh).
#include <tbb/global_control.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <new>

#include "cli/cli_util.h"
#include "common/error.h"
#include "common/progress.h"
#include "convert/conversion.h"
#include "convert/series.h"
#include "dataset/manifest.h"
#include "render/comm/mpi_communicator.h"

namespace {

using namespace amrcast;

// Several files into a series folder: a summary, one line per failed file, exit 1 if any.
// Under mpirun (s.comm) each rank reports its own files' failures and rank 0 the summary.
int seriesMain(const convert::SeriesOptions& s, bool quiet) {
  const convert::SeriesResult r = convert::convertSeries(s);
  for (const std::string& f : r.failures) std::fprintf(stderr, "amrcast-convert: %s\n", f.c_str());
  const bool root = !s.comm || s.comm->rank() == 0;
  const int failed =
      s.comm ? static_cast<int>(s.comm->allreduceMax(static_cast<double>(r.failures.size())))
             : static_cast<int>(r.failures.size());
  if (!quiet && root) {
    std::printf(
        "%s: %zu steps (%d converted in %.2f s, %d already there; %d requantized to the "
        "series' range in %.2f s), %.2f s in all\n",
        s.output.c_str(), r.series.steps.size(), r.converted, r.convertSeconds, r.reused,
        r.requantized, r.requantizeSeconds, r.seconds);
    for (const dataset::SeriesVariable& v : r.series.variables)
      std::printf("  %-6s cells [%g, %g], vertices [%g, %g]\n", v.name.c_str(), v.cellMin,
                  v.cellMax, v.vertexMin, v.vertexMax);
  }
  if (failed > 0) {
    if (root)
      std::fprintf(stderr, "amrcast-convert: files failed; the series holds the %zu others\n",
                   r.series.steps.size());
    return 1;
  }
  return 0;
}

// What a conversion made: the folder, each variable's range and cache, the storage ratio.
void printSummary(const convert::ConvertOptions& o, const convert::ConvertResult& r, bool quiet) {
  if (!quiet) {
    for (const std::string& note : r.notes)
      std::fprintf(stderr, "amrcast-convert: note: %s\n", note.c_str());
    dataset::Manifest m = dataset::parseManifest(r.manifestJson, o.output);
    std::printf("%s: %lld blocks (%lld leaves) in %d levels, %zu variable(s)\n", o.output.c_str(),
                static_cast<long long>(m.blocks), static_cast<long long>(m.leaves), m.levels,
                m.variables.size());
    for (const dataset::ManifestVariable& v : m.variables) {
      std::printf("  %-6s [%g, %g]  %s (%s)%s\n", v.name.c_str(), v.vertexMin, v.vertexMax,
                  v.q8File.c_str(), formatBytes(static_cast<double>(v.q8Bytes)).c_str(),
                  v.uniformQ8File.empty()
                      ? ""
                      : ("  " + v.uniformQ8File + " (" +
                         formatBytes(static_cast<double>(v.uniformQ8Bytes)) + ")")
                            .c_str());
    }
    const double ratio = m.storage.ratioUniformU8ToQ8;
    std::printf("  8-bit cache vs. 8-bit uniform %s: %.3gx %s (amrcast-report storage %s)\n",
                m.dims == 2 ? "plane" : "mesh", ratio >= 1 ? ratio : 1 / ratio,
                ratio >= 1 ? "smaller" : "larger", o.output.c_str());
  }
}

int run(int argc, char** argv) {
  convert::ConvertOptions o;
  convert::SeriesOptions series;
  std::vector<std::string> inputs;
  std::string vertexMode = "conforming", quantize = "linear", nonfinite = "error", maxMemory,
              compress = "none";
  bool quiet = false, verbose = false;
  CLI::App app{
      "Converts a FLASH/PARAMESH HDF5 file (3D, or 2D in any geometry) into an amrcast dataset\n"
      "folder, or several plot files of one run into a series folder (below):\n"
      "  manifest.json  provenance, options, levels, value ranges, output sizes, storage table\n"
      "  levels.vdb     per-level vertex FloatGrids <var>.L<level> and topology FloatGrids "
      "blocks.L<level>\n"
      "  <var>.q8       the 8-bit brick cache ((n+1)^3 bytes per block; docs/formats.md)\n"
      "  <var>.f32      the same bricks as float32, for float renders without OpenVDB\n"
      "  uniform-<var>.q8 / .vdb  with --uniform / --uniform-vdb: the field on the finest lattice\n"
      "The folder is written under a temporary name and renamed when complete; an existing\n"
      "dataset is replaced only with --force.\n"
      "Several files (or -o an existing series folder) make a series: SERIES/series.json lists\n"
      "the steps in time order with their files, times and step numbers, and per variable the\n"
      "range over the whole series; SERIES/<file name>/ is each step's dataset. Every step is\n"
      "quantized over the series' range (the same byte is the same value in every frame)\n"
      "unless --range-per-file. Files already in the series are not converted again.",
      "amrcast-convert"};
  app.add_option("input", inputs, "FLASH HDF5 file(s): 3D, or 2D in any geometry")->required();
  app.add_option("-o,--output", o.output, "dataset folder (or series folder) to write")->required();
  app.add_option("--jobs", series.jobs,
                 "series: files converted at once (default: the cores; --max-memory is the "
                 "budget of them all)")
      ->check(CLI::Range(1, 1 << 16));
  app.add_flag("--range-per-file", series.rangePerFile,
               "series: quantize each file over its own range (the same byte then means "
               "different values in different frames)");
  app.add_option("--vars", o.variables, "variables to convert, comma-separated (default: all)")
      ->delimiter(',');
  app.add_option("--derive", o.derive,
                 "add a variable computed from the file's cell variables, e.g. "
                 "'vmag=sqrt(velx^2+vely^2+velz^2)' (muparser syntax: + - * / ^, sqrt, abs, "
                 "exp, log (natural), log10, sin ..., min, max; repeatable)");
  app.add_flag("--uniform", o.uniform, "also write the uniform mesh uniform-<var>.q8");
  app.add_option("--uniform-vars", o.uniformVariables,
                 "variables for --uniform (default: all converted)")
      ->delimiter(',');
  bool noFloatCache = false;
  app.add_flag("--no-float-cache", noFloatCache,
               "do not write <var>.f32 (4 bytes per vertex): float renders then read levels.vdb, "
               "and load OpenVDB (about 0.1 s more per render)");
  app.add_flag("--uniform-vdb", o.uniformVdb,
               "also write the uniform mesh as an OpenVDB FloatGrid (implies --uniform)");
  app.add_option(
         "--vertex-mode", vertexMode,
         "conforming: crack-free across level jumps; average: the plain mean (to measure cracks)")
      ->capture_default_str()
      ->check(CLI::IsMember({"conforming", "average"}));
  app.add_option("--quantize", quantize,
                 "8-bit mapping: linear, or log for fields spanning decades")
      ->capture_default_str()
      ->check(CLI::IsMember({"linear", "log"}));
  app.add_option("--compress", compress,
                 "the .q8 bricks: none (raw, memory-mapped), lz4 or zstd (each brick compressed "
                 "on its own with Blosc, constant bricks as one value; decoded once when loaded)")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "lz4", "zstd"}));
  app.add_option("--log-floor", o.logFloor,
                 "log mapping: smallest value kept (default: smallest positive)");
  app.add_option("--nonfinite", nonfinite,
                 "NaN/Inf cells: error, zero, or clamp to the finite range")
      ->capture_default_str()
      ->check(CLI::IsMember({"error", "zero", "clamp"}));
  app.add_flag("--allow-unbalanced", o.allowUnbalanced, "accept 2:1 balance violations");
  app.add_option("--max-memory", maxMemory,
                 "memory budget (e.g. 256M, 8G; default: half of RAM). A file that does not fit "
                 "is converted streamed, a window of blocks at a time, to the same dataset; "
                 "refused only when not even that fits, or with --uniform");
  app.add_option("--threads", o.threads, "worker threads (default: all cores)")
      ->check(CLI::Range(0, 1 << 16));
  app.add_flag("--force", o.force, "replace an existing dataset folder");
  app.add_flag("-q,--quiet", quiet, "no progress display and no summary");
  app.add_flag("-v,--verbose", verbose, "echo the options as a command line");
  if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
  if (o.uniformVdb) o.uniform = true;
  o.vertexMode =
      vertexMode == "average" ? convert::VertexMode::kAverage : convert::VertexMode::kConforming;
  o.quantize = quantize == "log" ? dataset::Mapping::kLog : dataset::Mapping::kLinear;
  o.compress = dataset::parseCodec(compress);
  o.floatCache = !noFloatCache;
  o.nonFinite = nonfinite == "zero"    ? dataset::NonFinitePolicy::kZero
                : nonfinite == "clamp" ? dataset::NonFinitePolicy::kClamp
                                       : dataset::NonFinitePolicy::kError;
  if (!maxMemory.empty()) o.maxMemory = parseSize(maxMemory, "--max-memory");
  if (o.logFloor < 0) throw UsageError("--log-floor must be positive");
  o.progress = !quiet;
  std::string cmd = "amrcast-convert";
  for (int i = 1; i < argc; ++i) cmd += std::string(" ") + argv[i];
  o.commandLine = cmd;
  if (verbose) std::fprintf(stderr, "%s\n", app.config_to_str(true, false).c_str());
  installInterruptHandlers();
  const bool isSeries = inputs.size() > 1 || dataset::isSeriesFolder(o.output);
  if (cli::launchedByMpi()) {
    // Under mpirun a series' files are dealt to the ranks, and one file's blocks.
    render::MpiSession mpi(&argc, &argv);
    render::Communicator& comm = mpi.world();
    try {
      if (!isSeries) {
        o.input = inputs.front();
        o.comm = &comm;
        const convert::ConvertResult r = convert::convertDataset(o);
        if (comm.rank() == 0) printSummary(o, r, quiet);
        return 0;
      }
      series.convert = o;
      series.inputs = inputs;
      series.output = o.output;
      series.progress = !quiet;
      series.comm = &comm;
      return seriesMain(series, quiet);
    } catch (const render::AgreedFailure& f) {
      if (f.reporter()) std::fprintf(stderr, "amrcast-convert: %s\n", f.what());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "amrcast-convert: rank %d: %s\n", comm.rank(), e.what());
      std::fflush(stderr);
      render::MpiSession::abort(1);
    }
  }
  if (isSeries) {
    series.convert = o;
    series.inputs = inputs;
    series.output = o.output;
    series.progress = !quiet;
    return seriesMain(series, quiet);
  }
  for (const char* p : {"--jobs", "--range-per-file"}) {
    if (app.count(p))
      throw UsageError(std::string(p) + ": has no effect on one file (it applies to a series)");
  }
  o.input = inputs.front();
  printSummary(o, convert::convertDataset(o), quiet);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // TBB's workers (the vertex pass) are joined before exit rather than left running while the
  // process ends: LeakSanitizer's exit-time check can crash on threads that exit under it
  // (google/sanitizers#1353), which it did in CI's sanitizer pass on series conversions.
  tbb::task_scheduler_handle workers{tbb::attach{}};
  const int code = amrcast::cli::runTool("amrcast-convert", run, argc, argv);
  tbb::finalize(workers, std::nothrow);
  return code;
}
