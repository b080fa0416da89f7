// Building dataset folders from in-memory hierarchies and rendering them, for render tests.
#pragma once

#include <string>

#include "common/hierarchy.h"
#include "common/image.h"
#include "dataset/q8_cache.h"
#include "render/raycaster.h"
#include "render/volume.h"

namespace amrcast::test {

// Writes h as a float64 FLASH file and converts it (optionally with the uniform mesh, float
// too), returning the dataset folder.
std::string makeDataset(const Hierarchy& h, const std::string& name, bool uniform = false,
                        dataset::Mapping quantize = dataset::Mapping::kLinear);

struct Scene {
  render::LoadOptions load;
  render::RenderOptions render;
  render::LoadStats loadStats;
  render::RenderStats renderStats;
};
Image renderDataset(const std::string& folder, const std::string& var, const render::Camera& cam,
                    const render::TransferFunction& tf, Scene& scene);

// The same opacity for every value.
render::TransferFunction constantOpacity(double a);
// Orthographic, looking down −z through the whole box, n × n pixels.
render::Camera orthoAlongZ(const Box3& d, int n);

double maxAbsDiff(const Image& a, const Image& b);
bool allFinite(const Image& a);

}  // namespace amrcast::test
