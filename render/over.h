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

}  // namespace amrcast::render
