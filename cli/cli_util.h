// Shared command-line helpers: the one-line error convention and small option parsers.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "common/geometry.h"

namespace amrcast::cli {

// Parses the command line. Returns -1 when the tool should go on, else the exit code after
// CLI11 printed help or its error; an unknown option gets "did you mean --x?" (the closest of
// the tool's options by edit distance) instead of CLI11's bare list. `report` false keeps
// quiet (ranks other than 0).
int parse(CLI::App& app, int argc, char** argv, bool report = true);

// The option of `names` closest to `word` (Levenshtein), or "" when none is close enough.
std::string closest(const std::string& word, const std::vector<std::string>& names);

// Parses "8" (cube) or "16x8x4" into a block size; throws UsageError naming `option`.
Index3 parseTriple(const std::string& text, const std::string& option);

// Whether mpirun (or another MPI launcher) started this process, from its environment: a tool
// initializes MPI only then.
bool launchedByMpi();

// Runs fn, turning any amrcast::Error or std::exception into one line "tool: message" on
// stderr and exit code 1 (CLI11 parse errors keep CLI11's own codes).
int runTool(const char* tool, int (*fn)(int, char**), int argc, char** argv);

}  // namespace amrcast::cli
