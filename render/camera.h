// Cameras (DESIGN §5): perspective or orthographic, rays set up in double.
#pragma once

#include <string>
#include <vector>

#include "common/geometry.h"

namespace amrcast::render {

struct Camera {
  Vec3 eye{0, 0, 5}, lookAt{0, 0, 0}, up{0, 1, 0};
  double fovDeg = 30;  // vertical field of view (perspective)
  bool ortho = false;
  double orthoWidth = 2;  // visible width in world units (orthographic)
  int width = 512, height = 512;

  // The ray through pixel (x, y) sample point (sx, sy) ∈ [0,1)², y down; d is unit length.
  // Perspective rays start at the eye; orthographic ones on the plane through the eye.
  void ray(int x, int y, Vec3* origin, Vec3* direction, double sx = 0.5, double sy = 0.5) const;
  // World-space width of one pixel at distance t along a ray.
  double pixelWidth(double t) const;
  // Screen position (pixels) of a world point; false if it is behind the camera.
  bool project(Vec3 p, double* px, double* py) const;
  Vec3 forward() const;
  // Screen bounding rectangle (pixels) of a box's corners in front of the camera; returns how
  // many of the 8 corners are in front.
  int screenBounds(const Box3& b, double* x0, double* y0, double* x1, double* y1) const;

  // A default view that frames the whole domain: looking at its centre from a 3/4 view.
  static Camera frame(const Box3& domain, int width, int height);
  // "eye x y z", "look_at x y z", "up x y z", "fov DEG" or "ortho WIDTH", "size WxH"; '#' comments.
  static Camera parse(const std::string& text, const std::string& where, Camera base);
  static Camera load(const std::string& path, Camera base);
  // Several views (batch rendering): lines before the first "view" line apply to every view;
  // each "view" line starts one, which changes what it names. Without "view" lines, one view.
  static std::vector<Camera> parseViews(const std::string& text, const std::string& where,
                                        Camera base);
  static std::vector<Camera> loadViews(const std::string& path, Camera base);
  // n views evenly spaced on the circle the eye sweeps about the up axis through look_at,
  // starting at `start`.
  static std::vector<Camera> orbit(const Camera& start, int n);
  std::string toText() const;    // the camera-file form, full precision
  std::string describe() const;  // as command-line options
  // Throws UsageError when the camera cannot form an image.
  void validate() const;
};

// Camera::ray with the camera's frame worked out once, for casting many rays (same numbers).
class RayGenerator {
 public:
  explicit RayGenerator(const Camera& camera);
  void ray(int x, int y, Vec3* origin, Vec3* direction, double sx = 0.5, double sy = 0.5) const;

 private:
  Vec3 eye_, f_, r_, u_;  // forward, right, up: orthonormal
  int width_, height_;
  double aspect_;
  bool ortho_;
  double halfWidth_, tanHalfFov_;
};

}  // namespace amrcast::render
