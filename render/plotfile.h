// Rendering straight from a FLASH plot file: the variable the render needs is converted into a
// temporary dataset folder, exactly as amrcast-convert would, and removed when this object goes.
// The converter (and with it HDF5) is a library loaded on demand, so renders of dataset folders
// never load it.
#pragma once

#include <string>

namespace amrcast::render {

// Whether `path` names a regular file (a FLASH file) rather than a dataset folder.
bool isPlotfile(const std::string& path);

class PlotfileDataset {
 public:
  // Converts `variable` of `plotfile` (with the uniform mesh if asked for; levels.vdb, and the
  // uniform .vdb, only for float data, so that an 8-bit render never loads OpenVDB). Throws the
  // converter's error, naming the file.
  PlotfileDataset(const std::string& plotfile, const std::string& variable, bool uniform,
                  bool floatData, int threads);
  ~PlotfileDataset();
  PlotfileDataset(const PlotfileDataset&) = delete;
  PlotfileDataset& operator=(const PlotfileDataset&) = delete;
  const std::string& folder() const { return folder_; }

 private:
  std::string scratch_, folder_;
};

}  // namespace amrcast::render
