// Loading the plot-file converter on demand; see plotfile.h.
#include "render/plotfile.h"

#include <dlfcn.h>
#include <sys/stat.h>

#include <filesystem>
#include <mutex>

#include "common/error.h"

namespace amrcast::render {
namespace {

using ConvertFn = bool (*)(const std::string&, const std::string&, bool, int, std::string*,
                           std::string*, std::string*);

// libamrcast_plotfile.so is built into convert/, beside this library's folder render/.
ConvertFn loadEntry() {
  static std::once_flag once;
  static ConvertFn entry = nullptr;
  static std::string error;
  std::call_once(once, [] {
    Dl_info self{};
    std::string dir = ".";
    if (dladdr(reinterpret_cast<void*>(&isPlotfile), &self) && self.dli_fname) {
      const std::string me = self.dli_fname;
      const std::size_t slash = me.rfind('/');
      if (slash != std::string::npos) dir = me.substr(0, slash);
    }
    std::string lib = dir + "/../convert/libamrcast_plotfile.so";
    void* h = dlopen(lib.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (!h) {
      lib = dir + "/libamrcast_plotfile.so";  // installed side by side
      h = dlopen(lib.c_str(), RTLD_NOW | RTLD_GLOBAL);
    }
    if (!h) {
      const char* why = dlerror();
      error = lib + ": cannot load the FLASH converter (" + (why ? why : "unknown") + ")";
      return;
    }
    entry = reinterpret_cast<ConvertFn>(dlsym(h, "amrcastConvertPlotfile"));
    if (!entry) error = lib + ": has no amrcastConvertPlotfile";
  });
  if (!entry) throw Error(error);
  return entry;
}

}  // namespace

bool isPlotfile(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

PlotfileDataset::PlotfileDataset(const std::string& plotfile, const std::string& variable,
                                 bool uniform, int threads) {
  std::string error;
  if (!loadEntry()(plotfile, variable, uniform, threads, &scratch_, &folder_, &error))
    throw Error(error);
}

PlotfileDataset::~PlotfileDataset() {
  std::error_code ignored;
  if (!scratch_.empty()) std::filesystem::remove_all(scratch_, ignored);
}

}  // namespace amrcast::render
