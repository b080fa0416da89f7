// Shared command-line helpers: the one-line error convention and small option parsers.
#pragma once

#include <string>

#include "common/geometry.h"

namespace amrcast::cli {

// Parses "8" (cube) or "16x8x4" into a block size; throws UsageError naming `option`.
Index3 parseTriple(const std::string& text, const std::string& option);

// Runs fn, turning any amrcast::Error or std::exception into one line "tool: message" on
// stderr and exit code 1 (CLI11 parse errors keep CLI11's own codes).
int runTool(const char* tool, int (*fn)(int, char**), int argc, char** argv);

}  // namespace amrcast::cli
