// Libraries opened on demand; see plugin.h.
#include "common/plugin.h"

#include <dlfcn.h>

namespace amrcast {

void* pluginSymbol(const void* anchor, const std::vector<std::string>& libraries,
                   const char* symbol, const std::string& what, std::string* error) {
  Dl_info self{};
  std::string dir = ".";
  if (dladdr(anchor, &self) && self.dli_fname) {
    const std::string me = self.dli_fname;
    const std::size_t slash = me.rfind('/');
    if (slash != std::string::npos) dir = me.substr(0, slash);
  }
  // dlopen returns the loaded copy when the process already links the library.
  std::string lib;
  void* h = nullptr;
  for (const std::string& name : libraries) {
    lib = dir + "/" + name;
    if ((h = dlopen(lib.c_str(), RTLD_NOW | RTLD_GLOBAL))) break;
  }
  if (!h) {
    const char* why = dlerror();
    *error = lib + ": cannot load " + what + " (" + (why ? why : "unknown") + ")";
    return nullptr;
  }
  void* entry = dlsym(h, symbol);
  if (!entry) *error = lib + ": has no " + symbol;
  return entry;
}

}  // namespace amrcast
