// Loading amrcast_dataset_vdb on demand; see float_grids.h.
#include "dataset/float_grids.h"

#include <mutex>

#include "common/error.h"
#include "common/plugin.h"

namespace amrcast::dataset {
namespace {

using OpenFn = FloatGrids* (*)(const std::string&, const std::vector<std::string>&, std::string*);
using WriteLevelsFn = bool (*)(const std::string&, const Hierarchy&,
                               const std::vector<VertexBricks>&, std::string*);
using WriteDenseFn = bool (*)(const std::string&, const std::string&, const float*, Index3, Vec3,
                              Vec3, std::string*);

// The library sits beside this one (both are built into dataset/); each symbol looked up once.
template <typename Fn>
Fn loadEntry(const char* symbol, const char* what) {  // one entry per function type
  static std::once_flag once;
  static Fn entry = nullptr;
  static std::string error;
  std::call_once(once, [&] {
    entry = reinterpret_cast<Fn>(pluginSymbol(reinterpret_cast<const void*>(&openFloatGrids),
                                              {"libamrcast_dataset_vdb.so"}, symbol, what, &error));
  });
  if (!entry) throw Error(error);
  return entry;
}

}  // namespace

std::unique_ptr<FloatGrids> openFloatGrids(const std::string& path,
                                           const std::vector<std::string>& grids) {
  std::string error;
  std::unique_ptr<FloatGrids> g(
      loadEntry<OpenFn>("amrcastOpenFloatGrids", "the OpenVDB reader")(path, grids, &error));
  if (!g) throw FormatError(error);
  return g;
}

void writeLevelsVdbOnDemand(const std::string& path, const Hierarchy& h,
                            const std::vector<VertexBricks>& fields) {
  std::string error;
  if (!loadEntry<WriteLevelsFn>("amrcastWriteLevelsVdb", "the OpenVDB writer")(path, h, fields,
                                                                               &error))
    throw Error(error);
}

void writeDenseVdbOnDemand(const std::string& path, const std::string& name, const float* values,
                           Index3 verts, Vec3 voxel, Vec3 origin) {
  std::string error;
  if (!loadEntry<WriteDenseFn>("amrcastWriteDenseVdb", "the OpenVDB writer")(
          path, name, values, verts, voxel, origin, &error))
    throw Error(error);
}

}  // namespace amrcast::dataset
