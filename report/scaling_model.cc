// The scaling model; see scaling_model.h.
#include "report/scaling_model.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/error.h"
#include "common/json_fields.h"
#include "render/compositing/compositing.h"
#include "render/partition.h"
#include "render/raycaster.h"
#include "render/segment_exchange.h"

namespace amrcast::report {
namespace {

using nlohmann::json;
using render::Rect;

constexpr double kSegmentBytes = render::SegmentExchange::kRecord;  // pixel, depth, RGBA
constexpr double kPixelBytes = 16;                                  // float RGBA
constexpr double kPieceHeader = 16;                                 // a packed rectangle
constexpr bool kOpen[3] = {false, false, false};

using render::intersect;  // the compositors' own rectangles
using render::unite;
double area(const Rect& r) {
  return r.empty() ? 0.0 : static_cast<double>(r.x1 - r.x0) * (r.y1 - r.y0);
}

// A phase in which every rank works at once: the slowest rank, or the summed work over the
// cores when there are fewer cores than ranks.
double phase(const std::vector<double>& perRank, const Machine& m) {
  double mx = 0, sum = 0;
  for (double t : perRank) mx = std::max(mx, t), sum += t;
  const int P = static_cast<int>(perRank.size());
  if (m.cores > 0 && P > m.cores) mx = std::max(mx, sum / m.cores);
  return mx;
}

double gatherSeconds(double bytes, int ranks, const Machine& m) {
  return ranks > 1 ? (ranks - 1) * m.latency + bytes / m.bandwidth : 0.0;
}

}  // namespace

Machine parseMachine(const std::string& text, const std::string& where) {
  const JsonFields f(where);
  const nlohmann::json j = f.parseObject(text);
  auto optional = [&](const char* key, double fallback, double lo) {
    return f.has(j, key) ? f.number(j, key, "", lo) : fallback;
  };
  Machine m;
  m.name = f.text(j, "name", "");
  m.cpuScale = f.number(j, "cpu_scale", "", 1e-6);
  m.latency = f.number(j, "latency_s", "", 0);
  m.bandwidth = f.number(j, "bandwidth_Bps", "", 1);
  m.blendPerPixel = optional("blend_s_per_pixel", 0, 0);
  m.cores = static_cast<int>(optional("cores", 0, 0));
  return m;
}

Machine readMachine(const std::string& path) {
  return parseMachine(readTextFile(path, "cannot read the machine file"), path);
}

std::vector<double> subdomainSamples(const render::Camera& cam, const std::vector<Box3>& boxes,
                                     double step, int raysPerAxis) {
  std::vector<double> samples(boxes.size(), 0.0);
  const int nx = std::min(cam.width, raysPerAxis), ny = std::min(cam.height, raysPerAxis);
  const double weight = static_cast<double>(cam.width) * cam.height / (nx * ny) / step;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      // The centre of the pixel block this ray stands for.
      const double fx = (i + 0.5) * cam.width / nx, fy = (j + 0.5) * cam.height / ny;
      const int px = std::min(cam.width - 1, static_cast<int>(fx));
      const int py = std::min(cam.height - 1, static_cast<int>(fy));
      Vec3 o, d;
      cam.ray(px, py, &o, &d, fx - px, fy - py);
      for (std::size_t b = 0; b < boxes.size(); ++b) {
        double t0, t1;
        if (render::clipRay(boxes[b], kOpen, o, d, &t0, &t1) && t1 > 0)
          samples[b] += (t1 - std::max(t0, 0.0)) * weight;
      }
    }
  }
  return samples;
}

