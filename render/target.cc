// --target-psnr; see target.h.
#include "render/target.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "common/error.h"
#include "common/image.h"
#include "common/thread_limit.h"

namespace amrcast::render {

std::string TargetChoice::describe() const {
  char b[256];
  std::snprintf(b, sizeof b,
                "%s sampling, step factor %g, %s integration, %s data, early termination %g",
                sampling == Sampling::kUniform ? "uniform" : "adaptive", stepFactor,
                toString(integration), data == DataKind::kFloat ? "float" : "q8", earlyTermination);
  return b;
}

namespace {

// The ladder of step factors the probes walk down; a setting needs the two after it.
constexpr double kSteps[] = {8, 4, 2, 1, 0.5, 0.25, 0.125};
constexpr int kStepCount = sizeof kSteps / sizeof kSteps[0];
constexpr int kShrink = 14;        // probe pixels: every 14th per axis (12 until session 14)
constexpr double kMarginDb = 0.5;  // predicted PSNR must clear the target by this much

double toDb(double rms) {
  return rms > 0 ? -20 * std::log10(rms) : 300;
}

// The RMS of d(i) over the values of all four channels of a.
template <typename Difference>
double rmsOf(const Image& a, Difference&& d) {
  double sum = 0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i) {
    const double v = d(i);
    sum += v * v;
  }
  return a.rgba.empty() ? 0 : std::sqrt(sum / static_cast<double>(a.rgba.size()));
}

// The RMS difference over all four channels (compareImages without its SSIM, which would cost
// more than the probes).
double rmsDifference(const Image& a, const Image& b) {
  return rmsOf(a, [&](std::size_t i) { return static_cast<double>(a.rgba[i]) - b.rgba[i]; });
}

}  // namespace

double extrapolatedError(const Image& a, const Image& b, const Image& c, double g) {
  return rmsOf(a, [&](std::size_t i) {
    return (static_cast<double>(a.rgba[i]) - b.rgba[i]) +
           g * (static_cast<double>(b.rgba[i]) - c.rgba[i]);
  });
}

double differenceCorrelation(const Image& a, const Image& b, const Image& c) {
  double ab = 0, bc = 0, cross = 0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i) {
    const double d1 = static_cast<double>(a.rgba[i]) - b.rgba[i];
    const double d2 = static_cast<double>(b.rgba[i]) - c.rgba[i];
    ab += d1 * d1, bc += d2 * d2, cross += d1 * d2;
  }
  return ab > 0 && bc > 0 ? cross / std::sqrt(ab * bc) : 0;
}

double extrapolationGain(double r, double rho) {
  return 1 + std::clamp(rho, 0.0, 1.0) * (r / (r - 1) - 1);
}

namespace {

struct Probe {
  Image image;
  double setupSeconds = 0;  // what does not grow with the pixels: the tables and the tiles' lists
  double seconds = 0;       // the tiles' thread time
  std::uint64_t samples = 0;
};

// The probes of one volume, sampling and integration method, rendered on demand.
class Ladder {
 public:
  Ladder(const Volume& v, const Camera& cam, const TransferFunction& tf, RenderOptions o,
         RenderCache* cache)
      : v_(v), cam_(cam), tf_(tf), o_(o), cache_(cache) {}

  const Probe& at(int i) {
    auto it = probes_.find(i);
    if (it != probes_.end()) return it->second;
    return probes_.emplace(i, render(i)).first->second;
  }

  // Renders the probes at steps [i, i + n) of each ladder that it does not hold yet, all at
  // once: a probe has only a few tiles, too few to keep every thread busy on its own.
  static void renderAll(const std::vector<Ladder*>& ladders, int i, int n) {
    std::vector<std::pair<Ladder*, int>> missing;
    for (Ladder* l : ladders) {
      for (int j = i; j < std::min(i + n, kStepCount); ++j)
        if (!l->probes_.count(j)) missing.emplace_back(l, j);
    }
    std::vector<Probe> done(missing.size());
    tbb::parallel_for(std::size_t{0}, missing.size(), [&](std::size_t m) {
      done[m] = missing[m].first->render(missing[m].second);
    });
    for (std::size_t m = 0; m < missing.size(); ++m)
      missing[m].first->probes_.emplace(missing[m].second, std::move(done[m]));
  }

