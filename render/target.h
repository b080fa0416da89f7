// --target-psnr: the fastest setting predicted to reach a PSNR (dB, peak 1, against a converged
// render) on this dataset and view. The prediction comes from probes: low-resolution renders of
// the same view (every 14th pixel per axis) down a ladder of step factors, for each integration
// method, rendered side by side. The error of the probe at step s against the converged image is
// estimated from the probes at s, s/2 and s/4 (extrapolated pixel by pixel, as far as the
// successive differences line up: extrapolatedError, extrapolationGain). Errors that halving the
// step cannot reveal are added to it: the 8-bit cache's (the q8 probe against a float probe at the
// same settings) and early termination's bound. The predicted render time is the probes' set-up
// time (tables, tile lists) plus their tiles' thread time scaled by the pixel count and over the
// threads.
#pragma once

#include <memory>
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
  double probeSeconds = 0;  // the whole choice (loading, probes, comparisons) but loadSeconds
  int probes = 0;
  double loadSeconds = 0;   // of the volume handed to the render (ProbedVolume), not in the above
  double cacheErrorDb = 0;  // the 8-bit cache's error (as a PSNR) taken into account
  bool cacheMeasured = false;    // against float data, or estimated from q8 probes
  std::string describe() const;  // "adaptive sampling, step 1, point, q8 data, …"
};

// The RMS error (all four channels) left in image a, the probe at step s, from the probes b at
// s/2 and c at s/4: the RMS of (a − b) + g · (b − c), pixel by pixel. With g = r / (r − 1),
// where r = d(a, b) / d(b, c) is the difference's shrink per halving, that is a − c∞ for the
// converged image c∞ = c + (c − b) / (r − 1) extrapolated pixel by pixel (Richardson); with
// g = 1 it is a − c.
double extrapolatedError(const Image& a, const Image& b, const Image& c, double g);

// The correlation of the successive differences a − b and b − c over all pixels and channels
// (0 where either is 0).
double differenceCorrelation(const Image& a, const Image& b, const Image& c);

// The gain g for extrapolatedError: Richardson's r / (r − 1) where the halvings' differences
// line up (correlation ρ = 1: a bias that shrinks by r per halving, as on smooth transfer
// functions), 1 where they are uncorrelated (ρ ≤ 0: aliasing that moves with the step, as the
// rings of a sharp transfer function do), then a − c is the error of a but for c's own, which is
// two halvings smaller. In between, linear in ρ. Measured on 37² probes of the bow shock against
// a converged reference (docs/rendering.md): Richardson alone overestimated pre-integration's
// error on a sharp transfer function by 1.26–1.5× (ρ = 0.02–0.37), this by at most 1.1×.
double extrapolationGain(double r, double rho);

// One probe's work and time, for the cost model.
struct ProbeCost {
  double samples = 0, seconds = 0;
};

// The cost model of one integration method: the time of a probe with `samples` samples, from a
// straight line fitted to the method's probes (least squares). Its intercept holds what does
// not grow with the samples, the rays and the segments, which cost more under pre-integration
// (a chord's two ends); the mean probe time where the line does not rise.
double probeSecondsFor(const std::vector<ProbeCost>& probes, double samples);

// The met setting with the least predicted time, leaving out a pre-integrated one where point
// sampling with the same sampling and data meets the target at the same step or a coarser one
// (it does all that work and more). A default TargetChoice when `met` is empty.
TargetChoice fastestOf(const std::vector<TargetChoice>& met);

// The volume the chosen setting's data was probed on, loaded as the render loads it (with every
// view of the job), so that the render takes it instead of loading it again.
struct ProbedVolume {
  std::unique_ptr<Volume> volume;  // null: the choice's data was not loaded
  LoadStats stats;
};

// Loads the q8 volume (and the float one when the 8-bit cap is in the way and the dataset holds
// the data) for `views` and probes the first view. Throws UsageError when no setting tried is
// predicted to reach the target, naming what the best one reaches. With `probed`, hands over
// the volume of the chosen data; its load is then the render's, and not in probeSeconds.
TargetChoice chooseForTarget(const std::string& folder, const std::string& var,
                             const LoadOptions& load, const TransferFunction& tf,
                             const std::vector<Camera>& views, const RenderOptions& base,
                             double targetDb, ProbedVolume* probed = nullptr);
inline TargetChoice chooseForTarget(const std::string& folder, const std::string& var,
                                    const LoadOptions& load, const TransferFunction& tf,
                                    const Camera& view, const RenderOptions& base,
                                    double targetDb) {
  return chooseForTarget(folder, var, load, tf, std::vector<Camera>{view}, base, targetDb);
}

}  // namespace amrcast::render
