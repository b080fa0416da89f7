// Loading the plot-file converter on demand; see plotfile.h.
#include "render/plotfile.h"

#include <sys/stat.h>

#include <filesystem>
#include <mutex>

#include "common/error.h"
#include "common/plugin.h"

namespace amrcast::render {
namespace {

using ConvertFn = bool (*)(const std::string&, const std::string&, bool, bool, int, std::string*,
                           std::string*, std::string*);

// libamrcast_plotfile.so is built into convert/, beside this library's folder render/ (or, when
// installed, beside this library).
ConvertFn loadEntry() {
  static std::once_flag once;
  static ConvertFn entry = nullptr;
  static std::string error;
  std::call_once(once, [] {
    entry = reinterpret_cast<ConvertFn>(
        pluginSymbol(reinterpret_cast<const void*>(&isPlotfile),
                     {"../convert/libamrcast_plotfile.so", "libamrcast_plotfile.so"},
                     "amrcastConvertPlotfile", "the FLASH converter", &error));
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
                                 bool uniform, bool floatData, int threads) {
  std::string error;
  if (!loadEntry()(plotfile, variable, uniform, floatData, threads, &scratch_, &folder_, &error))
    throw Error(error);
}

PlotfileDataset::~PlotfileDataset() {
  std::error_code ignored;
  if (!scratch_.empty()) std::filesystem::remove_all(scratch_, ignored);
}

}  // namespace amrcast::render
