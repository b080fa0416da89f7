// amrcast-convert: FLASH file → dataset folder (vertex grids, 8-bit cache, optional uniform mesh).
#include <CLI/CLI.hpp>

#include <cstdio>

#include "cli/cli_util.h"
#include "common/error.h"
#include "common/progress.h"
#include "convert/conversion.h"
#include "dataset/manifest.h"

namespace {

using namespace amrcast;

int run(int argc, char** argv) {
  convert::ConvertOptions o;
  std::string vertexMode = "conforming", quantize = "linear", nonfinite = "error", maxMemory;
  bool quiet = false, verbose = false;
  CLI::App app{
      "Converts a 3D FLASH/PARAMESH HDF5 file into an amrcast dataset folder:\n"
      "  manifest.json  provenance, options, levels, value ranges, output sizes, storage table\n"
      "  levels.vdb     per-level vertex FloatGrids <var>.L<level> and topology Int32Grids "
      "blocks.L<level>\n"
      "  <var>.q8       the 8-bit brick cache ((n+1)^3 bytes per block; docs/formats.md)\n"
      "  uniform-<var>.q8 / .vdb  with --uniform / --uniform-vdb: the field on the finest lattice\n"
      "The folder is written under a temporary name and renamed when complete; an existing\n"
      "dataset is replaced only with --force.",
      "amrcast-convert"};
  app.add_option("input", o.input, "FLASH HDF5 file (3D)")->required();
  app.add_option("-o,--output", o.output, "dataset folder to write")->required();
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
  app.add_option("--log-floor", o.logFloor,
                 "log mapping: smallest value kept (default: smallest positive)");
  app.add_option("--nonfinite", nonfinite,
                 "NaN/Inf cells: error, zero, or clamp to the finite range")
      ->capture_default_str()
      ->check(CLI::IsMember({"error", "zero", "clamp"}));
  app.add_flag("--allow-unbalanced", o.allowUnbalanced, "accept 2:1 balance violations");
  app.add_option("--max-memory", maxMemory,
                 "refuse work needing more memory (e.g. 8G; default: half of RAM)");
  app.add_option("--threads", o.threads, "worker threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--force", o.force, "replace an existing dataset folder");
  app.add_flag("-q,--quiet", quiet, "no progress display and no summary");
  app.add_flag("-v,--verbose", verbose, "echo the options as a command line");
  if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
  if (o.uniformVdb) o.uniform = true;
  o.vertexMode =
      vertexMode == "average" ? convert::VertexMode::kAverage : convert::VertexMode::kConforming;
  o.quantize = quantize == "log" ? dataset::Mapping::kLog : dataset::Mapping::kLinear;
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
  convert::ConvertResult r = convert::convertDataset(o);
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
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return amrcast::cli::runTool("amrcast-convert", run, argc, argv);
}
