// timings.json, what amrcast-render writes about a run (docs/reports.md): the job, the dataset's
// geometry, the visible blocks the scaling model redistributes, and per view the per-rank
// timings. One type writes it (the renderer) and reads it (the reports), with every field a
// report uses checked before it is trusted.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "render/parallel_render.h"
#include "render/render_job.h"

namespace amrcast::render {

struct ViewRecord {
  int view = 0;
  std::string output, png;  // as given on the command line (numbered in a batch)
  std::string camera;       // as command-line options
  std::string cameraText;   // as a camera file
  std::vector<RankTimings> ranks;
  // The slowest rank's times (paper Fig. 7: render + composite, read excluded), counts summed;
  // set by summarize().
  double renderSeconds = 0, compositeSeconds = 0, totalSeconds = 0;
  std::uint64_t samples = 0, segments = 0;
  void summarize();
};

// A visible block (sampled, not culled) as the renderer saw it.
struct VisibleBlock {
  int index = 0, level = 0;
  Index3 coord;
  Box3 box;
};

struct DatasetRecord {
  Box3 domain;
  int levels = 1;
  std::int64_t blocks = 0;
  Index3 blockSize, uniformCells;  // the uniform mesh in cells
  double finestCell = 0;
  std::string vertexMode;
};

// One rank's record, as gathered to rank 0 under mpirun.
nlohmann::json toJson(const RankTimings& t);
RankTimings rankFromJson(const std::string& text, const std::string& where);

struct RunRecord {
  std::string command;
  RenderJob settings;
  LoadStats blocks;  // the counts (total, candidates, loaded, culled, below the cap)
  std::uint64_t bytesRead = 0;
  double loadSeconds = 0;
  DatasetRecord dataset;
  std::vector<VisibleBlock> visible;
  std::vector<ViewRecord> views;

  // A single view's record is also merged at the top level.
  nlohmann::json toJson() const;
  std::string toText() const { return toJson().dump(1) + "\n"; }
  // Throws FormatError naming `where` and the field: "t.json: views[1].ranks[0].render_s: …".
  static RunRecord parse(const std::string& text, const std::string& where);
  static RunRecord read(const std::string& path);
};

}  // namespace amrcast::render