  // The RMS error left in the probe at step i against the converged image (extrapolatedError,
  // with extrapolationGain).
  double predictedError(int i) {
    const Image &a = at(i).image, &b = at(i + 1).image, &c = at(i + 2).image;
    const double d1 = rmsDifference(a, b);
    if (d1 == 0) return 0;
    const double d2 = rmsDifference(b, c);
    const double r = d2 > 0 ? d1 / d2 : 1e9;
    // Slower than 1.25 per halving is not converging yet: a conservative 5 × the difference.
    if (!(r > 1.25)) return 5 * d1;
    return extrapolatedError(a, b, c, extrapolationGain(r, differenceCorrelation(a, b, c)));
  }

  // This method's tile thread time for a probe of `samples` samples (probeSecondsFor).
  double secondsFor(double samples) const {
    std::vector<ProbeCost> costs;
    for (const auto& [i, p] : probes_) costs.push_back({static_cast<double>(p.samples), p.seconds});
    return probeSecondsFor(costs, samples);
  }
  // The mean time of what does not grow with the pixels.
  double setupSeconds() const {
    double sum = 0;
    for (const auto& [i, p] : probes_) sum += p.setupSeconds;
    return probes_.empty() ? 0 : sum / static_cast<double>(probes_.size());
  }
  int count() const { return static_cast<int>(probes_.size()); }

  // The probe at step i. Its cost is its thread time: probes run side by side.
  Probe render(int i) const {
    RenderOptions o = o_;
    o.stepFactor = kSteps[i];
    RenderStats st;
    Probe p;
    p.image = renderVolume(v_, cam_, tf_, o, &st, cache_);
    p.setupSeconds = st.setupSeconds;
    p.seconds = st.tileSeconds;
    p.samples = std::max<std::uint64_t>(st.samples, 1);
    return p;
  }

 private:
  const Volume& v_;
  const Camera& cam_;
  const TransferFunction& tf_;
  RenderOptions o_;
  RenderCache* cache_;  // the probes share the boxes of visible cells
  std::map<int, Probe> probes_;
};

struct Search {
  const TransferFunction& tf;
  const Camera& probe;
  double targetDb;
  double tileScale;  // a full render's tile time over a probe's tile thread time
  double etBound;    // early termination's error bound
  std::vector<TargetChoice> met;
  TargetChoice best;  // the highest predicted PSNR, for the refusal
  int probes = 0;
  RenderCache cache;

  // Walks the ladders of both integration methods down in step, to the first setting of each
  // predicted to meet the target; `floor` is the error halving cannot reveal (the 8-bit
  // cache's). A method stops as soon as its next step is predicted to take longer than a
  // setting that already meets the target.
  void walkMethods(const Volume& v, RenderOptions o, DataKind data, double floor) {
    std::vector<std::unique_ptr<Ladder>> ladders = std::move(prefetched);
    if (ladders.empty()) ladders = laddersFor(v, o);
    std::vector<bool> live(ladders.size(), true);
    double fastest = std::numeric_limits<double>::infinity();
    for (int i = 0; i + 2 < kStepCount; ++i) {
      std::vector<Ladder*> needed;
      for (std::size_t m = 0; m < ladders.size(); ++m)
        if (live[m]) needed.push_back(ladders[m].get());
      Ladder::renderAll(needed, i, 3);
      for (std::size_t m = 0; m < ladders.size(); ++m) {
        if (!live[m]) continue;
        Ladder& ladder = *ladders[m];
        const double e = ladder.predictedError(i);
        const double total = std::sqrt(e * e + floor * floor + etBound * etBound);
        TargetChoice c;
        c.sampling = o.sampling;
        c.stepFactor = kSteps[i];
        c.integration = m == 0 ? Integration::kPoint : Integration::kPreintegrated;
        c.data = data;
        c.earlyTermination = o.earlyTermination;
        c.predictedPsnr = toDb(total);
        c.predictedSeconds = predictedSeconds(ladder, i);
        if (c.predictedPsnr > best.predictedPsnr) best = c;
        if (c.predictedPsnr >= targetDb + kMarginDb) {
          met.push_back(c);
          fastest = std::min(fastest, c.predictedSeconds);
          live[m] = false;
        }
      }
      for (std::size_t m = 0; m < ladders.size(); ++m) {
        if (live[m] && i + 1 < kStepCount && predictedSeconds(*ladders[m], i + 1) >= fastest)
          live[m] = false;
      }
      if (std::none_of(live.begin(), live.end(), [](bool l) { return l; })) break;
    }
    for (const auto& l : ladders) {
      probes += l->count();
    }
  }

