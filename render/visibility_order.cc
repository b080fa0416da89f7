// Front-to-back block order; see visibility_order.h.
#include "render/visibility_order.h"

#include <algorithm>

namespace amrcast::render {

int upperFirst(const Camera& camera, const Vec3& plane) {
  const Vec3 d = camera.forward();
  int mask = 0;
  for (int a = 0; a < 3; ++a) {
    const bool upper = camera.ortho ? d[a] < 0 : camera.eye[a] >= plane[a];
    if (upper) mask |= 1 << a;
  }
  return mask;
}

namespace {

// Appends roots [begin, end) in k-d order: split on the axis where their lower corners spread
// most, at a plane between two of them, the camera's side first. FLASH's roots lie on a grid,
// so such a plane always separates them.
void orderRange(const Volume& v, const Camera& camera, std::vector<int>::iterator begin,
                std::vector<int>::iterator end, std::vector<int>* out) {
  if (end - begin <= 1) {
    out->insert(out->end(), begin, end);
    return;
  }
  auto lo = [&](int id, int a) { return v.blocks[static_cast<std::size_t>(id)].box.lo[a]; };
  int axis = 0;
  double spread = -1;
  for (int a = 0; a < 3; ++a) {
    const auto [mn, mx] =
        std::minmax_element(begin, end, [&](int p, int q) { return lo(p, a) < lo(q, a); });
    if (lo(*mx, a) - lo(*mn, a) > spread) spread = lo(*mx, a) - lo(*mn, a), axis = a;
  }
  std::sort(begin, end, [&](int p, int q) { return lo(p, axis) < lo(q, axis); });
  // The median's lower corner, or the next distinct one above the smallest.
  auto split = begin + (end - begin) / 2;
  while (split != begin && lo(*(split - 1), axis) == lo(*split, axis)) --split;
  if (split == begin) {
    while (split != end && lo(*split, axis) == lo(*begin, axis)) ++split;
  }
  Vec3 plane = v.blocks[static_cast<std::size_t>(*split)].box.lo;
  const bool upper = (upperFirst(camera, plane) >> axis) & 1;
  if (upper) {
    orderRange(v, camera, split, end, out);
    orderRange(v, camera, begin, split, out);
  } else {
    orderRange(v, camera, begin, split, out);
    orderRange(v, camera, split, end, out);
  }
}

}  // namespace

std::vector<int> orderRoots(const Volume& volume, const Camera& camera) {
  std::vector<int> roots = volume.roots, out;
  out.reserve(roots.size());
  orderRange(volume, camera, roots.begin(), roots.end(), &out);
  return out;
}

}  // namespace amrcast::render
