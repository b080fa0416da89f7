// Cameras; see camera.h.
#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "common/error.h"

namespace amrcast::render {
namespace {

Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
Vec3 normalize(Vec3 a) {
  const double n = std::sqrt(dot(a, a));
  return n > 0 ? a * (1.0 / n) : a;
}
constexpr double kPi = 3.14159265358979323846;

}  // namespace

Vec3 Camera::forward() const {
  return normalize(lookAt - eye);
}

void Camera::validate() const {
  if (width < 1 || height < 1) throw UsageError("--size: the image needs at least 1x1 pixels");
  if (static_cast<double>(width) * height > 1.0e9) throw UsageError("--size: more than 1e9 pixels");
  const Vec3 f = lookAt - eye;
  if (!(dot(f, f) > 0)) throw UsageError("camera: --eye and --look-at are the same point");
  const Vec3 side = cross(f, up);
  if (!(dot(side, side) > 1e-24 * dot(f, f) * dot(up, up)))
    throw UsageError("camera: --up is parallel to the view direction");
  if (ortho && !(orthoWidth > 0 && std::isfinite(orthoWidth)))
    throw UsageError("--ortho: the width must be positive");
  if (!ortho && !(fovDeg > 0 && fovDeg < 180))
    throw UsageError("--fov: must lie strictly between 0 and 180 degrees");
  for (double v : {eye.x, eye.y, eye.z, lookAt.x, lookAt.y, lookAt.z, up.x, up.y, up.z}) {
    if (!std::isfinite(v)) throw UsageError("camera: coordinates must be finite");
  }
}

RayGenerator::RayGenerator(const Camera& c)
    : eye_(c.eye),
      f_(c.forward()),
      r_(normalize(cross(f_, c.up))),
      u_(cross(r_, f_)),
      width_(c.width),
      height_(c.height),
      aspect_(static_cast<double>(c.width) / c.height),
      ortho_(c.ortho),
      halfWidth_(c.orthoWidth / 2),
      tanHalfFov_(std::tan(c.fovDeg * kPi / 360.0)) {}

void RayGenerator::ray(int x, int y, Vec3* o, Vec3* d, double sx, double sy) const {
  const double nx = ((x + sx) / width_) * 2 - 1;   // -1 … 1 left to right
  const double ny = 1 - ((y + sy) / height_) * 2;  // -1 … 1 bottom to top
  if (ortho_) {
    const double hh = halfWidth_ / aspect_;
    *o = eye_ + r_ * (nx * halfWidth_) + u_ * (ny * hh);
    *d = f_;
  } else {
    const double th = tanHalfFov_;
    *o = eye_;
    *d = normalize(f_ + r_ * (nx * th * aspect_) + u_ * (ny * th));
  }
}

void Camera::ray(int x, int y, Vec3* o, Vec3* d, double sx, double sy) const {
  RayGenerator(*this).ray(x, y, o, d, sx, sy);
}

double Camera::pixelWidth(double t) const {
  if (ortho) return orthoWidth / width;
  return 2 * t * std::tan(fovDeg * kPi / 360.0) / height;
}

namespace {

// Camera::project with the camera's frame and field of view worked out once, for projecting
// many points (the same numbers): a box's eight corners, a frame's blocks.
class Projector {
 public:
  explicit Projector(const Camera& c)
      : c_(c),
        f_(c.forward()),
        r_(normalize(cross(f_, c.up))),
        u_(cross(r_, f_)),
        aspect_(static_cast<double>(c.width) / c.height),
        th_(c.ortho ? 0 : std::tan(c.fovDeg * kPi / 360.0)) {}

  bool operator()(Vec3 p, double* px, double* py) const {
    const Vec3 q = p - c_.eye;
    const double z = dot(q, f_);
    double nx, ny;
    if (c_.ortho) {
      const double hw = c_.orthoWidth / 2, hh = hw / aspect_;
      nx = dot(q, r_) / hw;
      ny = dot(q, u_) / hh;
    } else {
      if (z <= 0) return false;
      nx = dot(q, r_) / (z * th_ * aspect_);
      ny = dot(q, u_) / (z * th_);
    }
    *px = (nx + 1) / 2 * c_.width;
    *py = (1 - ny) / 2 * c_.height;
    return true;
  }

