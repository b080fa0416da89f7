// Front-to-back order of a volume's sampled blocks for one camera (DESIGN §5): the blocks a ray
// meets come in this order for every ray of the image, so a renderer can walk blocks instead of
// rays and composite each pixel "over" as it goes. The root grid is ordered like a k-d tree
// (each split plane's eye side first), each node's children by the eye's side of its three
// mid-planes (perspective) or by the signs of the view direction (orthographic).
#pragma once

#include <vector>

#include "render/camera.h"
#include "render/volume.h"

namespace amrcast::render {

// The child (octant: bit a set for the upper half on axis a) a node visits at `position` 0–7,
// when `upperFirst` has bit a set for the axes whose upper half faces the eye. Counting up from
// the eye's own octant visits each child after every child that can hide it.
inline int childAt(int position, int upperFirst) {
  return position ^ upperFirst;
}

// Bit a set when the upper side of a plane normal to axis a at `plane` faces the camera.
int upperFirst(const Camera& camera, const Vec3& plane);

// The root blocks in k-d order (internal; frontToBack's first step).
std::vector<int> orderRoots(const Volume& volume, const Camera& camera);

// The sampled blocks for which take(block) is true, front to back. A block that contains the
// eye comes before every block it could hide; blocks behind the eye come wherever the tree puts
// them (no ray of the image meets them).
template <typename Take>
std::vector<int> frontToBack(const Volume& volume, const Camera& camera, Take&& take) {
  std::vector<int> order;
  std::vector<int> stack;  // nodes still to visit, the next on top
  const std::vector<int> roots = orderRoots(volume, camera);
  stack.assign(roots.rbegin(), roots.rend());
  while (!stack.empty()) {
    const int id = stack.back();
    stack.pop_back();
    const VolumeBlock& b = volume.blocks[static_cast<std::size_t>(id)];
    if (b.sampled) {
      if (take(b)) order.push_back(id);
      continue;
    }
    const Vec3 mid = b.box.center();
    const int mask = upperFirst(camera, mid);
    int child[8] = {-1, -1, -1, -1, -1, -1, -1, -1};  // by octant
    for (int c : b.children) {
      if (c < 0) continue;
      const Vec3 m = volume.blocks[static_cast<std::size_t>(c)].box.center();
      child[(m.x >= mid.x ? 1 : 0) | (m.y >= mid.y ? 2 : 0) | (m.z >= mid.z ? 4 : 0)] = c;
    }
    for (int p = 7; p >= 0; --p) {
      const int c = child[childAt(p, mask)];
      if (c >= 0) stack.push_back(c);
    }
  }
  return order;
}

}  // namespace amrcast::render
