// Loading amrcast_dataset_vdb on demand; see float_grids.h.
#include "dataset/float_grids.h"

#include <dlfcn.h>

#include <mutex>

#include "common/error.h"

namespace amrcast::dataset {
namespace {

using OpenFn = FloatGrids* (*)(const std::string&, const std::vector<std::string>&, std::string*);

// The library sits beside this one (both are built into dataset/); dlopen returns the loaded
// copy when the process already links it (tests, amrcast-convert).
OpenFn loadEntry() {
  static std::once_flag once;
  static OpenFn entry = nullptr;
  static std::string error;
  std::call_once(once, [] {
    Dl_info self{};
    std::string dir = ".";
    if (dladdr(reinterpret_cast<void*>(&openFloatGrids), &self) && self.dli_fname) {
      const std::string me = self.dli_fname;
      const std::size_t slash = me.rfind('/');
      if (slash != std::string::npos) dir = me.substr(0, slash);
    }
    const std::string lib = dir + "/libamrcast_dataset_vdb.so";
    void* h = dlopen(lib.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (!h) {
      const char* why = dlerror();
      error = lib + ": cannot load the OpenVDB reader (" + (why ? why : "unknown") + ")";
      return;
    }
    entry = reinterpret_cast<OpenFn>(dlsym(h, "amrcastOpenFloatGrids"));
    if (!entry) error = lib + ": has no amrcastOpenFloatGrids";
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
