// A FLASH plot file converted for one render (`amrcast-render PLOTFILE`): the variable the render
// needs, converted exactly as amrcast-convert converts it, into a private temporary folder. Built
// as its own shared library, loaded on demand by render/plotfile.cc, so that HDF5 and the FLASH
// reader are loaded only by renders that read a FLASH file.
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "convert/conversion.h"

namespace fs = std::filesystem;

// The entry point render/plotfile.cc looks up. On success returns true with the dataset folder
// in *folder (inside a new temporary directory *scratch, which the caller removes); on failure
// returns false with the message in *error and leaves nothing behind.
extern "C" __attribute__((visibility("default"))) bool amrcastConvertPlotfile(
    const std::string& plotfile, const std::string& variable, bool uniform, bool floatData,
    int threads, std::string* scratch, std::string* folder, std::string* error) {
  const char* base = getenv("TMPDIR");
  std::string tmpl = std::string(base && *base ? base : "/tmp") + "/amrcast-render-XXXXXX";
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  if (!mkdtemp(name.data())) {
    *error = tmpl + ": cannot create a temporary folder for converting " + plotfile;
    return false;
  }
  *scratch = name.data();
  try {
    amrcast::convert::ConvertOptions o;
    o.input = plotfile;
    o.output = *scratch + "/dataset";
    o.variables = {variable};
    o.uniform = uniform;
    o.uniformVdb = uniform && floatData;
    // 8-bit renders read the .q8 cache only, adaptive float ones the .f32 cache: OpenVDB is
    // loaded only for the uniform form's float mesh (uniform-<var>.vdb).
    o.levelsVdb = false;
    o.floatCache = floatData;
    o.threads = threads;
    o.progress = false;
    o.commandLine = "amrcast-render " + plotfile + " (converted for this render)";
    amrcast::convert::convertDataset(o);
    *folder = o.output;
    return true;
  } catch (const std::exception& e) {
    *error = e.what();
    // The converter names its own option; the user gave amrcast-render's --var.
    if (error->rfind("--vars: ", 0) == 0) error->replace(0, 8, "--var: ");
  }
  std::error_code ignored;
  fs::remove_all(*scratch, ignored);
  scratch->clear();
  return false;
}
