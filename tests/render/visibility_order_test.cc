// The front-to-back block order is a visibility order for every ray of the image: the blocks
// any ray meets, sorted by where it enters them, come in the order frontToBack gives. Checked
// on a random tree with a 3×2×2 root grid, for perspective views from outside, from inside a
// block, from a block's corner plane, and orthographic ones.
#include "render/visibility_order.h"

#include <gtest/gtest.h>

#include <map>

#include "render/raycaster.h"
#include "synth/datasets.h"
#include "tests/render/render_test_util.h"

namespace amrcast::render {
namespace {

const std::string& dataset() {
  static const std::string ds = [] {
    synth::RandomOptions o;
    o.seed = 21;
    o.levels = 5;
    o.rootBlocks = {3, 2, 2};
    return test::makeDataset(synth::randomTree(o), "visibility-order");
  }();
  return ds;
}

// For every pixel, the sampled blocks its ray meets must appear in `order` by entry depth.
// Returns the number of (pixel, block) pairs checked.
int checkOrder(const Volume& v, const Camera& cam, const std::vector<int>& order) {
  std::map<int, int> position;
  for (std::size_t i = 0; i < order.size(); ++i) position[order[i]] = static_cast<int>(i);
  int pairs = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      Vec3 o, d;
      cam.ray(x, y, &o, &d);
      std::vector<std::pair<double, int>> hits;  // entry depth, position
      for (std::size_t id = 0; id < v.blocks.size(); ++id) {
        const VolumeBlock& b = v.blocks[id];
        double t0, t1;
        if (!b.sampled || !clipRay(b.box, b.upperClosed, o, d, &t0, &t1)) continue;
        if (!(t1 > 0)) continue;  // behind the eye
        t0 = std::max(t0, 0.0);
        EXPECT_TRUE(position.count(static_cast<int>(id))) << "block " << id << " left out";
        hits.emplace_back(t0, position[static_cast<int>(id)]);
      }
      std::sort(hits.begin(), hits.end());
      for (std::size_t i = 1; i < hits.size(); ++i) {
        EXPECT_LT(hits[i - 1].second, hits[i].second)
            << "pixel " << x << "," << y << ": a block entered at " << hits[i].first
            << " comes before one entered at " << hits[i - 1].first;
        ++pairs;
      }
    }
  }
  return pairs;
}

TEST(VisibilityOrder, EveryRayMeetsBlocksInTheOrderGiven) {
  LoadOptions lo;
  lo.cull = false;
  const Volume v = loadVolume(dataset(), "dens", lo, test::constantOpacity(0.1),
                              Camera::frame({{-1, -1, -1}, {1, 1, 1}}, 8, 8), nullptr);
  ASSERT_GT(v.blocks.size(), 100u);
  ASSERT_EQ(v.roots.size(), 12u);
  const Box3& d = v.domain;
  const Vec3 c = d.center(), e = d.extent();
  struct View {
    const char* what;
    Camera cam;
  };
  std::vector<View> views;
  auto perspective = [&](const char* what, Vec3 eye, Vec3 at, double fov) {
    Camera cam;
    cam.eye = eye, cam.lookAt = at, cam.up = {0.1, 1, 0.2}, cam.fovDeg = fov;
    cam.width = cam.height = 24;
    views.push_back({what, cam});
  };
  perspective("outside, 3/4", c + Vec3{2.1 * e.x, 1.3 * e.y, 1.7 * e.z}, c, 40);
  perspective("outside, below", c + Vec3{-0.3 * e.x, -2.5 * e.y, 0.4 * e.z}, c, 40);
  perspective("inside a block", c + Vec3{0.13 * e.x, -0.21 * e.y, 0.07 * e.z}, d.lo, 120);
  perspective("inside, looking back", c + Vec3{-0.31 * e.x, 0.17 * e.y, 0.29 * e.z}, d.hi, 150);
  // On the root grid's split planes (x = lo + e.x/3, y = centre) and a corner of blocks.
  perspective("on split planes", {d.lo.x + e.x / 3, c.y, c.z}, {d.hi.x, d.hi.y, d.lo.z}, 100);
  for (Vec3 dir : {Vec3{0.3, -0.5, -0.8}, Vec3{-0.7, 0.2, 0.6}, Vec3{0, 0, -1}}) {
    Camera cam;
    cam.ortho = true;
    cam.orthoWidth = 1.8 * e.x;
    cam.eye = c - dir * (3 * e.x), cam.lookAt = c, cam.up = {0, 1, 0.1};
    cam.width = cam.height = 24;
    views.push_back({"orthographic", cam});
  }
  for (const View& view : views) {
    SCOPED_TRACE(view.what);
    const std::vector<int> order =
        frontToBack(v, view.cam, [](const VolumeBlock&) { return true; });
    int sampled = 0;
    for (const VolumeBlock& b : v.blocks) sampled += b.sampled ? 1 : 0;
    EXPECT_EQ(static_cast<int>(order.size()), sampled) << "every sampled block, once";
    EXPECT_GT(checkOrder(v, view.cam, order), 300) << "rays that cross several blocks";
  }
}

}  // namespace
}  // namespace amrcast::render
