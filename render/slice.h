// Maps of a 3D dataset on an axis-aligned plane (amrcast-render --slice x=V|y=V|z=V): each
// pixel takes the transfer function's colour of the reconstructed field there, opaque, and the
// EXR keeps the value itself in a channel named after the variable. Only the blocks the plane
// cuts are loaded.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "common/geometry.h"
#include "common/image.h"
#include "render/raycaster.h"
#include "render/transfer_function.h"
#include "render/volume.h"

namespace amrcast::render {

struct Slice {
  int axis = 2;      // the plane's normal: 0 x, 1 y, 2 z
  double value = 0;  // where it lies
  // The image's axes, right-handed with the normal: x-slices (y, z), y-slices (z, x), z-slices
  // (x, y); u to the right, v up.
  int u() const { return (axis + 1) % 3; }
  int v() const { return (axis + 2) % 3; }
  // Whether the plane cuts a block (half-open boxes, closed at the domain's upper faces).
  bool cuts(const VolumeBlock& b) const;
};

// "z=0.25" and the like; throws UsageError naming --slice.
Slice parseSlice(const std::string& spec);
// The image size that shows the domain's cross-section at its aspect ratio, `width` wide.
std::pair<int, int> sliceSize(const Box3& domain, const Slice& s, int width);

struct SliceStats {
  std::uint64_t pixels = 0;  // pixels the field was sampled at
  std::int64_t blocks = 0;   // blocks drawn
  double seconds = 0;
};

// The map: the domain's cross-section fills the image; pixel centres sample the block whose
// half-open box holds them. `overlay` draws the cut blocks' edges.
Image renderSlice(const Volume& volume, const Slice& slice, int width, int height,
                  const TransferFunction& tf, const std::string& variable, const Overlay& overlay,
                  SliceStats* stats = nullptr);

}  // namespace amrcast::render
