// Parallel rendering (DESIGN §6): the uniform form by k-d subdomains and image compositing
// (binary-swap, radix-k, direct-send); the adaptive form by distributed blocks, ray segments and
// buffered asynchronous direct-send. Collective over the communicator; rank 0 gets the image.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/image.h"
#include "render/comm/communicator.h"
#include "render/compositing/compositing.h"
#include "render/raycaster.h"
#include "render/segment_exchange.h"
#include "render/volume.h"

namespace amrcast::render {

struct ParallelOptions {
  Compositor compositor = Compositor::kBinarySwap;  // uniform form
  std::vector<int> radices;
  ImagePartition partition = ImagePartition::kPixel;  // adaptive form
  std::size_t segmentBuffer = 64 * 1024;  // bytes per destination; 0: a message per segment
};

// What one rank did (paper Fig. 7: render + composite, read excluded; Fig. 8: wait).
struct RankTimings {
  int rank = 0;
  double loadSeconds = 0, renderSeconds = 0, compositeSeconds = 0, waitSeconds = 0,
         totalSeconds = 0;
  double cpuSeconds = 0;  // process CPU time over render + composite
  CommStats comm;
  std::uint64_t segments = 0, samples = 0, bytesRead = 0;
  std::int64_t blocksHeld = 0;
  LoadStats load;
  std::vector<BlockCost> blockCosts;  // adaptive form: each block this rank cast
  double setupSeconds = 0;  // adaptive form: the render's tables and tiles, before any cast
};

// Reads this rank's share for the given views (collective: a failure on any rank is agreed on,
// AgreedFailure everywhere). Fills the load fields of `timings`.
Volume loadShare(Communicator& comm, const std::string& folder, const std::string& variable,
                 LoadOptions load, const TransferFunction& tf, const std::vector<Camera>& views,
                 RankTimings* timings);
// Renders one view of a loaded share and composites it (collective). Fills the render fields.
// The views of a batch pass one cache (made for this volume) and share their tables.
Image renderShare(Communicator& comm, const Volume& volume, const TransferFunction& tf,
                  const Camera& camera, const RenderOptions& render,
                  const ParallelOptions& parallel, RankTimings* timings,
                  RenderCache* cache = nullptr);
// loadShare then renderShare for one view.
Image renderParallel(Communicator& comm, const std::string& folder, const std::string& variable,
                     LoadOptions load, const TransferFunction& tf, const Camera& camera,
                     RenderOptions render, const ParallelOptions& parallel, RankTimings* timings);

}  // namespace amrcast::render