  // The ladders of both integration methods for v and o.
  std::vector<std::unique_ptr<Ladder>> laddersFor(const Volume& v, RenderOptions o) {
    std::vector<std::unique_ptr<Ladder>> ladders;
    for (Integration m : {Integration::kPoint, Integration::kPreintegrated}) {
      o.integration = m;
      ladders.push_back(std::make_unique<Ladder>(v, probe, tf, o, &cache));
    }
    return ladders;
  }

  // The first walk's first round of probes (steps 8, 4 and 2 of both methods on v and o),
  // rendered ahead (beside the 8-bit cache's estimate, which the walk needs only to judge them);
  // the next walkMethods takes them. Only for the v and o it is then called with.
  void prefetch(const Volume& v, const RenderOptions& o) {
    prefetched = laddersFor(v, o);
    // A process's first render runs cold: its code pages and its thread's buffers are touched
    // for the first time (a page fault costs about 10 µs here). On random seed 11 that made
    // the first probe, point sampling at step 8, 0.45 ms against 0.25 ms at step 4, the fit of
    // its time against its samples fell, and 3 runs in 30 chose pre-integration at step 8 for
    // 60 dB (1.5× the time of point sampling at step 4; 0 in 42 since). The full render comes
    // after the probes, warm; so the cheapest probe is rendered once untimed first.
    prefetched.front()->render(0);
    std::vector<Ladder*> all;
    for (const auto& l : prefetched) all.push_back(l.get());
    Ladder::renderAll(all, 0, 3);
  }
  std::vector<std::unique_ptr<Ladder>> prefetched;

  // The full-size render time of the ladder's setting at step i: the method's set-up time, and
  // its probes' tile time for that probe's samples scaled to the pixels and the threads.
  double predictedSeconds(Ladder& ladder, int i) const {
    return ladder.setupSeconds() +
           tileScale * ladder.secondsFor(static_cast<double>(ladder.at(i).samples));
  }
};

// The transfer function moved by `shift` in its scale coordinate.
TransferFunction shifted(const TransferFunction& tf, double shift) {
  std::vector<ControlPoint> pts = tf.points();
  for (ControlPoint& p : pts) p.value += shift;
  return TransferFunction(pts, tf.scale());
}

// A first estimate of the 8-bit cache's error, without float data: the probes with the
// transfer function moved by half a quantization step either way differ by what a whole step
// of value error does; the cache's rounding error is uniform over a step (RMS 0.29 of it).
// Infinite (unknown) when the transfer function's scale is not the quantizer's.
double quantizationEstimate(const Volume& q8, const Camera& probe, const TransferFunction& tf,
                            const RenderOptions& o) {
  const bool logTf = tf.scale() == ValueScale::kLog;
  const bool logQ = q8.quantizer.mapping == dataset::Mapping::kLog;
  if (logTf != logQ) return std::numeric_limits<double>::infinity();
  const double h = 0.5 * q8.quantizer.step();
  RenderOptions p = o;
  p.stepFactor = 1;
  Image lo, hi;
  tbb::parallel_invoke([&] { lo = renderVolume(q8, probe, shifted(tf, -h), p); },
                       [&] { hi = renderVolume(q8, probe, shifted(tf, h), p); });
  return 0.29 * rmsDifference(lo, hi);
}

}  // namespace

TargetChoice fastestOf(const std::vector<TargetChoice>& met) {
  // Pre-integration at a step does all that point sampling at that step does (its samples,
  // and its chord ends), and more per value: where both meet the target it cannot be faster,
  // whatever the probes' timing noise says.
  auto dominated = [&](const TargetChoice& c) {
    return c.integration == Integration::kPreintegrated &&
           std::any_of(met.begin(), met.end(), [&](const TargetChoice& o) {
             return o.integration == Integration::kPoint && o.sampling == c.sampling &&
                    o.data == c.data && o.stepFactor >= c.stepFactor;
           });
  };
  const TargetChoice* best = nullptr;
  for (const TargetChoice& c : met) {
    if (dominated(c)) continue;
    if (!best || c.predictedSeconds < best->predictedSeconds) best = &c;
  }
  return best ? *best : TargetChoice();
}

double probeSecondsFor(const std::vector<ProbeCost>& probes, double samples) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const ProbeCost& p : probes) {
    n += 1, sx += p.samples, sy += p.seconds, sxx += p.samples * p.samples;
    sxy += p.samples * p.seconds;
  }
  if (n == 0) return 0;
  const double den = n * sxx - sx * sx;
  const double slope = n >= 2 && den > 0 ? (n * sxy - sx * sy) / den : 0;
  if (!(slope > 0)) return sy / n;
  return std::max(0.0, (sy - slope * sx) / n) + slope * samples;
}