ScheduleCost compositeSchedule(render::Compositor compositor, int W, int H,
                               const std::vector<std::array<int, 4>>& fps, double blend,
                               const Machine& m, const std::vector<int>& radices) {
  const int P = static_cast<int>(fps.size());
  ScheduleCost cost;
  if (P <= 1) return cost;
  std::vector<Rect> fp(static_cast<std::size_t>(P));
  for (int r = 0; r < P; ++r) fp[r] = {fps[r][0], fps[r][1], fps[r][2], fps[r][3]};
  const Rect full{0, 0, W, H};
  const auto piece = [](const Rect& r) { return area(r) * kPixelBytes + kPieceHeader; };
  // One round: per rank, messages, bytes out and in, pixels blended.
  const auto round = [&](const std::vector<double>& msgs, const std::vector<double>& out,
                         const std::vector<double>& in, const std::vector<double>& px) {
    std::vector<double> commT(out.size()), blendT(out.size());
    double commMax = 0;
    for (std::size_t r = 0; r < out.size(); ++r) {
      commT[r] = msgs[r] * m.latency + std::max(out[r], in[r]) / m.bandwidth;
      blendT[r] = px[r] * blend * m.cpuScale;
      commMax = std::max(commMax, commT[r] + blendT[r]);
      cost.bytes += out[r];
    }
    std::vector<double> padded = blendT;
    padded.resize(static_cast<std::size_t>(P), 0.0);
    cost.seconds += std::max(commMax, phase(padded, m));
    ++cost.rounds;
  };
  std::vector<Rect> region(static_cast<std::size_t>(P), full);
  if (compositor == render::Compositor::kDirectSend) {
    std::vector<double> msgs(P, P - 1.0), out(P, 0), in(P, 0), px(P, 0);
    for (int t = 0; t < P; ++t) {
      const Rect strip = render::compositing::split(full, P, t);
      region[t] = strip;
      for (int r = 0; r < P; ++r) {
        if (r == t) continue;
        const Rect p = intersect(strip, fp[r]);
        out[r] += piece(p);
        in[t] += piece(p);
        px[t] += area(p);
      }
    }
    round(msgs, out, in, px);
  } else {
    const render::compositing::Schedule sched =
        compositor == render::Compositor::kRadixK ? render::compositing::radixKSchedule(P, radices)
                                                  : render::compositing::binarySwapSchedule(P);
    const int p2 = sched.p2;
    std::vector<Rect> covered(fp.begin(), fp.begin() + p2);  // non-empty pixels, bounded
    if (P > p2) {
      std::vector<double> msgs(P, 0), out(P, 0), in(P, 0), px(P, 0);
      for (int r = p2; r < P; ++r) {
        const int t = sched.foldTarget(r);
        msgs[r] = msgs[t] = 1;
        out[r] = in[t] = piece(fp[r]);
        px[t] = area(fp[r]);
        covered[t] = unite(covered[t], fp[r]);
        region[r] = {0, 0, 0, 0};
      }
      round(msgs, out, in, px);
    }
    for (int rd = 0; rd < sched.rounds(); ++rd) {
      const int k = sched.radices[rd];
      std::vector<double> msgs(p2, k - 1.0), out(p2, 0), in(p2, 0), px(p2, 0);
      std::vector<Rect> nextRegion(region.begin(), region.begin() + p2), nextCovered(covered);
      for (int r = 0; r < p2; ++r) {
        const int digit = sched.digit(r, rd);
        const Rect keep = render::compositing::split(region[r], k, digit);
        Rect merged = covered[r];
        for (int mbr = 0; mbr < k; ++mbr) {
          const int other = sched.member(r, rd, mbr);
          if (mbr == digit) continue;
          out[r] += piece(intersect(render::compositing::split(region[r], k, mbr), covered[r]));
          const Rect got = intersect(keep, covered[other]);
          in[r] += piece(got);
          px[r] += area(got);
          merged = unite(merged, covered[other]);
        }
        nextRegion[r] = keep;
        nextCovered[r] = intersect(merged, keep);
      }
      round(msgs, out, in, px);
      std::copy(nextRegion.begin(), nextRegion.end(), region.begin());
      covered = nextCovered;
    }
  }
  double gathered = 0;
  for (int r = 1; r < P; ++r) gathered += area(region[r]) * kPixelBytes + kPieceHeader;
  cost.gatherSeconds = gatherSeconds(gathered, P, m);
  cost.bytes += gathered;
  return cost;
}

Calibration calibrate(const ViewRun& run, const Machine& measured) {
  if (run.ranks != 1) {
    throw FormatError(run.file + ": calibration needs a run on one rank (mpiexec -np 1), not " +
                      std::to_string(run.ranks));
  }
  Calibration c;
  c.run = run;
  c.blendPerPixel = measured.blendPerPixel;
  const RankRecord& r0 = run.rankRecords.at(0);
  if (run.form == "adaptive") {
    if (r0.blockCosts.empty() && !run.visible.empty()) {
      throw FormatError(run.file +
                        ": no per-block costs (blocks_cast): calibrate from a run under "
                        "mpiexec -np 1");
    }
    std::map<int, const render::BlockCost*> byBlock;
    for (const render::BlockCost& b : r0.blockCosts) byBlock[b.block] = &b;
    for (const VisibleBlock& v : run.visible) {
      auto it = byBlock.find(v.index);
      c.blockSeconds.push_back(it == byBlock.end() ? 0.0 : it->second->seconds);
      c.blockSegments.push_back(it == byBlock.end() ? 0.0
                                                    : static_cast<double>(it->second->segments));
    }
    c.secondsPerSegment =
        run.segments > 0 ? run.compositeSeconds / static_cast<double>(run.segments) : 0.0;
    // The render outside the blocks' casts: the tables and the tiles, which every rank makes
    // (timings.json's setup_s), and handing the segments on, the rest, per segment.
    double cast = 0;
    for (const render::BlockCost& b : r0.blockCosts) cast += b.seconds;
    c.renderSetup = std::min(r0.setupSeconds, run.renderSeconds);
    c.secondsPerHandover = run.segments > 0
                               ? std::max(0.0, run.renderSeconds - cast - c.renderSetup) /
                                     static_cast<double>(run.segments)
                               : 0.0;
  } else {
    const double step = run.finestCell * run.stepFactor;
    const double n = subdomainSamples(run.camera, {run.domain}, step).at(0);
    c.secondsPerSample = n > 0 ? run.renderSeconds / n : 0.0;
  }
  return c;
}

