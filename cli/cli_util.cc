// Shared command-line helpers; see cli_util.h.
#include "cli/cli_util.h"

#include <cstdio>
#include <fstream>
#include <new>
#include <sstream>

#include "common/error.h"
#include "common/progress.h"

namespace amrcast::cli {

Index3 parseTriple(const std::string& text, const std::string& option) {
  Index3 out;
  std::istringstream in(text);
  std::string part;
  int n = 0;
  while (std::getline(in, part, 'x')) {
    if (n >= 3 || part.empty() || part.find_first_not_of("0123456789") != std::string::npos) {
      throw UsageError(option + ": '" + text + "' is not N, NXxNY or NXxNYxNZ");
    }
    out[n++] = std::stoll(part);
  }
  if (n == 1) {
    out.j = out.k = out.i;
  } else if (n == 2) {
    out.k = 1;
  } else if (n != 3) {
    throw UsageError(option + ": '" + text + "' is not N or NXxNYxNZ");
  }
  return out;
}

int runTool(const char* tool, int (*fn)(int, char**), int argc, char** argv) {
  ignoreFileSizeSignal();
  try {
    return fn(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: out of memory\n", tool);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
  }
  return 1;
}

}  // namespace amrcast::cli
