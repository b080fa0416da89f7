// The timing reports of amrcast-report (paper Fig. 7 and 8, the speed–accuracy sweep): each
// reads RunRecords and returns Markdown, CSV and a plot; every number comes from the runs.
#pragma once

#include <string>
#include <vector>

#include "report/plot.h"
#include "report/scaling_model.h"
#include "report/timings.h"

namespace amrcast::report {

struct Report {
  std::string markdown, csv;
  Plot plot;
};

// Fig. 7: total time (local render + compositing, slowest rank; the fastest of repeated runs)
// against P for each case, with speedup and efficiency against that case's P = 1. With a
// measured machine, each case's P = 1 run calibrates the model: predictions beside the
// measurements (and their error), then for each other machine up to maxRanks.
struct ScalingOptions {
  bool model = false;
  Machine measured;               // this machine (latency, bandwidth, blend cost, cores)
  std::vector<Machine> machines;  // others to predict (T3E-like, modern)
  int maxRanks = 4096;
};
Report scalingReport(const std::vector<ViewRun>& runs, const ScalingOptions& options);

// Fig. 8: wait time per rank for each run given (e.g. the uniform form's k-d partition against
// the adaptive form's round-robin blocks). With the model: predicted per-rank wait at
// `modelRanks` on `machine`, from each case's P = 1 run among `calibrationRuns`.
struct WaitOptions {
  bool model = false;
  Machine measured, machine;
  int modelRanks = 256;
  std::vector<ViewRun> calibrationRuns;
};
Report waitReport(const std::vector<ViewRun>& runs, const WaitOptions& options);

// The sweep: each setting's image against the reference (PSNR, SSIM, max error) beside its
// time (the fastest of repeated runs of a setting);
// the Pareto front (no other setting both as fast and as accurate) is marked and named.
struct TradeoffPoint {
  std::string setting;
  double seconds = 0, psnr = 0, ssim = 0, maxError = 0;
  std::uint64_t samples = 0;
  bool front = false;
};
// Marks the front: minimal time, maximal PSNR (ties kept).
void markParetoFront(std::vector<TradeoffPoint>& points);
Report tradeoffReport(const std::vector<ViewRun>& runs, const std::string& referenceExr);

}  // namespace amrcast::report