Calibration calibrate(const std::vector<const ViewRun*>& repeats, const Machine& measured) {
  if (repeats.empty()) throw UsageError("scaling model: no P = 1 run to calibrate from");
  const ViewRun* fastest = repeats.front();
  for (const ViewRun* r : repeats) {
    if (r->totalSeconds < fastest->totalSeconds) fastest = r;
  }
  Calibration c = calibrate(*fastest, measured);
  for (const ViewRun* r : repeats) {
    const Calibration other = calibrate(*r, measured);
    if (other.blockSeconds.size() != c.blockSeconds.size()) {
      throw FormatError(r->file + ": not a repeat of " + fastest->file +
                        " (a different number of visible blocks)");
    }
    for (std::size_t i = 0; i < c.blockSeconds.size(); ++i)
      c.blockSeconds[i] = std::min(c.blockSeconds[i], other.blockSeconds[i]);
  }
  return c;
}

Prediction predict(const Calibration& c, int P, const Machine& m) {
  if (P < 1) throw UsageError("scaling model: the number of ranks must be at least 1");
  const ViewRun& run = c.run;
  const int W = run.camera.width, H = run.camera.height;
  Prediction p;
  p.ranks = P;
  p.rankRender.assign(static_cast<std::size_t>(P), 0.0);
  std::vector<double> phaseOne(static_cast<std::size_t>(P), 0.0);
  if (run.form == "adaptive") {
    std::vector<render::BlockInfo> info;
    for (const VisibleBlock& v : run.visible) info.push_back({v.coord, v.level, v.box});
    const std::vector<int> owner = render::distributeBlocks(
        info, std::vector<bool>(info.size(), true), P, render::parseDistribution(run.distribution),
        run.camera, run.levels);
    std::vector<double> segs(static_cast<std::size_t>(P), 0.0);
    for (double& t : p.rankRender) t = c.renderSetup * m.cpuScale;
    double total = 0;
    for (std::size_t i = 0; i < info.size(); ++i) {
      p.rankRender[owner[i]] +=
          (c.blockSeconds[i] + c.secondsPerHandover * c.blockSegments[i]) * m.cpuScale;
      segs[owner[i]] += c.blockSegments[i];
      total += c.blockSegments[i];
    }
    for (int r = 0; r < P; ++r) {
      double msgs = 0, bytesOut = 0;
      if (P > 1) {
        const double perDest = segs[r] * kSegmentBytes / P;
        const double perDestMsgs =
            run.segmentBuffer > 0 ? std::ceil(perDest / run.segmentBuffer) : segs[r] / P;
        msgs = (P - 1) * (perDestMsgs + 1);  // + "done"
        bytesOut = perDest * (P - 1);
      }
      const double bytesIn = total * kSegmentBytes / P * (P - 1) / P;
      phaseOne[r] =
          std::max(p.rankRender[r] + msgs * m.latency, std::max(bytesOut, bytesIn) / m.bandwidth);
    }
    p.blocksPerRank = static_cast<double>(info.size()) / P;
    p.render = phase(phaseOne, m);
    std::vector<double> owned(static_cast<std::size_t>(P),
                              c.secondsPerSegment * m.cpuScale * total / P);
    p.composite = phase(owned, m);
    p.gather = gatherSeconds(static_cast<double>(W) * H * kPixelBytes * (P - 1) / P, P, m);
  } else {
    const render::KdPartition kd = render::partitionLattice(run.uniformCells, run.domain, P);
    const std::vector<double> n =
        subdomainSamples(run.camera, kd.box, run.finestCell * run.stepFactor);
    std::vector<std::array<int, 4>> fps;
    for (int r = 0; r < P; ++r) {
      p.rankRender[r] = n[r] * c.secondsPerSample * m.cpuScale;
      phaseOne[r] = p.rankRender[r];
      std::array<int, 4> fp;
      render::footprint(run.camera, kd.box[r], &fp[0], &fp[1], &fp[2], &fp[3]);
      fps.push_back(fp);
    }
    p.render = phase(phaseOne, m);
    const ScheduleCost sc =
        compositeSchedule(render::parseCompositor(run.compositor), W, H, fps, c.blendPerPixel, m);
    p.composite = sc.seconds;
    p.gather = sc.gatherSeconds;
  }
  const double slowest = *std::max_element(phaseOne.begin(), phaseOne.end());
  p.wait.resize(static_cast<std::size_t>(P));
  for (int r = 0; r < P; ++r) p.wait[r] = slowest - phaseOne[r];
  p.total = p.render + p.composite + p.gather;
  return p;
}

}  // namespace amrcast::report
