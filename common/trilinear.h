// Trilinear interpolation, the one formula the conversion, the tracer and the q8 kernel's
// portable path use (the AVX2 path computes the same lerps in registers): corners c[0..7] with
// x fastest (c[1] is +x, c[2] +y, c[4] +z), fractions (u, v, w) in [0, 1], each step in the lerp
// form a + (b − a)·t. With `grad`, also the analytic gradient in cell units (d/du, d/dv, d/dw).
#pragma once

namespace amrcast {

template <typename T>
[[gnu::always_inline]] inline T trilinear(const T c[8], T u, T v, T w, T* grad = nullptr) {
  const T x0 = c[0] + (c[1] - c[0]) * u, x1 = c[2] + (c[3] - c[2]) * u;
  const T x2 = c[4] + (c[5] - c[4]) * u, x3 = c[6] + (c[7] - c[6]) * u;
  const T y0 = x0 + (x1 - x0) * v, y1 = x2 + (x3 - x2) * v;
  if (grad) {
    const T gx0 = (c[1] - c[0]) * (1 - v) + (c[3] - c[2]) * v;
    const T gx1 = (c[5] - c[4]) * (1 - v) + (c[7] - c[6]) * v;
    grad[0] = gx0 * (1 - w) + gx1 * w;
    grad[1] = (x1 - x0) * (1 - w) + (x3 - x2) * w;
    grad[2] = y1 - y0;
  }
  return y0 + (y1 - y0) * w;
}

}  // namespace amrcast
