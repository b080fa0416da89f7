// Float grids of a .vdb file for a renderer, with OpenVDB loaded on demand: the OpenVDB library
// costs ~70 ms of start-up to every process that links it, so a renderer that maps `.q8` bricks
// never loads it, and one that reads float data loads amrcast_dataset_vdb (levels_vdb.h) on the
// first open.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "common/hierarchy.h"
#include "dataset/levels_vdb.h"

namespace amrcast::dataset {

class FloatGrids {
 public:
  virtual ~FloatGrids() = default;
  // Copies the values of the box [origin, origin + size) of a FloatGrid into out (x fastest).
  virtual void floatBox(const std::string& grid, Index3 origin, Index3 size, float* out) const = 0;
};

// Reads the named grids of `path`. Throws FormatError naming the file (and the grid), or Error
// when the OpenVDB library cannot be loaded.
std::unique_ptr<FloatGrids> openFloatGrids(const std::string& path,
                                           const std::vector<std::string>& grids);

// The writers of levels_vdb.h through the same library loaded on demand, so that a conversion
// that writes no .vdb file (amrcast-render PLOTFILE of 8-bit data) never loads OpenVDB, about
// 70 ms of start-up. They throw Error with the writer's message.
void writeLevelsVdbOnDemand(const std::string& path, const Hierarchy& h,
                            const std::vector<VertexBricks>& fields);
void writeDenseVdbOnDemand(const std::string& path, const std::string& name, const float* values,
                           Index3 verts, Vec3 voxel, Vec3 origin);

// The entry point amrcast_dataset_vdb exports for openFloatGrids: on failure returns null and
// sets *error.
extern "C" FloatGrids* amrcastOpenFloatGrids(const std::string& path,
                                             const std::vector<std::string>& grids,
                                             std::string* error);

}  // namespace amrcast::dataset
