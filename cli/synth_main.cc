// amrcast-synth: writes synthetic FLASH files (bow shock, Sedov, slab, random trees).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cli/cli_util.h"
#include "common/error.h"
#include "flash/flash_file.h"
#include "synth/datasets.h"

namespace {

struct Options {
  std::string kind;
  std::string output;
  int levels = -1;  // -1: the kind's default
  int series = 0;   // sedov: that many files in time
  std::int64_t blocks = -1;
  std::string blockSize = "8";
  std::uint64_t seed = 0;
  int dims = 3;
  std::string roots = "1";
  std::string precision = "float32";
  std::string grid = "paramesh";
  int formatVersion = 9;
  bool force = false;
  bool quiet = false;
};

amrcast::Hierarchy sedov(const Options& o, amrcast::Index3 cells, double radius, double strength) {
  amrcast::synth::SedovOptions s;
  s.dims = o.dims;
  for (int a = o.dims; a < 3; ++a) cells[a] = 1;
  s.blockCells = cells;
  if (o.levels > 0) s.levels = o.levels;
  if (o.blocks > 0) s.maxBlocks = o.blocks;
  s.shellRadius = radius;
  s.shellStrength = strength;
  return amrcast::synth::sedov(s);
}

void report(const Options& o, const std::string& path, const amrcast::Hierarchy& h) {
  if (o.quiet) return;
  std::printf("%s: %s, %zu blocks (%lld leaves) in %d levels, %zu variables\n", path.c_str(),
              o.kind.c_str(), h.blocks.size(), static_cast<long long>(h.leafCount()),
              h.levelCount(), h.variables.size());
}

int run(int argc, char** argv) {
  Options o;
  CLI::App app{
      "Writes a synthetic FLASH/PARAMESH HDF5 file.\n\n"
      "Kinds:\n"
      "  bowshock  the paper's test case: a solar-wind bow shock ahead of a blunt body,\n"
      "            8 variables (dens pres velx vely velz magx magy magz), by default exactly\n"
      "            361 blocks of 8^3 cells in 7 levels, refined along the shock, 2:1 balanced\n"
      "  sedov     a spherical blast wave (dens pres temp); --dims 2 for a 2D file\n"
      "  slab      dens = 1 inside [-0.5,0.5]^3, 0 outside, in [-1,1]^3: exact render answers\n"
      "  random    a seeded random 2:1-balanced tree (dens pres) of any block size and depth\n",
      "amrcast-synth"};
  app.add_option("kind", o.kind, "bowshock | sedov | slab | random")
      ->required()
      ->check(CLI::IsMember({"bowshock", "sedov", "slab", "random"}));
  app.add_option("-o,--output", o.output, "FLASH file to write")->required();
  app.add_option("--levels", o.levels,
                 "refinement levels, root included (bowshock 7, sedov 5, slab 1, random 4)")
      ->check(CLI::Range(1, 30));
  app.add_option("--blocks", o.blocks,
                 "bowshock: exact block count, parents included (361); sedov/random: upper bound")
      ->check(CLI::Range(1, 1 << 30));
  app.add_option("--block-size", o.blockSize, "cells per block edge: N or NXxNYxNZ")
      ->capture_default_str();
  app.add_option("--seed", o.seed, "random seed (bowshock: 0 = the smooth reference shock)")
      ->capture_default_str();
  app.add_option("--dims", o.dims,
                 "dimensionality: 3, or 2 for bowshock (its z = 0 plane), sedov and random")
      ->capture_default_str()
      ->check(CLI::Range(1, 3));
  app.add_option("--roots", o.roots, "random: root blocks, N or NXxNYxNZ")->capture_default_str();
  app.add_option("--precision", o.precision, "float32 (plot file) or float64 (checkpoint)")
      ->capture_default_str()
      ->check(CLI::IsMember({"float32", "float64"}));
  app.add_option("--format-version", o.formatVersion,
                 "FLASH file format version: 9, 8 or 7 (FLASH 2)")
      ->capture_default_str()
      ->check(CLI::IsMember({7, 8, 9}));
  app.add_option("--grid", o.grid,
                 "paramesh, or uniform: FLASH's Uniform Grid layout (one level; --roots is the "
                 "processor grid; kinds random, sedov, slab)")
      ->capture_default_str()
      ->check(CLI::IsMember({"paramesh", "uniform"}));
  app.add_option("--series", o.series,
                 "sedov: write N plot files of the blast wave growing in time, named "
                 "OUTPUT_hdf5_plt_cnt_0000 ... (FLASH's names): the shell's radius grows as "
                 "t^0.4, its strength falls, and the mesh follows it")
      ->check(CLI::Range(1, 100000));
  app.add_flag("--force", o.force, "replace an existing output file");
  app.add_flag("-q,--quiet", o.quiet, "print nothing on success");
  if (const int code = amrcast::cli::parse(app, argc, argv); code >= 0) return code;

  if (o.series > 0 && o.kind != "sedov")
    throw amrcast::UsageError("--series: only the sedov kind evolves in time, not " + o.kind);
  amrcast::Index3 cells = amrcast::cli::parseTriple(o.blockSize, "--block-size");
  const bool uniformGrid = o.grid == "uniform";
  if (uniformGrid) {
    if (o.kind == "bowshock")
      throw amrcast::UsageError(
          "--grid uniform: the bow shock is adaptive; use random, sedov "
          "or slab");
    if (o.levels > 1)
      throw amrcast::UsageError("--grid uniform: a Uniform Grid has one level, not --levels " +
                                std::to_string(o.levels));
    o.levels = 1;
  }
  amrcast::Hierarchy h;
  if (o.kind == "bowshock") {
    amrcast::synth::BowShockOptions b;
    b.dims = o.dims;
    for (int a = o.dims; a < 3; ++a) cells[a] = 1;
    if (o.levels > 0) b.levels = o.levels;
    if (o.blocks > 0) b.blocks = o.blocks;
    b.blockCells = cells;
    b.seed = o.seed;
    h = amrcast::synth::bowShock(b);
  } else if (o.kind == "sedov") {
    h = sedov(o, cells, 0.35, 1);
  } else if (o.kind == "slab") {
    amrcast::synth::SlabOptions s;
    s.blockCells = cells;
    if (o.levels > 0) s.levels = o.levels;
    h = amrcast::synth::slab(s);
  } else {
    amrcast::synth::RandomOptions r;
    r.dims = o.dims;
    for (int a = o.dims; a < 3; ++a) cells[a] = 1;
    r.blockCells = cells;
    r.rootBlocks = amrcast::cli::parseTriple(o.roots, "--roots");
    if (o.levels > 0) r.levels = o.levels;
    if (o.blocks > 0) r.maxBlocks = o.blocks;
    r.seed = o.seed == 0 ? 1 : o.seed;
    h = amrcast::synth::randomTree(r);
  }

  amrcast::flash::WriteOptions w;
  w.precision = o.precision == "float64" ? amrcast::flash::Precision::kFloat64
                                         : amrcast::flash::Precision::kFloat32;
  w.formatVersion = o.formatVersion;
  w.overwrite = o.force;
  if (uniformGrid) w.grid = amrcast::flash::GridUnit::kUniformGrid;
  std::string call = "amrcast-synth";
  for (int i = 1; i < argc; ++i) call += std::string(" ") + argv[i];
  w.setupCall = call;
  if (o.series == 0) {
    amrcast::flash::writeFlash(o.output, h, w);
    report(o, o.output, h);
    return 0;
  }
  // The blast wave in time: radius ∝ t^0.4 (Sedov–Taylor), its excess falling as the shell
  // sweeps up more volume; the mesh refines around the shell, so it regrids every step.
  for (int s = 0; s < o.series; ++s) {
    const double f = static_cast<double>(s + 1) / o.series;
    const double radius = std::max(0.1, 0.7 * std::pow(f, 0.4));
    w.time = 0.05 * f;
    w.nstep = 10 * (s + 1);
    h = sedov(o, cells, radius, std::pow(0.35 / radius, 1.5));
    char name[32];
    std::snprintf(name, sizeof name, "_hdf5_plt_cnt_%04d", s);
    const std::string path = o.output + name;
    amrcast::flash::writeFlash(path, h, w);
    report(o, path, h);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return amrcast::cli::runTool("amrcast-synth", run, argc, argv);
}
