// Libraries opened on demand (dlopen), so that a process loads a heavy dependency (OpenVDB,
// HDF5) only on the path that needs it: the OpenVDB reader (dataset/float_grids.cc) and the
// FLASH converter behind `amrcast-render PLOTFILE` (render/plotfile.cc).
#pragma once

#include <string>
#include <vector>

namespace amrcast {

// The address of `symbol` in the first of `libraries` that loads, each a path relative to the
// folder of the shared object that holds `anchor` (an address in the caller's library). On
// failure returns null with `error` naming the library tried last and why, e.g. "…/libX.so:
// cannot load the OpenVDB reader (…)" with `what` = "the OpenVDB reader".
void* pluginSymbol(const void* anchor, const std::vector<std::string>& libraries,
                   const char* symbol, const std::string& what, std::string* error);

}  // namespace amrcast
