// FLASH/PARAMESH HDF5 files (DESIGN §3): reading the metadata and block table, reading chosen
// variables for chosen blocks by hyperslab, and writing the same layout.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/hierarchy.h"
#include "flash/block_table.h"

namespace amrcast::flash {

enum class Precision { kFloat32, kFloat64 };
const char* toString(Precision p);

struct FlashInfo {
  std::string path;
  int formatVersion = 0;  // 7: FLASH 2; 8, 9: FLASH 3/4 and Flash-X
  std::string flashVersion, setupCall, creationTime;
  int dims = 3;
  Index3 blockCells{8, 8, 8};
  std::int64_t blockCount = 0;
  std::int64_t nstep = 0;
  double time = 0, dt = 0;
  Precision precision = Precision::kFloat32;          // of the variables
  Precision geometryPrecision = Precision::kFloat32;  // of the bounding boxes
  bool hasRuntimeParameters = false;
  GridUnit gridUnit = GridUnit::kParamesh;  // which grid unit wrote the file (block_table.h)
  Index3 processorGrid{0, 0, 0};            // Uniform Grid: iprocs, jprocs, kprocs if given
  // The "geometry" runtime parameter (cartesian, cylindrical, spherical, polar), lower case;
  // "cartesian" when the file does not say.
  std::string geometry() const;
  // How the grid is stretched, naming the parameter ("x_stretch = geometric"), or "" for a
  // uniform one: a runtime parameter whose name holds "stretch" and whose value is not
  // uniform, none, false or 0 (nor 1, for a real stretch factor).
  std::string stretching() const;
  std::vector<std::string> variables;  // trimmed names, in file order
  // Datasets beside the cell data that amrcast does not convert: face-centred variables
  // (fcx1, fcy1, fcz1 …, often float64), and particle datasets with their shape.
  std::vector<std::string> faceVariables;
  std::vector<std::string> particles;            // "tracer particles (1000 x 12)"
  std::map<std::string, std::int64_t> integers;  // integer scalars and runtime parameters
  std::map<std::string, double> reals;           // real scalars and runtime parameters
  std::map<std::string, std::string> strings;    // string scalars and runtime parameters
  // "checkpoint" (float64 variables) or "plot" (float32), as FLASH writes them.
  std::string fileType() const { return precision == Precision::kFloat64 ? "checkpoint" : "plot"; }
};

// An open FLASH file. Construction reads and checks every dataset's presence, shape and dtype
// and the block table; variables are read on demand. Throws FormatError.
class FlashFile {
 public:
  explicit FlashFile(const std::string& path);
  ~FlashFile();
  FlashFile(const FlashFile&) = delete;
  FlashFile& operator=(const FlashFile&) = delete;

  const FlashInfo& info() const { return info_; }
  const BlockTable& blockTable() const { return table_; }
  bool hasVariable(const std::string& name) const;

  // Values of one variable for the given blocks (0-based, any order; empty: every block),
  // converted to float, `blocks.size() × cells` long, x fastest inside each block.
  FloatBuffer readVariable(const std::string& name, const std::vector<int>& blocks = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  FlashInfo info_;
  BlockTable table_;
};

// The finite range of a variable over the leaves' cells; min > max when there is none.
struct VariableRange {
  std::string name;
  double min = 0, max = 0;
};

// A whole file read into a linked hierarchy, with everything found wrong with it.
struct FlashData {
  FlashInfo info;
  Hierarchy hierarchy;
  std::vector<Violation> violations;  // geometry, gid, structure and non-finite values
  std::vector<VariableRange> ranges;  // of the variables loaded or scanned
  bool usable = false;
};

struct ReadOptions {
  std::vector<std::string> variables;  // empty: all
  bool loadFields = true;
  // With loadFields false: stream the variables through in chunks of about scanChunkBytes
  // instead, for their ranges and non-finite values. The answers are those of loading them;
  // memory stays bounded by the chunk whatever the file's size.
  bool scanFields = false;
  std::size_t scanChunkBytes = std::size_t{16} << 20;
  ValidateOptions validate;
};
FlashData readFlash(const std::string& path, const ReadOptions& options = {});

struct WriteOptions {
  Precision precision = Precision::kFloat32;  // of variables and geometry: float32 = plot file
  int formatVersion = 9;                      // 9 (FLASH 4), 8, or 7 (FLASH 2 layout)
  double time = 0, dt = 0;
  std::int64_t nstep = 0;
  std::string setupCall = "amrcast-synth";
  bool overwrite = false;  // replace an existing file
  // kUniformGrid writes FLASH's Uniform Grid layout (block_table.h): one level only.
  GridUnit grid = GridUnit::kParamesh;
  // String runtime parameters (name, value); "geometry" is "cartesian" unless given here.
  std::vector<std::pair<std::string, std::string>> stringParameters;
};
// Writes the FLASH layout of DESIGN §3 atomically (temporary name, then rename).
// Node types: 1 leaf, 2 parent of a leaf, 3 other ancestor. Requires a linked hierarchy.
void writeFlash(const std::string& path, const Hierarchy& h, const WriteOptions& options = {});

}  // namespace amrcast::flash
