// Render test helpers; see render_test_util.h.
#include "tests/render/render_test_util.h"

#include <cmath>

#include "convert/conversion.h"
#include "flash/flash_file.h"
#include "tests/test_util.h"

namespace amrcast::test {

std::string makeDataset(const Hierarchy& h, const std::string& name, bool uniform,
                        dataset::Mapping quantize) {
  const std::string dir = scratchDir("render-" + name);
  flash::WriteOptions w;
  w.precision = flash::Precision::kFloat64;
  flash::writeFlash(dir + "/input", h, w);
  convert::ConvertOptions o;
  o.input = dir + "/input";
  o.output = dir + "/ds";
  o.progress = false;
  o.uniform = uniform;
  o.uniformVdb = uniform;
  o.quantize = quantize;
  convert::convertDataset(o);
  return dir + "/ds";
}

Image renderDataset(const std::string& folder, const std::string& var, const render::Camera& cam,
                    const render::TransferFunction& tf, Scene& s) {
  render::Volume v = render::loadVolume(folder, var, s.load, tf, cam, &s.loadStats);
  return render::renderVolume(v, cam, tf, s.render, &s.renderStats);
}

render::TransferFunction constantOpacity(double a) {
  const float f = static_cast<float>(a);
  return render::TransferFunction({{-1e30, {1, 1, 1, f}}, {1e30, {1, 1, 1, f}}});
}

render::Camera orthoAlongZ(const Box3& d, int n) {
  render::Camera c;
  c.ortho = true;
  c.orthoWidth = d.extent().x;
  c.width = c.height = n;
  c.lookAt = d.center();
  c.eye = d.center() + Vec3{0, 0, 3 * d.extent().z};
  c.up = {0, 1, 0};
  return c;
}

double maxAbsDiff(const Image& a, const Image& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i)
    m = std::max(m, std::fabs(double(a.rgba[i]) - b.rgba[i]));
  return m;
}

bool allFinite(const Image& a) {
  for (float x : a.rgba) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace amrcast::test
