// What a scene needs of a dataset folder (DESIGN §7): one variable, the blocks at or above the
// level cap (parents stand in below it), only those inside the view whose value range the
// transfer function makes visible — as 8-bit bricks mapped from the .q8 cache or float
// bricks from levels.vdb; or the uniform mesh as one brick.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "dataset/q8_cache.h"
#include "render/camera.h"
#include "render/partition.h"
#include "render/transfer_function.h"

namespace amrcast::render {

enum class Form { kAdaptive, kUniform };
enum class DataKind { kQ8, kFloat };

struct VolumeBlock {
  Box3 box;
  Vec3 cell;     // cell size
  Index3 verts;  // brick vertices per axis
  Index3 coord;  // block coordinates at its level
  int level = 0;
  bool sampled = false;  // a leaf, or a parent at the level cap: rays sample it
  bool visible = false;  // sampled and not culled: some rank holds it
  bool loaded = false;   // its brick is here (this rank holds it)
  bool upperClosed[3] = {false, false, false};  // the box's upper face is the domain's
  std::array<int, 8> children{-1, -1, -1, -1, -1, -1, -1, -1};
  std::uint8_t qmin = 0, qmax = 255;
  const std::uint8_t* q8 = nullptr;   // into the mapped cache, or ownedQ8
  std::vector<std::uint8_t> ownedQ8;  // a copied sub-box (a rank's uniform subdomain)
  std::vector<float> values;          // float data
};

// Whether the plane axis = value cuts the block: boxes are half-open, closed at the domain's
// upper faces (the slice maps' rule, slice.h).
inline bool cutsPlane(const VolumeBlock& b, int axis, double value) {
  return value >= b.box.lo[axis] &&
         (value < b.box.hi[axis] || (b.upperClosed[axis] && value == b.box.hi[axis]));
}

struct Volume {
  Box3 domain;
  double finestCell = 1;  // smallest cell edge of the dataset (the default reference length)
  Vec3 finestCellSize;    // the finest level's cell
  Form form = Form::kAdaptive;
  dataset::Quantizer quantizer;
  double valueMin = 0, valueMax = -1;  // float data: the range of its vertex values; else empty
  std::vector<VolumeBlock> blocks;
  std::vector<int> roots;
  Index3 uniformCells;    // uniform form: cells of the whole lattice
  Index3 partitionGrid;   // uniform form: what the k-d partition splits (cells, or tiles)
  KdPartition partition;  // uniform form: the k-d subdomains the ranks loaded (1 unsplit)
  // Uniform form: what those subdomains balance. One brick (float data, or a dense cache written
  // before tiling) is split into equal cells whatever LoadOptions::subdomains asks.
  Subdomains subdomains = Subdomains::kEqual;
  std::shared_ptr<dataset::Q8File> cache;  // keeps the mapping alive
};

struct LoadOptions {
  Form form = Form::kAdaptive;
  DataKind data = DataKind::kQ8;
  int maxLevel = -1;  // 0-based level cap; -1: none
  bool cull = true;
  // This rank's share (DESIGN §6): the adaptive form's visible blocks dealt by `distribution`,
  // the uniform form's k-d subdomain (with one ghost vertex layer). Only that is read.
  int rank = 0, ranks = 1;
  Distribution distribution = Distribution::kCost;
  Subdomains subdomains = Subdomains::kBalanced;  // the uniform form's, when tiled
  // A slice map (slice.h): only the blocks the plane `axis = sliceValue` cuts are loaded, and
  // opacity does not cull (a map shows every value). -1: a volume render.
  int sliceAxis = -1;
  double sliceValue = 0;
};

struct LoadStats {
  std::int64_t blocks = 0;      // in the dataset
  std::int64_t candidates = 0;  // sampled at this level cap
  std::int64_t loaded = 0;
  std::int64_t culledOpacity = 0;  // value range invisible under the transfer function
  std::int64_t culledView = 0;     // outside the view
  std::int64_t belowCap = 0;       // finer than --max-level
  std::int64_t otherRanks = 0;     // visible, but held by another rank
  std::uint64_t bytesRead = 0;     // brick bytes loaded
  double seconds = 0;
};

// The transfer function as the renderer samples q8 data: 256 entries, entry q at
// quantizer.dequantize(q).
std::array<Rgba, 256> tableFor(const TransferFunction& tf, const dataset::Quantizer& q);

Volume loadVolume(const std::string& folder, const std::string& variable,
                  const LoadOptions& options, const TransferFunction& tf, const Camera& camera,
                  LoadStats* stats);
// For several views (batch rendering): a block is culled by view only when no view sees it;
// the cost distribution uses the first view.
Volume loadVolume(const std::string& folder, const std::string& variable,
                  const LoadOptions& options, const TransferFunction& tf,
                  const std::vector<Camera>& views, LoadStats* stats);

}  // namespace amrcast::render
