// The runs the reports compare: each view of each timings.json (render/run_record.h, the one
// reader and writer of the file) as a flat record.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "render/camera.h"
#include "render/run_record.h"

namespace amrcast::report {

// One rank's timings, as timings.json holds them (render/run_record.h).
using RankRecord = render::RankTimings;

using render::VisibleBlock;

// One rendered view of one run.
struct ViewRun {
  std::string file;  // the timings.json it came from
  std::string command;
  // Settings.
  std::string form, sampling, data, distribution, compositor, imagePartition, vertexMode;
  std::string integration = "point";
  std::string subdomains = "equal";  // the uniform form's k-d subdomains: balanced | equal
  double stepFactor = 1, earlyTermination = 1;
  bool reference = false;
  int ranks = 1;
  double segmentBuffer = 0;
  // Dataset.
  Box3 domain;
  int levels = 1;
  Index3 uniformCells;
  double finestCell = 0;
  std::vector<VisibleBlock> visible;
  // The view.
  int view = 0, views = 1;
  std::string output;  // its EXR, resolved against the timings file's folder when relative
  render::Camera camera;
  double renderSeconds = 0, compositeSeconds = 0, totalSeconds = 0;  // slowest rank
  std::uint64_t samples = 0, segments = 0;
  std::vector<RankRecord> rankRecords;
  // What must agree between runs a report compares (checkComparable).
  std::string dataset;  // the dataset's geometry (domain, levels, blocks, block size)
  std::string var;
  std::string transferFunction;  // --tf, --cmap, --opacity, --scale, --range, --reference-length
  std::string otherSettings;     // shade, level cap, threads, overlay, parallel options

  // "uniform form, uniform sampling" — the paper's case names.
  std::string caseName() const;
  // Every setting that changes the image or its cost, for naming a point of a sweep.
  std::string settingName() const;
};

// Refuses (UsageError naming the field, its two values and their files) runs that do not share
// dataset, variable, camera and transfer function; `allButRanks` (scaling) also every setting
// but P within each case. A report of mixed runs would compare unlike things.
enum class Comparison { kSameScene, kAllButRanks };
void checkComparable(const std::vector<ViewRun>& runs, Comparison kind);

// All views of one timings.json. Throws FormatError naming the file and the field.
std::vector<ViewRun> viewRuns(const render::RunRecord& run, const std::string& where);
std::vector<ViewRun> readTimings(const std::string& path);
std::vector<ViewRun> parseTimings(const std::string& text, const std::string& where);

}  // namespace amrcast::report
