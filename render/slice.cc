// Slice maps; see slice.h.
#include "render/slice.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "common/error.h"
#include "render/block_sample.h"

namespace amrcast::render {
namespace {

// A data value from a sample: float bricks hold it; q8 bricks hold a fractional code, placed
// between the two codes' values.
double valueOf(const Volume& vol, const VolumeBlock& b, double sample) {
  if (!b.q8) return sample;
  const double q = std::clamp(sample, 0.0, 255.0);
  const int i = std::min(static_cast<int>(q), 254);
  const double lo = vol.quantizer.dequantize(static_cast<std::uint8_t>(i));
  const double hi = vol.quantizer.dequantize(static_cast<std::uint8_t>(i + 1));
  return lo + (q - i) * (hi - lo);
}

bool inside(double x, double lo, double hi, bool upperClosed) {
  return x >= lo && (x < hi || (upperClosed && x == hi));
}

}  // namespace

bool Slice::cuts(const VolumeBlock& b) const {
  return cutsPlane(b, axis, value);
}

Slice parseSlice(const std::string& spec) {
  Slice s;
  const std::size_t eq = spec.find('=');
  const std::string axis = spec.substr(0, eq);
  if (eq == std::string::npos || (axis != "x" && axis != "y" && axis != "z"))
    throw UsageError("--slice: '" + spec + "' is not x=V, y=V or z=V");
  s.axis = axis[0] - 'x';
  std::size_t used = 0;
  try {
    s.value = std::stod(spec.substr(eq + 1), &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != spec.size() - eq - 1 || !std::isfinite(s.value))
    throw UsageError("--slice: '" + spec + "' is not x=V, y=V or z=V");
  return s;
}

std::pair<int, int> sliceSize(const Box3& domain, const Slice& s, int width) {
  const double eu = domain.hi[s.u()] - domain.lo[s.u()], ev = domain.hi[s.v()] - domain.lo[s.v()];
  const int height = std::max(1, static_cast<int>(std::lround(width * ev / eu)));
  return {width, height};
}

Image renderSlice(const Volume& vol, const Slice& s, int width, int height,
                  const TransferFunction& tf, const std::string& variable, const Overlay& overlay,
                  SliceStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const Box3& d = vol.domain;
  if (!inside(s.value, d.lo[s.axis], d.hi[s.axis], true)) {
    std::ostringstream m;
    m << "--slice: "
      << "xyz"[s.axis] << "=" << s.value << " lies outside the domain [" << d.lo[s.axis] << ", "
      << d.hi[s.axis] << "]";
    throw UsageError(m.str());
  }
  Image img(width, height);
  img.valueName = variable;
  img.value.assign(static_cast<std::size_t>(width) * height, 0.0f);
  const int u = s.u(), v = s.v();
  const double du = (d.hi[u] - d.lo[u]) / width, dv = (d.hi[v] - d.lo[v]) / height;
  // The overlay's colour, premultiplied in linear light.
  float edge[4];
  for (int c = 0; c < 3; ++c) edge[c] = srgbToLinear(overlay.color[c]) * overlay.color[3];
  edge[3] = overlay.color[3];
  SliceStats st;
  for (const VolumeBlock& b : vol.blocks) {
    if (!b.loaded || !b.sampled || !s.cuts(b)) continue;
    ++st.blocks;
    // The pixels whose centres may lie in the block, then the exact half-open test.
    const int x0 = std::max(0, static_cast<int>(std::floor((b.box.lo[u] - d.lo[u]) / du - 0.5)));
    const int x1 = std::min(width, static_cast<int>(std::ceil((b.box.hi[u] - d.lo[u]) / du)) + 1);
    const int y0 = std::max(0, static_cast<int>(std::floor((d.hi[v] - b.box.hi[v]) / dv - 0.5)));
    const int y1 = std::min(height, static_cast<int>(std::ceil((d.hi[v] - b.box.lo[v]) / dv)) + 1);
    const bool edges = overlay.draws(b);
    for (int y = y0; y < y1; ++y) {
      const double pv = d.hi[v] - (y + 0.5) * dv;
      if (!inside(pv, b.box.lo[v], b.box.hi[v], b.upperClosed[v])) continue;
      for (int x = x0; x < x1; ++x) {
        const double pu = d.lo[u] + (x + 0.5) * du;
        if (!inside(pu, b.box.lo[u], b.box.hi[u], b.upperClosed[u])) continue;
        Vec3 p;
        p[s.axis] = s.value;
        p[u] = pu;
        p[v] = pv;
        const double value = valueOf(vol, b, sampleBlock(b, p));
        const Rgba c = tf.evaluate(value);
        float* px = img.pixel(x, y);
        px[0] = c.r, px[1] = c.g, px[2] = c.b, px[3] = 1;
        img.value[static_cast<std::size_t>(y) * width + x] = static_cast<float>(value);
        ++st.pixels;
        if (edges) {
          const double half = 0.5 * overlay.width;
          const bool near = std::min(pu - b.box.lo[u], b.box.hi[u] - pu) < half * du ||
                            std::min(pv - b.box.lo[v], b.box.hi[v] - pv) < half * dv;
          if (near) {
            for (int k = 0; k < 4; ++k) px[k] = edge[k] + (1 - edge[3]) * px[k];
          }
        }
      }
    }
  }
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return img;
}

}  // namespace amrcast::render