TargetChoice chooseForTarget(const std::string& folder, const std::string& var,
                             const LoadOptions& load, const TransferFunction& tf,
                             const std::vector<Camera>& views, const RenderOptions& base,
                             double targetDb, ProbedVolume* probed) {
  const auto start = std::chrono::steady_clock::now();
  const Camera& view = views.front();
  // The probes run side by side in TBB's loops: kept to --threads like the render.
  const auto limit = limitThreads(base.threads);
  Camera probe = view;
  probe.width = std::max(16, (view.width + kShrink - 1) / kShrink);
  probe.height = std::max(16, (view.height + kShrink - 1) / kShrink);
  // Probes' tiles are timed by their thread time: a full render's is that over the threads.
  const int threads = base.threads > 0 ? base.threads : tbb::this_task_arena::max_concurrency();
  Search s{tf,
           probe,
           targetDb,
           static_cast<double>(view.width) * view.height / (probe.width * probe.height) / threads,
           0,
           {},
           {},
           0,
           {},
           {}};
  // Early termination's error is at most 1 − threshold per pixel: kept 10 dB under the target.
  RenderOptions o = base;
  o.earlyTermination = std::max(0.99, 1 - 0.3 * std::pow(10.0, -targetDb / 20));
  s.etBound = 1 - o.earlyTermination;
  LoadOptions lq = load;
  lq.data = DataKind::kQ8;
  LoadStats q8Stats, fltStats;
  auto q8Volume = std::make_unique<Volume>(loadVolume(folder, var, lq, tf, views, &q8Stats));
  const Volume& q8 = *q8Volume;
  // The 8-bit cache's error: estimated from q8 probes; measured (a q8 probe against a float
  // one, where the dataset holds float data: .f32 or levels.vdb) when the estimate comes within
  // 3 dB of the target.
  std::unique_ptr<Volume> flt;
  double cap = 0;
  o.sampling = Sampling::kAdaptive;  // the first walk's (below)
  tbb::parallel_invoke([&] { cap = quantizationEstimate(q8, probe, tf, o); },
                       [&] { s.prefetch(q8, o); });
  bool measured = false;
  s.probes += 2;
  if (toDb(cap) < targetDb + kMarginDb + 3) try {
      LoadOptions lf = load;
      lf.data = DataKind::kFloat;
      flt = std::make_unique<Volume>(loadVolume(folder, var, lf, tf, views, &fltStats));
      RenderOptions p = o;
      p.stepFactor = 1;
      Image a, b;
      tbb::parallel_invoke([&] { a = renderVolume(q8, probe, tf, p); },
                           [&] { b = renderVolume(*flt, probe, tf, p); });
      cap = rmsDifference(a, b);
      measured = true;
      s.probes += 2;
    } catch (const Error&) {
      flt.reset();  // no float data: the cap cannot be measured, and float is not a choice
    }
  for (Sampling sampling : {Sampling::kAdaptive, Sampling::kUniform}) {
    o.sampling = sampling;
    s.walkMethods(q8, o, DataKind::kQ8, cap);
    if (s.met.empty() && flt) s.walkMethods(*flt, o, DataKind::kFloat, 0);
    if (!s.met.empty()) break;  // uniform sampling only when adaptive sampling cannot
  }
  if (s.met.empty()) {
    char msg[512];
    std::snprintf(
        msg, sizeof msg,
        "--target-psnr %g: the best setting tried (%s) is predicted to reach %.1f dB on "
        "this view%s; ask for at most %.0f dB",
        targetDb, s.best.describe().c_str(), s.best.predictedPsnr,
        flt ? "" : " (the dataset has no float data, so the 8-bit cache's error bounds it)",
        std::floor(s.best.predictedPsnr - kMarginDb));
    throw UsageError(msg);
  }
  TargetChoice c = fastestOf(s.met);
  if (probed) {
    const bool q = c.data == DataKind::kQ8;
    probed->volume = q ? std::move(q8Volume) : std::move(flt);
    probed->stats = q ? q8Stats : fltStats;
    c.loadSeconds = probed->stats.seconds;
  }
  c.probeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() -
                   c.loadSeconds;
  c.probes = s.probes;
  c.cacheErrorDb = toDb(cap);
  c.cacheMeasured = measured;
  return c;
}

}  // namespace amrcast::render
