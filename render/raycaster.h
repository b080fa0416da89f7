// Ray casting (DESIGN §5), in object order: the sampled blocks are walked front to back
// (visibility_order.h); each is marched on its own, for every pixel of its footprint whose ray
// crosses it, into a ray segment (premultiplied RGBA and its depth), and each pixel composites
// its segments front to back ("over", paper §3.1.2). Uniform sampling uses one step for
// the whole image, adaptive sampling h_ℓ × factor in a level-ℓ block; samples sit at t_k = k·Δ
// along the ray and are weighted by the length they stand for, so that a constant field
// integrates exactly at any step and any block layout. Under pre-integration (preintegration.h)
// the field is evaluated at a block's exact entry and exit as well, and each interval between
// two values is integrated through the transfer function.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "common/image.h"
#include "common/large_buffer.h"
#include "render/camera.h"
#include "render/preintegration.h"
#include "render/transfer_function.h"
#include "render/volume.h"

namespace amrcast::render {

enum class Sampling { kAdaptive, kUniform };

// The block-edge overlay (the paper's Fig. 5): edges drawn depth-correct where a ray enters a
// block near two of its faces.
struct Overlay {
  bool on = false;
  bool all = false;                              // every sampled block, not only the visible ones
  int minLevel = 0, maxLevel = 1 << 20;          // 0-based, inclusive
  float color[4] = {0.85f, 0.85f, 0.85f, 0.8f};  // sRGB display colour, opacity
  double width = 1.5;                            // pixels
  bool draws(const VolumeBlock& b) const {
    return on && (all ? b.sampled : b.visible) && b.level >= minLevel && b.level <= maxLevel;
  }
};

struct RenderOptions {
  Sampling sampling = Sampling::kAdaptive;
  double stepFactor = 1.0;  // Δ = cell size × factor
  // Point: each sample stands for the length around it. Preintegrated (preintegration.h): each
  // interval between samples, and a block's chord from its exact entry to its exact exit.
  Integration integration = Integration::kPoint;
  double earlyTermination = 1.0;  // stop a ray at this opacity; ≥ 1: never
  double referenceLength = 0;     // opacity is per this length; 0: the finest cell size
  bool shade = false;             // analytic trilinear gradient, headlight
  Overlay overlay;                // block edges, depth-correct
  double maxSamples = 2e11;       // refuse renders that would take more samples
  int threads = 0;                // 0: all cores
  bool simd = true;               // the AVX2 inner loop for 8-bit bricks, where the CPU has it
  // Point integration: sample an 8-bit block's chord only where it meets the box of the cells
  // the transfer function can make visible (occupancy.h); the image is the same either way.
  bool skipEmpty = true;
};

// What casting one block cost (castBlocks): the scaling model's per-block calibration.
struct BlockCost {
  int block = 0;  // index into Volume::blocks
  double seconds = 0;
  std::uint64_t samples = 0, segments = 0;
};

struct RenderStats {
  std::uint64_t rays = 0;  // rays that met the domain where some block's footprint lies
  std::uint64_t samples = 0;
  std::uint64_t segments = 0;
  double seconds = 0;
  // renderVolume and castBlocks: the time of what does not grow with the pixels (the tables
  // and the tiles' blocks); renderVolume: the thread time of the tiles (summed over the
  // threads), which grows with the pixels and does not depend on what else runs at the same
  // time, as `seconds` does.
  double setupSeconds = 0, tileSeconds = 0;
  std::vector<BlockCost> blocks;  // castBlocks only, in the order cast
};

// Starts renderVolume's thread pool on a thread of its own, so that its start-up overlaps the
// work before the first render (reading the manifest, mapping the cache): TBB's first parallel
// loop in a process takes about 3 ms here, loading its libraries and creating its workers.
// Nothing is started for threads = 1. Joined when destroyed.
class ThreadPoolWarmUp {
 public:
  explicit ThreadPoolWarmUp(int threads);
  ~ThreadPoolWarmUp();
  ThreadPoolWarmUp(const ThreadPoolWarmUp&) = delete;
  ThreadPoolWarmUp& operator=(const ThreadPoolWarmUp&) = delete;

