// Front-to-back "over" (paper §3.1.2) on premultiplied RGBA, the one formula every renderer,
// segment compositor and image compositor uses: out = front + (1 − front.a) · back.
// `out` may be `front` or `back`.
#pragma once

namespace amrcast::render {

template <typename T, typename U>
[[gnu::always_inline]] inline void over(const T* front, const U* back, T* out) {
  const T t = 1 - front[3];
  for (int c = 0; c < 4; ++c) out[c] = front[c] + t * back[c];
}

// A ray segment composited front to back: premultiplied colour and opacity, and the
// transmittance left. The transmittance is kept as its own product (not 1 − a) so that a long
// run of faint samples keeps its relative precision.
struct SegmentAccum {
  double r = 0, g = 0, b = 0, a = 0, t = 1;
  void add(double sr, double sg, double sb, double sa) {  // sample behind, premultiplied
    r += t * sr, g += t * sg, b += t * sb, a += t * sa;
    t -= t * sa;
  }
};

}  // namespace amrcast::render
