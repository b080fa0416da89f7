// A scaling model of the parallel renderer (DESIGN §7): compute costs measured on this machine
// by a P = 1 run, the renderer's own distribution and compositing schedules replayed for any P,
// and a latency–bandwidth network. It predicts the total time of Fig. 7 (local render +
// compositing) and the per-rank wait of Fig. 8.
//
// Per rank, for the adaptive form (blocks dealt by the run's --distribution):
//   render_r   = s · (t_0 + Σ_{b ∈ r} (t_b + c_out · n_b)) (t_b: the block's measured cast time;
//                t_0: the tables and tiles, which every rank makes; c_out: handing a segment on,
//                the rest of the P = 1 render per segment; n_b: the block's segments)
//   exchange_r = max(render_r + m_r·L, bytes_r / B)       (segments sent while rendering; m_r
//                messages of at most --segment-buffer bytes to each other rank, plus "done")
//   total      = max_r exchange_r + s · c_seg · S / P + gather
// and for the uniform form (the k-d subdomains):
//   render_r   = s · c_sample · samples_r                 (samples_r: the subdomain's ray length
//                / step over a grid of rays; c_sample from the P = 1 run)
//   total      = max_r render_r + Σ_rounds max_r (m·L + bytes/B + s·c_blend·pixels) + gather
// where each round's pieces are the compositor's own strips cut to the pixels the subdomains
// cover. s is the machine's compute scale, L its latency, B its bandwidth. With fewer cores
// than ranks (an oversubscribed run here), a phase takes at least its summed work / cores.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "render/compositing/compositing.h"
#include "report/timings.h"

namespace amrcast::report {

struct Machine {
  std::string name;
  double cpuScale = 1;       // compute time relative to the machine that was measured
  double latency = 0;        // seconds per message
  double bandwidth = 1e9;    // bytes per second, each rank's link, each direction
  double blendPerPixel = 0;  // seconds per 'over' of one RGBA pixel (measured machine only)
  int cores = 0;             // ranks that run at once; 0: one core per rank
};
// {"name", "cpu_scale", "latency_s", "bandwidth_Bps", "blend_s_per_pixel"?, "cores"?}
Machine parseMachine(const std::string& text, const std::string& where);
Machine readMachine(const std::string& path);

// What a P = 1 run of one case measured, as per-unit costs.
struct Calibration {
  ViewRun run;
  std::vector<double> blockSeconds, blockSegments;  // adaptive: per run.visible entry
  double secondsPerSegment = 0;                     // adaptive: composite at the pixel owner
  double renderSetup = 0;                           // adaptive: tables and tiles, every rank
  double secondsPerHandover = 0;                    // adaptive: handing a segment on
  double secondsPerSample = 0;                      // uniform: per geometric sample
  double blendPerPixel = 0;                         // from the measured machine
};
// Throws FormatError naming the run when it cannot calibrate (P ≠ 1, no per-block costs).
Calibration calibrate(const ViewRun& p1, const Machine& measured);
// From repeats of the same P = 1 run: each block's cost is its fastest cast over the repeats
// (a block's few milliseconds are easily stretched by the scheduler), the per-sample and
// per-segment costs those of the fastest run.
Calibration calibrate(const std::vector<const ViewRun*>& repeats, const Machine& measured);

struct Prediction {
  int ranks = 1;
  double render = 0;     // slowest rank's local render (with its sends, adaptive form)
  double composite = 0;  // compositing after the last render: rounds or segment blending
  double gather = 0;     // final image to rank 0
  double total = 0;
  double blocksPerRank = 0;        // adaptive form: visible blocks / P
  std::vector<double> rankRender;  // per rank
  std::vector<double> wait;        // per rank: time spent waiting for the slowest
};
Prediction predict(const Calibration& c, int ranks, const Machine& m);

// Uniform form: samples per k-d subdomain for the view and step, by clipping a grid of at most
// raysPerAxis² rays (each standing for its share of the pixels) against every subdomain box.
std::vector<double> subdomainSamples(const render::Camera& camera, const std::vector<Box3>& boxes,
                                     double step, int raysPerAxis = 96);

// The compositing schedule's cost on a machine: pixel footprints per rank (screen rectangles
// their partial images cover), replayed round by round from the schedule the exchange runs
// (render/compositing/schedule.h; `radices` as --radix, empty for the default). Exposed for
// tests.
struct ScheduleCost {
  double seconds = 0;        // the rounds (fold, exchanges)
  double gatherSeconds = 0;  // the final regions to rank 0
  double bytes = 0;          // sent by all ranks
  int rounds = 0;
};
ScheduleCost compositeSchedule(render::Compositor compositor, int width, int height,
                               const std::vector<std::array<int, 4>>& footprints,
                               double blendPerPixel, const Machine& m,
                               const std::vector<int>& radices = {});

}  // namespace amrcast::report
