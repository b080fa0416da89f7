// The ray caster's inner loop for 8-bit bricks: trilinear samples of a (n+1)³ vertex brick,
// classified through a transfer-function table pre-corrected for one step, composited front to
// back. One AVX2 version, eight samples at a time, and a portable one that computes the same
// numbers; the AVX2 one is used where the CPU has it (q8KernelSimd()).
#pragma once

#include <cstdint>

#include "render/over.h"
#include "render/preintegration.h"

namespace amrcast::render {

// Transfer function table entry q (0–255): colour at quantized value q, and the opacity of a
// sample standing for exactly one step. Values between entries interpolate linearly.
struct StepEntry {
  float r, g, b, a;
};

// One ray through one brick.
struct Q8Ray {
  const std::uint8_t* brick = nullptr;  // x fastest; nx·ny·nz vertices, each n ≥ 2
  int nx = 0, ny = 0, nz = 0;
  double ox = 0, oy = 0, oz = 0;  // the ray in the brick's cell coordinates: p(t) = o + t·d
  double dx = 0, dy = 0, dz = 0;
  double step = 0;
  const StepEntry* table = nullptr;  // 256 entries, for this step
  const double* depth = nullptr;     // 256 entries: optical depth per unit length, ≤ DBL_MAX
  double stopT = -1;                 // early termination: stop once transmittance ≤ stopT
  // The samples of the whole run a castQ8 call takes part of (its transparent ends left out);
  // it decides how the part is sampled, so that it gets the same numbers as the whole. 0: the
  // call's own [k0, k1).
  double runSamples = 0;
};

// Samples t = k·step for k = k0, k0 + 1, … below k1 into seg; stops after the sample that
// leaves seg->t ≤ ray.stopT. Returns the samples taken. Each stands for one step, except the
// run's first (wFirst) and last (wLast): a chord's ends, with one sample wFirst; those take
// their opacity from the optical depth as in sampleQ8.
std::int64_t castQ8(const Q8Ray& ray, double k0, double k1, double wFirst, double wLast,
                    SegmentAccum* seg, bool simd);

// One sample at t standing for length w (a chord's first or last, w ≠ step), with opacity
// 1 − exp(−depth·w) from the optical depth table.
void sampleQ8(const Q8Ray& ray, double t, double w, SegmentAccum* seg);

// Pre-integration (preintegration.h) of the chord [t0, t1) with the samples t = k·step,
// k0 ≤ k < k1, between: the value at t0, at each t_k and at t1, and each interval between them
// integrated through `table` over its length in reference lengths (× invRef); stops after the
// interval that leaves seg->t ≤ ray.stopT. Returns the values taken. The AVX2 version computes
// the values eight at a time.
std::int64_t castQ8Preintegrated(const Q8Ray& ray, const Preintegration& table, double t0,
                                 double t1, double k0, double k1, double invRef, SegmentAccum* seg,
                                 bool simd);

// Whether castQ8(…, simd = true) runs the AVX2 kernel on this CPU.
bool q8KernelSimd();

}  // namespace amrcast::render