 private:
  const Camera& c_;
  Vec3 f_, r_, u_;
  double aspect_, th_;
};

}  // namespace

bool Camera::project(Vec3 p, double* px, double* py) const {
  return Projector(*this)(p, px, py);
}

int Camera::screenBounds(const Box3& b, double* x0, double* y0, double* x1, double* y1) const {
  *x0 = *y0 = 1e300;
  *x1 = *y1 = -1e300;
  int front = 0;
  const Projector project(*this);
  for (int c = 0; c < 8; ++c) {
    const Vec3 p{(c & 1) ? b.hi.x : b.lo.x, (c & 2) ? b.hi.y : b.lo.y, (c & 4) ? b.hi.z : b.lo.z};
    double px, py;
    if (!project(p, &px, &py)) continue;
    ++front;
    *x0 = std::min(*x0, px), *x1 = std::max(*x1, px), *y0 = std::min(*y0, py),
    *y1 = std::max(*y1, py);
  }
  return front;
}

Camera Camera::frame(const Box3& domain, int width, int height) {
  Camera c;
  c.width = width;
  c.height = height;
  const Vec3 e = domain.extent();
  const double radius = 0.5 * std::sqrt(dot(e, e));
  c.lookAt = domain.center();
  const Vec3 dir = normalize(Vec3{0.55, 0.45, 0.70});
  c.fovDeg = 30;
  // The bounding sphere fits the narrower of the two fields of view (the horizontal one of a tall
  // image), with 2% to spare.
  const double halfV = c.fovDeg * kPi / 360.0;
  const double half = width >= height ? halfV : std::atan(std::tan(halfV) * width / height);
  const double dist = radius / std::sin(half) * 1.02;
  c.eye = c.lookAt + dir * dist;
  c.up = {0, 1, 0};
  return c;
}

Camera Camera::parse(const std::string& text, const std::string& where, Camera c) {
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key)) continue;
    auto bad = [&](const std::string& what) {
      return FormatError(where + ":" + std::to_string(n) + ": " + what);
    };
    auto vec = [&]() {
      Vec3 v;
      if (!(ls >> v.x >> v.y >> v.z)) throw bad("'" + key + "' needs three numbers");
      return v;
    };
    if (key == "eye")
      c.eye = vec();
    else if (key == "look_at")
      c.lookAt = vec();
    else if (key == "up")
      c.up = vec();
    else if (key == "fov") {
      if (!(ls >> c.fovDeg)) throw bad("'fov' needs a number");
      c.ortho = false;
    } else if (key == "ortho") {
      if (!(ls >> c.orthoWidth)) throw bad("'ortho' needs a width");
      c.ortho = true;
    } else if (key == "size") {
      std::string s;
      char x = 0;
      if (!(ls >> s)) throw bad("'size' needs WxH");
      std::istringstream ss(s);
      if (!(ss >> c.width >> x >> c.height) || x != 'x') throw bad("'size' needs WxH");
    } else {
      throw bad("unknown key '" + key + "' (eye, look_at, up, fov, ortho, size)");
    }
    std::string extra;
    if (ls >> extra) throw bad("unexpected '" + extra + "'");
  }
  try {
    c.validate();
  } catch (const UsageError& e) {
    throw FormatError(where + ": " + e.what());
  }
  return c;
}

Camera Camera::load(const std::string& path, Camera base) {
  std::ifstream in(path);
  if (!in) throw FormatError(path + ": cannot read the camera file");
  std::ostringstream s;
  s << in.rdbuf();
  return parse(s.str(), path, base);
}

std::vector<Camera> Camera::parseViews(const std::string& text, const std::string& where,
                                       Camera base) {
  // Split into the lines before the first "view" (shared by every view) and one chunk per view;
  // each chunk is parsed with the other lines blanked, so that errors keep their line numbers.
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::vector<int> chunk(lines.size(), 0);
  int views = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::string code = lines[i].substr(0, lines[i].find('#'));
    std::istringstream ls(code);
    std::string key, extra;
    if (ls >> key && key == "view") {
      if (ls >> extra)
        throw FormatError(where + ":" + std::to_string(i + 1) + ": 'view' takes nothing after it");
      ++views;
      lines[i].clear();
    }
    chunk[i] = views;
  }
  auto only = [&](int k) {
    std::string t;
    for (std::size_t i = 0; i < lines.size(); ++i) t += (chunk[i] == k ? lines[i] : "") + "\n";
    return t;
  };
  const Camera shared = parse(only(0), where, base);
  if (views == 0) return {shared};
  std::vector<Camera> out;
  for (int k = 1; k <= views; ++k) out.push_back(parse(only(k), where, shared));
  return out;
}

std::vector<Camera> Camera::loadViews(const std::string& path, Camera base) {
  std::ifstream in(path);
  if (!in) throw FormatError(path + ": cannot read the camera file");
  std::ostringstream s;
  s << in.rdbuf();
  return parseViews(s.str(), path, base);
}

std::vector<Camera> Camera::orbit(const Camera& start, int n) {
  if (n < 1) throw UsageError("--orbit: the number of views must be at least 1");
  // Rotate the eye about the axis through look_at along up (Rodrigues), keeping its distance.
  const Vec3 k = normalize(start.up);
  const Vec3 v = start.eye - start.lookAt;
  std::vector<Camera> out;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    const double c = std::cos(a), s = std::sin(a);
    const Vec3 r = v * c + cross(k, v) * s + k * (dot(k, v) * (1 - c));
    Camera cam = start;
    cam.eye = start.lookAt + r;
    out.push_back(cam);
  }
  return out;
}

std::string Camera::toText() const {
  std::ostringstream s;
  s.precision(17);
  s << "eye " << eye.x << " " << eye.y << " " << eye.z << "\nlook_at " << lookAt.x << " "
    << lookAt.y << " " << lookAt.z << "\nup " << up.x << " " << up.y << " " << up.z << "\n";
  if (ortho)
    s << "ortho " << orthoWidth << "\n";
  else
    s << "fov " << fovDeg << "\n";
  s << "size " << width << "x" << height << "\n";
  return s.str();
}

std::string Camera::describe() const {
  std::ostringstream s;
  s.precision(10);
  s << "--eye " << eye.x << "," << eye.y << "," << eye.z << " --look-at " << lookAt.x << ","
    << lookAt.y << "," << lookAt.z << " --up " << up.x << "," << up.y << "," << up.z;
  if (ortho)
    s << " --ortho " << orthoWidth;
  else
    s << " --fov " << fovDeg;
  s << " --size " << width << "x" << height;
  return s.str();
}

}  // namespace amrcast::render