 private:
  std::thread thread_;
};

// What a render works out before it casts (the transfer function's tables, the step tables,
// the pre-integration tables, the boxes of each block's visible cells), kept for the next
// render: the views of a batch share them. Rebuilt when the volume, the transfer function or
// the options they depend on (integration, sampling, step factor, reference length, shading,
// skipping) differ from the last render's; the boxes, which depend on the volume and the
// transfer function alone, are kept across options (--target-psnr's probes share them). Made
// for one loaded volume (it knows the volume by its address); renders may use it side by side.
class RenderCache {
 public:
  RenderCache();
  ~RenderCache();
  RenderCache(const RenderCache&) = delete;
  RenderCache& operator=(const RenderCache&) = delete;
  struct State;  // raycaster.cc
  State& state() { return *state_; }

 private:
  std::unique_ptr<State> state_;
};

// Throws UsageError (before any work) when the step would need more than maxSamples. With a
// cache, the tables of the last render through it are reused where they apply.
Image renderVolume(const Volume& volume, const Camera& camera, const TransferFunction& tf,
                   const RenderOptions& options, RenderStats* stats = nullptr,
                   RenderCache* cache = nullptr);
// The same image over only the tiles that hold blocks: its pixels, and where they sit in the
// frame ([*x0, *x0 + width) × [*y0, *y0 + height)); blank elsewhere. A rank of the uniform form
// renders its subdomain so, into a buffer of its footprint's size rather than the frame's.
Image renderVolumeWindow(const Volume& volume, const Camera& camera, const TransferFunction& tf,
                         const RenderOptions& options, int* x0, int* y0,
                         RenderStats* stats = nullptr, RenderCache* cache = nullptr);

// One block's contribution to one ray: premultiplied RGBA, at the depth where the ray enters it.
struct RaySegment {
  double depth = 0;
  float rgba[4] = {0, 0, 0, 0};
};
// (pixel, segment) records in huge pages: the parallel path's per-thread batches and the
// segment exchange's store (a 4 KiB page fault costs about 10 µs on the development VM).
using SegmentRecord = std::pair<int, RaySegment>;
using SegmentRecords = std::vector<SegmentRecord, LargeBufferAllocator<SegmentRecord>>;
// Takes n segments at once, a tile's (one call per segment cost more than the segment's copy).
using SegmentSink = std::function<void(const SegmentRecord* records, std::size_t n)>;

// Ray-casts each given block on its own (paper §5): for every pixel of its screen footprint
// whose ray meets it, the segment it contributes, with the same samples and weights as
// renderVolume. Early termination applies within a segment, and a pixel whose opacity from the
// segments cast here already exceeds the threshold takes no further segment (the compositor
// would drop it: castTileSegments in raycaster.cc). `poll` runs between batches of tiles.
void castBlocks(const Volume& volume, const std::vector<int>& blocks, const Camera& camera,
                const TransferFunction& tf, const RenderOptions& options, const SegmentSink& emit,
                const std::function<void()>& poll, RenderStats* stats = nullptr,
                RenderCache* cache = nullptr);

// Half-open intersection [t0, t1) of a ray with a box: a ray lying in a face plane belongs to the
// block above it, except on faces marked upperClosed (the domain's upper faces), so neighbours
// never both claim it. t0 may be negative (the box reaches behind the origin).
bool clipRay(const Box3& box, const bool upperClosed[3], Vec3 o, Vec3 d, double* t0, double* t1);

// The pixels [x0, x1) × [y0, y1) whose rays may meet a box (one pixel of margin); the whole
// image when the box straddles the eye plane. castBlocks casts exactly these.
void footprint(const Camera& cam, const Box3& b, int* x0, int* y0, int* x1, int* y1);

// Opacity of a segment of length w for opacity a per reference length: 1 − (1 − a)^(w/ref),
// computed stably; 0 for w ≤ 0, 1 for a ≥ 1.
double correctOpacity(double a, double w, double ref);

}  // namespace amrcast::render
