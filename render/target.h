// --target-psnr: the fastest setting predicted to reach a PSNR (dB, peak 1, against a converged
// render) on this dataset and view. The prediction comes from probes: low-resolution renders of
// the same view (every 8th pixel per axis) down a ladder of step factors, for each integration
// method. The error of the probe at step s against the converged image is estimated from the
// differences between the probes at s, s/2 and s/4 (Richardson extrapolation: the difference
// shrinks by a factor r per halving, so the error left at s is d(s, s/2) · r / (r − 1)). Errors
// that halving the step cannot reveal are added to it: the 8-bit cache's (the q8 probe against
// a float probe at the same settings) and early termination's bound. The predicted render time
// is the probe's time scaled by the pixel count.
#pragma once

#include <string>
#include <vector>

#include "render/camera.h"
#include "render/raycaster.h"
#include "render/transfer_function.h"
#include "render/volume.h"

namespace amrcast::render {

struct TargetChoice {
  Sampling sampling = Sampling::kAdaptive;
  double stepFactor = 1;
  Integration integration = Integration::kPoint;
  DataKind data = DataKind::kQ8;
  double earlyTermination = 0.99;
  double predictedPsnr = 0;  // dB
  double predictedSeconds = 0;
  double probeSeconds = 0;  // the whole choice: loading, probes, comparisons
  int probes = 0;
  double cacheErrorDb = 0;       // the 8-bit cache's error (as a PSNR) taken into account
  bool cacheMeasured = false;    // against float data, or estimated from q8 probes
  std::string describe() const;  // "adaptive sampling, step 1, point, q8 data, …"
};

// One probe's work and time, for the cost model.
struct ProbeCost {
  double samples = 0, seconds = 0;
};

// The cost model of one integration method: the time of a probe with `samples` samples, from a
// straight line fitted to the method's probes (least squares). Its intercept holds what does
// not grow with the samples, the rays and the segments, which cost more under pre-integration
// (a chord's two ends); the mean probe time where the line does not rise.
double probeSecondsFor(const std::vector<ProbeCost>& probes, double samples);

// Loads the q8 volume (and the float one when the 8-bit cap is in the way and levels.vdb holds
// the data) and probes. Throws UsageError when no setting tried is predicted to reach the
// target, naming what the best one reaches.
TargetChoice chooseForTarget(const std::string& folder, const std::string& var,
                             const LoadOptions& load, const TransferFunction& tf,
                             const Camera& view, const RenderOptions& base, double targetDb);

}  // namespace amrcast::render
