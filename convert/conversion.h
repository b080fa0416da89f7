// amrcast-convert's work as a library call: FLASH file → dataset folder (DESIGN §1, §4):
// manifest.json, levels.vdb, <var>.q8 and optionally uniform-<var>.{q8,vdb}, written into a
// temporary folder and renamed into place when complete.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "convert/vertex_field.h"
#include "dataset/q8_cache.h"

namespace amrcast::render {
class Communicator;
}

namespace amrcast::convert {

struct ConvertOptions {
  std::string input;
  std::string output;
  std::vector<std::string> variables;         // empty: all
  std::vector<std::string> derive;            // NAME=EXPRESSION, computed from cell variables
  bool uniform = false;                       // write uniform-<var>.q8
  std::vector<std::string> uniformVariables;  // empty: all converted variables
  bool uniformVdb = false;                    // and uniform-<var>.vdb
  VertexMode vertexMode = VertexMode::kConforming;
  dataset::Mapping quantize = dataset::Mapping::kLinear;
  dataset::Codec compress = dataset::Codec::kNone;  // the .q8 files' per-brick compression
  double logFloor = 0;                              // log mapping: 0 = the smallest positive value
  std::uint64_t maxMemory = 0;                      // 0: half the machine's memory
  // > 0: stream the vertex pass through windows of this many blocks whatever the memory (for
  // tests); 0: stream only when converting in memory would pass maxMemory.
  int streamWindowBlocks = 0;
  int threads = 0;  // 0: all cores
  bool force = false;
  dataset::NonFinitePolicy nonFinite = dataset::NonFinitePolicy::kError;
  bool allowUnbalanced = false;
  bool progress = true;
  // false: no levels.vdb (nor OpenVDB loaded): for amrcast-render PLOTFILE of 8-bit data, whose
  // private dataset is read from its .q8 cache only.
  bool levelsVdb = true;
  // Write <var>.f32 beside each <var>.q8 (docs/formats.md): float renders then map it instead of
  // loading OpenVDB for levels.vdb.
  bool floatCache = true;
  std::string commandLine;
  // Under mpirun: the ranks convert the one file together (collective; rank 0 writes the
  // dataset and gets the result). The dataset equals a one-process conversion's.
  render::Communicator* comm = nullptr;
};

struct ConvertResult {
  std::string manifestPath;
  std::string manifestJson;
  // What the user should know but is no error: datasets of the file left out, said once.
  std::vector<std::string> notes;
};

// Held for a conversion's life, so that two conversions into one folder cannot interleave:
// an exclusive flock on `.<name>.lock` beside the output folder (left there: removing it would
// race with a third conversion). A second conversion exits at once with a UsageError naming
// the folder and the first one's process id.
class OutputLock {
 public:
  explicit OutputLock(const std::string& output);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  int fd_ = -1;
};

// Throws amrcast::Error subclasses naming the file, block or option; on any failure (or
// SIGINT/SIGTERM once installInterruptHandlers() ran) the output is left as it was before.
ConvertResult convertDataset(const ConvertOptions& options);

// The CRC-32 (zlib's) and size of a file, as the manifest records its input; `stop` ends it
// early (the result is then of a prefix).
std::uint32_t fileCrc32(const std::string& path, std::uint64_t* size,
                        const std::atomic<bool>* stop = nullptr);

// Rewrites a dataset's 8-bit caches (<var>.q8 and uniform-<var>.q8) and manifest with the given
// quantizers, from the float vertex values in its levels.vdb, so that the bytes equal those of a
// conversion that had used them (a series' one range: series.h). Variables whose quantizer is
// already that one are left alone. The new folder is built beside the old one (hard links for
// the files that do not change) and swapped in with one atomic rename: a killed run leaves the
// old dataset or the new one. Returns the number of variables rewritten.
int requantizeDataset(const std::string& folder,
                      const std::map<std::string, dataset::Quantizer>& quantizers);

}  // namespace amrcast::convert
