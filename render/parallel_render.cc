// Parallel rendering drivers; see parallel_render.h.
#include "render/parallel_render.h"

#include <chrono>
#include <ctime>

#include "common/error.h"
#include "render/partition.h"

namespace amrcast::render {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
double cpuNow() {
  return static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
}

}  // namespace

Volume loadShare(Communicator& comm, const std::string& folder, const std::string& variable,
                 LoadOptions load, const TransferFunction& tf, const std::vector<Camera>& views,
                 RankTimings* t) {
  RankTimings local;
  RankTimings& tm = t ? *t : local;
  tm.rank = comm.rank();
  load.rank = comm.rank();
  load.ranks = comm.size();
  Volume vol;
  std::string error;
  try {
    vol = loadVolume(folder, variable, load, tf, views, &tm.load);
  } catch (const std::exception& e) {
    error = e.what();
  }
  agree(comm, error);
  tm.loadSeconds = tm.load.seconds;
  tm.bytesRead = tm.load.bytesRead;
  tm.blocksHeld = tm.load.loaded;
  return vol;
}

Image renderShare(Communicator& comm, const Volume& vol, const TransferFunction& tf,
                  const Camera& camera, const RenderOptions& render,
                  const ParallelOptions& parallel, RankTimings* t, RenderCache* cache) {
  RankTimings local;
  RankTimings& tm = t ? *t : local;
  tm.rank = comm.rank();
  const CommStats before = comm.stats;
  const auto t0 = Clock::now();
  const double c0 = cpuNow();
  Image out;
  if (vol.form == Form::kUniform) {
    RenderStats rs;
    int x0 = 0, y0 = 0;
    Image pixels = renderVolumeWindow(vol, camera, tf, render, &x0, &y0, &rs, cache);
    PartialImage mine(camera.width, camera.height, x0, y0, std::move(pixels));
    tm.renderSeconds = rs.seconds;
    tm.samples = rs.samples;
    const auto tc = Clock::now();
    if (vol.partition.ranks != comm.size())
      throw Error("the uniform form was loaded for " + std::to_string(vol.partition.ranks) +
                  " ranks, not " + std::to_string(comm.size()));
    CompositeInput in;
    in.image = &mine;
    in.position = vol.partition.visibility(camera);  // the subdomains the ranks loaded
    in.radices = parallel.radices;
    out = composite(parallel.compositor, comm, in);
    tm.compositeSeconds = since(tc);
  } else {
    SegmentExchange ex(comm, parallel.partition, camera.width, camera.height,
                       parallel.segmentBuffer);
    std::vector<int> mine;
    for (std::size_t i = 0; i < vol.blocks.size(); ++i) {
      if (vol.blocks[i].loaded) mine.push_back(static_cast<int>(i));
    }
    RenderStats rs;
    castBlocks(
        vol, mine, camera, tf, render, [&](const SegmentRecord* r, std::size_t n) { ex.add(r, n); },
        [&] { ex.poll(); }, &rs, cache);
    tm.renderSeconds = rs.seconds;
    tm.samples = rs.samples;
    tm.blockCosts = std::move(rs.blocks);
    tm.setupSeconds = rs.setupSeconds;
    const auto tc = Clock::now();
    ex.finish();
    out = ex.composite(render.earlyTermination);
    tm.compositeSeconds = since(tc);
    tm.segments = ex.produced();
  }
  comm.flush();
  tm.totalSeconds = since(t0);
  tm.cpuSeconds = cpuNow() - c0;
  tm.comm.bytesSent = comm.stats.bytesSent - before.bytesSent;
  tm.comm.bytesReceived = comm.stats.bytesReceived - before.bytesReceived;
  tm.comm.messagesSent = comm.stats.messagesSent - before.messagesSent;
  tm.comm.messagesReceived = comm.stats.messagesReceived - before.messagesReceived;
  tm.comm.waitSeconds = comm.stats.waitSeconds - before.waitSeconds;
  tm.waitSeconds = tm.comm.waitSeconds;
  return out;
}

Image renderParallel(Communicator& comm, const std::string& folder, const std::string& variable,
                     LoadOptions load, const TransferFunction& tf, const Camera& camera,
                     RenderOptions render, const ParallelOptions& parallel, RankTimings* t) {
  RankTimings local;
  RankTimings& tm = t ? *t : local;
  const Volume vol = loadShare(comm, folder, variable, load, tf, {camera}, &tm);
  return renderShare(comm, vol, tf, camera, render, parallel, &tm);
}

}  // namespace amrcast::render
