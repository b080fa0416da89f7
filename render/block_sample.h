// The trilinear field of one loaded block at a point, shared by the ray caster and the slice
// maps: inline, since the casting loops call it per sample.
#pragma once

#include <algorithm>
#include <cstdint>

#include "common/trilinear.h"
#include "render/volume.h"

namespace amrcast::render {

// The value at p (clamped into the block): data units for float bricks, the fractional
// quantized value for q8 bricks; with grad, also the gradient in data (or quantized) units per
// length. A 2D block's one vertex layer (verts.k 1) is interpolated bilinearly: its z stride is
// 0, so the upper corners repeat the lower ones.
inline double sampleBlock(const VolumeBlock& b, Vec3 p, Vec3* grad = nullptr) {
  std::int64_t idx[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    const std::int64_t cells = b.verts[a] - 1;
    if (cells == 0) {
      idx[a] = 0;
      t[a] = 0;
      continue;
    }
    double u = (p[a] - b.box.lo[a]) / b.cell[a];
    u = std::min(std::max(u, 0.0), static_cast<double>(cells));
    const std::int64_t i = std::min<std::int64_t>(static_cast<std::int64_t>(u), cells - 1);
    idx[a] = i;
    t[a] = u - static_cast<double>(i);
  }
  double c[8];
  const std::int64_t base = (idx[2] * b.verts.j + idx[1]) * b.verts.i + idx[0];
  const std::int64_t sy = b.verts.i, sz = b.verts.k > 1 ? b.verts.i * b.verts.j : 0;
  const std::int64_t off[8] = {0, 1, sy, sy + 1, sz, sz + 1, sz + sy, sz + sy + 1};
  if (b.q8) {
    for (int k = 0; k < 8; ++k) c[k] = b.q8[base + off[k]];
  } else {
    for (int k = 0; k < 8; ++k) c[k] = b.values[static_cast<std::size_t>(base + off[k])];
  }
  if (!grad) return trilinear(c, t[0], t[1], t[2]);
  double g[3];
  const double value = trilinear(c, t[0], t[1], t[2], g);
  grad->x = g[0] / b.cell.x;
  grad->y = g[1] / b.cell.y;
  grad->z = g[2] / b.cell.z;
  return value;
}

}  // namespace amrcast::render
