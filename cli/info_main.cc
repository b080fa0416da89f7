// amrcast-info: what a FLASH file holds, and whether it is a valid AMR hierarchy.
#include <sys/stat.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

#include "cli/cli_util.h"
#include "common/error.h"
#include "common/folder_handle.h"
#include "common/json_fields.h"
#include "common/progress.h"
#include "dataset/f32_cache.h"
#include "dataset/manifest.h"
#include "dataset/names.h"
#include "dataset/q8_cache.h"
#include "dataset/series.h"
#include "flash/flash_file.h"

namespace {

using amrcast::Hierarchy;
using nlohmann::json;

struct Options {
  std::string input;
  bool json = false;
  bool check = false;
  bool allowUnbalanced = false;
  std::vector<std::string> vars;
};

struct Stats {
  std::string name;
  double min = std::numeric_limits<double>::quiet_NaN(), max = min;
};

// Blocks and leaves at one level.
std::pair<std::int64_t, std::int64_t> levelCounts(const Hierarchy& h, int level) {
  std::int64_t nb = 0, nl = 0;
  for (const amrcast::Block& b : h.blocks) {
    if (b.level == level) {
      ++nb;
      nl += b.leaf ? 1 : 0;
    }
  }
  return {nb, nl};
}

// What --check finds wrong in a dataset folder: every .q8 file fully validated, and every .f32
// file against its .q8 (checksum and every brick), levels.vdb there.
std::vector<std::string> checkDataset(const std::string& folder,
                                      const amrcast::dataset::Manifest& m) {
  std::vector<std::string> problems;
  for (const amrcast::dataset::ManifestVariable& v : m.variables) {
    for (const std::string& f : {v.q8File, v.uniformQ8File}) {
      if (f.empty()) continue;
      try {
        amrcast::dataset::Q8File q(folder + "/" + f);
        if (q.header().variable != v.name)
          problems.push_back(folder + "/" + f + ": holds variable '" + q.header().variable + "'");
        if (f == v.q8File && !v.f32File.empty()) {
          const amrcast::dataset::F32File floats(folder + "/" + v.f32File, q,
                                                 amrcast::dataset::F32File::Verify::kFull);
          for (std::size_t b = 0; b < q.blocks().size(); ++b) floats.brick(b);
        }
      } catch (const amrcast::Error& e) {
        problems.push_back(e.what());
      }
    }
  }
  struct stat vs {};
  if (stat(amrcast::dataset::inFolder(folder, amrcast::dataset::kLevelsVdbFile).c_str(), &vs) != 0)
    problems.push_back(folder + ": levels.vdb is missing");
  return problems;
}

// A series folder: its steps and ranges; with --check every step's dataset as above.
int describeSeries(const Options& o) {
  const amrcast::dataset::Series s = amrcast::dataset::readSeries(o.input);
  std::vector<std::string> problems;
  std::vector<std::string> lines;
  for (std::size_t i = 0; i < s.steps.size(); ++i) {
    const amrcast::dataset::SeriesStep& t = s.steps[i];
    try {
      const amrcast::dataset::Manifest m = amrcast::dataset::readManifest(s.stepFolder(i));
      char line[512];
      std::snprintf(line, sizeof line, "  %-5zu %-12g %-8lld %-6lld %s\n", i, t.time,
                    static_cast<long long>(t.nstep), static_cast<long long>(m.blocks),
                    t.dataset.c_str());
      lines.push_back(line);
      if (o.check)
        for (std::string& p : checkDataset(s.stepFolder(i), m)) problems.push_back(std::move(p));
    } catch (const amrcast::Error& e) {
      problems.push_back(e.what());
    }
  }
  if (o.json) {
    std::printf(
        "%s", amrcast::readTextFile(
                  amrcast::dataset::inFolder(o.input, amrcast::dataset::kSeriesFile), "series.json")
                  .c_str());
  } else {
    std::printf("series:        %s\n", o.input.c_str());
    std::printf("steps:         %zu, %dD, blocks of %lldx%lldx%lld cells, finest cell %g\n",
                s.steps.size(), s.dims, static_cast<long long>(s.blockSize.i),
                static_cast<long long>(s.blockSize.j), static_cast<long long>(s.blockSize.k),
                s.finestCell);
    if (!s.steps.empty())
      std::printf("time:          %g to %g\n", s.steps.front().time, s.steps.back().time);
    std::printf("quantization:  %s\n",
                s.oneQuantization ? "one over the whole series"
                : s.rangePerFile  ? "each file's own (--range-per-file)"
                                  : "not yet one (a conversion is under way or was stopped)");
    std::printf("variables:     %zu (ranges over the whole series)\n", s.variables.size());
    for (const amrcast::dataset::SeriesVariable& v : s.variables)
      std::printf("  %-6s cells [%g, %g], vertices [%g, %g] %s\n", v.name.c_str(), v.cellMin,
                  v.cellMax, v.vertexMin, v.vertexMax, v.mapping.c_str());
    std::printf("  step  time         nstep    blocks dataset\n");
    for (const std::string& l : lines) std::printf("%s", l.c_str());
  }
  for (const std::string& p : problems) std::fprintf(stderr, "amrcast-info: %s\n", p.c_str());
  return problems.empty() ? 0 : 1;
}

// A dataset folder: its manifest, and with --check every .q8 file fully validated.
int describeDataset(const Options& o) {
  // Read whole, as a render reads it, even while a conversion replaces the folder.
  const amrcast::FolderHandle held(o.input);
  const amrcast::dataset::Manifest m = amrcast::dataset::readManifest(held.path());
  std::vector<std::string> problems;
  if (o.check) {
    for (const std::string& p : checkDataset(held.path(), m))
      problems.push_back(amrcast::showUserPaths(p));
  }
  if (o.json) {
    std::printf("%s", m.text.c_str());
  } else {
    std::printf("dataset:       %s\n", o.input.c_str());
    std::printf("converted from %s\n", m.input.path.c_str());
    std::printf(
        "blocks:        %lld (%lld leaves) in %d levels of %lldx%lldx%lld cells, vertex mode %s\n",
        static_cast<long long>(m.blocks), static_cast<long long>(m.leaves), m.levels,
        static_cast<long long>(m.blockSize.i), static_cast<long long>(m.blockSize.j),
        static_cast<long long>(m.blockSize.k), m.vertexMode.c_str());
    std::printf("domain:        [%g, %g] x [%g, %g] x [%g, %g]\n", m.domain.lo.x, m.domain.hi.x,
                m.domain.lo.y, m.domain.hi.y, m.domain.lo.z, m.domain.hi.z);
    if (m.dims == 2)
      std::printf("dimensions:    2D, %s geometry (rendered as a map)\n", m.geometry.c_str());
    std::printf("variables:     %zu\n", m.variables.size());
    for (const amrcast::dataset::ManifestVariable& v : m.variables) {
      const std::string extra =
          (v.f32File.empty()
               ? ""
               : "  " + v.f32File + " " + amrcast::formatBytes(static_cast<double>(v.f32Bytes))) +
          (v.uniformQ8File.empty() ? "" : "  " + v.uniformQ8File) +
          (v.derived.empty() ? "" : "  derived: " + v.derived);
      std::printf("  %-6s [%g, %g] %s  %s %s%s\n", v.name.c_str(), v.vertexMin, v.vertexMax,
                  v.mapping.c_str(), v.q8File.c_str(),
                  amrcast::formatBytes(static_cast<double>(v.q8Bytes)).c_str(), extra.c_str());
    }
    std::printf(
        "storage:       8-bit cache is %.3f%% of the 8-bit uniform %s (amrcast-report storage)\n",
        100.0 / m.storage.ratioUniformU8ToQ8, m.dims == 2 ? "plane" : "mesh");
  }
  for (const std::string& p : problems) std::fprintf(stderr, "amrcast-info: %s\n", p.c_str());
  return problems.empty() ? 0 : 1;
}

int run(int argc, char** argv) {
  Options o;
  CLI::App app{
      "Describes a FLASH/PARAMESH HDF5 file: blocks, leaves, levels, block size, domain, time,\n"
      "variables with their ranges over leaf blocks, and the size of a uniform mesh at the\n"
      "finest level. Blocks are numbered from 1 and levels are PARAMESH refine levels (1 =\n"
      "root), as in the file. --check validates every rule of the AMR hierarchy (geometry,\n"
      "gid links, tiling, 2:1 balance, finite values) and exits 1 listing each violation.\n"
      "For a dataset folder written by amrcast-convert it prints the manifest (--json: as is);\n"
      "--check then validates every .q8 file (sizes, offsets, checksum). For a series folder it\n"
      "prints the steps and the series' ranges (--json: series.json), and --check validates\n"
      "every step's dataset.",
      "amrcast-info"};
  app.add_option(
         "input", o.input,
         "FLASH HDF5 file (plot or checkpoint, format 7-9), a dataset folder or a series folder")
      ->required();
  app.add_flag("--json", o.json, "print one JSON object instead of text");
  app.add_flag("--check", o.check, "validate; exit 1 and list the violations if any");
  app.add_flag("--allow-unbalanced", o.allowUnbalanced, "accept 2:1 balance violations");
  app.add_option("--vars", o.vars, "variables to compute ranges for (default: all)")
      ->delimiter(',');
  if (const int code = amrcast::cli::parse(app, argc, argv); code >= 0) return code;
  struct stat st {};
  if (stat(o.input.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    return amrcast::dataset::isSeriesFolder(o.input) ? describeSeries(o) : describeDataset(o);

  amrcast::flash::ReadOptions ro;
  ro.variables = o.vars;
  // Ranges from one streaming pass: bounded memory on files of any size.
  ro.loadFields = false;
  ro.scanFields = true;
  ro.validate.allowUnbalanced = o.allowUnbalanced;
  amrcast::flash::FlashData d;
  try {
    d = amrcast::flash::readFlash(o.input, ro);
  } catch (const amrcast::FormatError& e) {
    if (!o.json) throw;
    // --json still answers with one object: the file is not valid, and why (exit 1).
    const json j = {
        {"path", o.input},
        {"kind", "flash"},
        {"valid", false},
        {"violations", {{{"block", nullptr}, {"rule", "unreadable"}, {"message", e.what()}}}}};
    std::printf("%s\n", j.dump(2).c_str());
    std::fprintf(stderr, "amrcast-info: %s\n", e.what());
    return 1;
  }
  const amrcast::flash::FlashInfo& info = d.info;
  const Hierarchy& h = d.hierarchy;

  std::vector<Stats> stats;
  for (const amrcast::flash::VariableRange& r : d.ranges) {
    Stats s;
    s.name = r.name;
    if (r.min <= r.max) {
      s.min = r.min;
      s.max = r.max;
    }
    stats.push_back(s);
  }

  const int nLevels = d.usable ? h.levelCount() : 0;
  amrcast::Index3 uniform{0, 0, 0};
  if (d.usable) {
    uniform = h.levelBlocks(nLevels - 1);
    for (int a = 0; a < 3; ++a) uniform[a] *= h.blockCells[a];
  }
  const double uniformCells = static_cast<double>(uniform.i) * uniform.j * uniform.k;
  const double uniformVertices = static_cast<double>(uniform.i + 1) *
                                 (h.dims >= 2 ? uniform.j + 1 : 1) *
                                 (h.dims >= 3 ? uniform.k + 1 : 1);
  const bool valid = d.violations.empty();

  if (o.json) {
    json j;
    j["path"] = o.input;
    j["kind"] = "flash";
    j["file_type"] = info.fileType();
    j["format_version"] = info.formatVersion;
    j["flash_version"] = info.flashVersion;
    j["setup_call"] = info.setupCall;
    j["dimensionality"] = info.dims;
    j["grid_unit"] = amrcast::flash::toString(info.gridUnit);
    if (info.processorGrid.i > 0)
      j["processor_grid"] = {info.processorGrid.i, info.processorGrid.j, info.processorGrid.k};
    j["geometry"] = info.geometry();
    j["face_variables"] = info.faceVariables;
    j["particles"] = info.particles;
    j["stretching"] = info.stretching();
    j["precision"] = amrcast::flash::toString(info.precision);
    j["geometry_precision"] = amrcast::flash::toString(info.geometryPrecision);
    j["blocks"] = info.blockCount;
    j["leaves"] = d.usable ? h.leafCount() : 0;
    j["levels"] = nLevels;
    j["level_min"] = nLevels ? 1 : 0;
    j["level_max"] = nLevels;
    j["block_size"] = {info.blockCells.i, info.blockCells.j, info.blockCells.k};
    j["time"] = info.time;
    j["dt"] = info.dt;
    j["nstep"] = info.nstep;
    if (d.usable) {
      json levels = json::array();
      for (int l = 0; l < nLevels; ++l) {
        const auto [nb, nl] = levelCounts(h, l);
        const amrcast::Vec3 dx = h.cellSize(l);
        levels.push_back(
            {{"level", l + 1}, {"blocks", nb}, {"leaves", nl}, {"cell_size", {dx.x, dx.y, dx.z}}});
      }
      j["per_level"] = levels;
      j["root_blocks"] = {h.rootBlocks.i, h.rootBlocks.j, h.rootBlocks.k};
      j["domain"] = {{"lo", {h.domain.lo.x, h.domain.lo.y, h.domain.lo.z}},
                     {"hi", {h.domain.hi.x, h.domain.hi.y, h.domain.hi.z}}};
      j["uniform"] = {{"cells", {uniform.i, uniform.j, uniform.k}},
                      {"cell_count", uniformCells},
                      {"vertex_count", uniformVertices},
                      {"bytes_float32", uniformCells * 4},
                      {"bytes_uint8", uniformCells}};
    }
    j["variables"] = info.variables;
    j["variable_count"] = info.variables.size();
    json ranges = json::array();
    for (const Stats& s : stats) {
      ranges.push_back({{"name", s.name},
                        {"min", std::isnan(s.min) ? json(nullptr) : json(s.min)},
                        {"max", std::isnan(s.max) ? json(nullptr) : json(s.max)}});
    }
    j["ranges"] = ranges;
    j["valid"] = valid;
    json v = json::array();
    for (const amrcast::Violation& x : d.violations) {
      v.push_back({{"block", x.block >= 0 ? json(x.block + 1) : json(nullptr)},
                   {"rule", x.rule},
                   {"message", x.toString()}});
    }
    j["violations"] = v;
    j["volume_tools"] = info.dims == 3 ? (info.geometry() == "cartesian" ? "ok" : "needs Cartesian")
                        : info.dims == 2 ? "maps"
                                         : "needs a 2D or 3D dataset";
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("file:          %s\n", o.input.c_str());
    std::printf("format:        FLASH %s file, format version %d%s%s, %s\n",
                info.fileType().c_str(), info.formatVersion,
                info.flashVersion.empty() ? "" : ", written by ", info.flashVersion.c_str(),
                amrcast::flash::toString(info.precision));
    std::printf("dimensions:    %dD%s\n", info.dims,
                info.dims == 3   ? ""
                : info.dims == 2 ? " (converted, and rendered as maps)"
                                 : " (conversion and rendering need a 2D or 3D dataset)");
    std::string grid = amrcast::flash::toString(info.gridUnit);
    if (info.processorGrid.i > 0) {
      grid += " (iprocs x jprocs x kprocs = " + std::to_string(info.processorGrid.i) + "x" +
              std::to_string(info.processorGrid.j) + "x" + std::to_string(info.processorGrid.k) +
              ")";
    }
    std::printf("grid unit:     %s\n", grid.c_str());
    std::string coords;
    if (info.dims == 2 && info.geometry() != "cartesian") {
      try {
        const auto names = amrcast::dataset::coordinateNames(info.geometry());
        coords = " (a map in " + names[0] + ", " + names[1] + ")";
      } catch (const amrcast::Error&) {
        coords = " (unknown: conversion refuses it)";
      }
    } else if (info.geometry() != "cartesian") {
      coords = " (conversion and rendering need Cartesian in 3D)";
    }
    std::printf("geometry:      %s%s\n", info.geometry().c_str(), coords.c_str());
    if (!info.stretching().empty()) {
      std::printf("stretched:     %s (conversion and rendering need uniform cells)\n",
                  info.stretching().c_str());
    }
    std::printf(
        "block size:    %lld x %lld x %lld cells\n", static_cast<long long>(info.blockCells.i),
        static_cast<long long>(info.blockCells.j), static_cast<long long>(info.blockCells.k));
    if (d.usable) {
      std::printf("domain:        [%g, %g] x [%g, %g] x [%g, %g]\n", h.domain.lo.x, h.domain.hi.x,
                  h.domain.lo.y, h.domain.hi.y, h.domain.lo.z, h.domain.hi.z);
      std::printf("root blocks:   %lld x %lld x %lld\n", static_cast<long long>(h.rootBlocks.i),
                  static_cast<long long>(h.rootBlocks.j), static_cast<long long>(h.rootBlocks.k));
      std::printf("blocks:        %zu (%lld leaves) in %d levels\n", h.blocks.size(),
                  static_cast<long long>(h.leafCount()), nLevels);
      std::printf("  %-6s %8s %8s  %s\n", "level", "blocks", "leaves", "cell size");
      for (int l = 0; l < nLevels; ++l) {
        const auto [nb, nl] = levelCounts(h, l);
        const amrcast::Vec3 dx = h.cellSize(l);
        char cell[96];
        if (dx.x == dx.y && (info.dims < 3 || dx.y == dx.z)) {
          std::snprintf(cell, sizeof cell, "%g", dx.x);
        } else if (info.dims < 3) {
          std::snprintf(cell, sizeof cell, "%g x %g", dx.x, dx.y);
        } else {
          std::snprintf(cell, sizeof cell, "%g x %g x %g", dx.x, dx.y, dx.z);
        }
        std::printf("  %-6d %8lld %8lld  %s\n", l + 1, static_cast<long long>(nb),
                    static_cast<long long>(nl), cell);
      }
    } else {
      std::printf("blocks:        %lld (geometry unusable, see below)\n",
                  static_cast<long long>(info.blockCount));
    }
    std::printf("time:          %g (step %lld)\n", info.time, static_cast<long long>(info.nstep));
    std::printf("variables:     %zu\n", info.variables.size());
    for (const Stats& s : stats)
      std::printf("  %-6s min %-14.7g max %.7g\n", s.name.c_str(), s.min, s.max);
    auto list = [](const std::vector<std::string>& v) {
      std::string s;
      for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
      return s;
    };
    if (!info.faceVariables.empty())
      std::printf("face-centred:  %s (not converted)\n", list(info.faceVariables).c_str());
    if (!info.particles.empty())
      std::printf("particles:     %s (not converted)\n", list(info.particles).c_str());
    if (d.usable) {
      std::printf(
          "uniform mesh:  %lld x %lld x %lld cells at the finest level: %s as float32, %s as "
          "uint8\n",
          static_cast<long long>(uniform.i), static_cast<long long>(uniform.j),
          static_cast<long long>(uniform.k), amrcast::formatBytes(uniformCells * 4).c_str(),
          amrcast::formatBytes(uniformCells).c_str());
    }
    if (valid) {
      std::printf("valid:         yes\n");
    } else {
      std::printf("valid:         no, %zu violation(s)%s\n", d.violations.size(),
                  o.check ? "" : " (run with --check to list them)");
    }
  }
  if (o.check && !valid) {
    for (const amrcast::Violation& x : d.violations) {
      std::fprintf(stderr, "amrcast-info: %s: %s\n", o.input.c_str(), x.toString().c_str());
    }
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return amrcast::cli::runTool("amrcast-info", run, argc, argv);
}
