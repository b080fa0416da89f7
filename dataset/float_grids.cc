// Loading amrcast_dataset_vdb on demand; see float_grids.h.
#include "dataset/float_grids.h"

#include <mutex>

#include "common/error.h"
#include "common/plugin.h"

namespace amrcast::dataset {
namespace {

using OpenFn = FloatGrids* (*)(const std::string&, const std::vector<std::string>&, std::string*);

// The library sits beside this one (both are built into dataset/).
OpenFn loadEntry() {
  static std::once_flag once;
  static OpenFn entry = nullptr;
  static std::string error;
  std::call_once(once, [] {
    entry = reinterpret_cast<OpenFn>(
        pluginSymbol(reinterpret_cast<const void*>(&openFloatGrids), {"libamrcast_dataset_vdb.so"},
                     "amrcastOpenFloatGrids", "the OpenVDB reader", &error));
  });
  if (!entry) throw Error(error);
  return entry;
}

}  // namespace

std::unique_ptr<FloatGrids> openFloatGrids(const std::string& path,
                                           const std::vector<std::string>& grids) {
  std::string error;
  std::unique_ptr<FloatGrids> g(loadEntry()(path, grids, &error));
  if (!g) throw FormatError(error);
  return g;
}

}  // namespace amrcast::dataset
