// The names inside a dataset folder (docs/formats.md): its files and the grids of levels.vdb.
// Every reader and writer builds them here, so that a name changes in one place.
#pragma once

#include <string>

namespace amrcast::dataset {

inline const char kManifestFile[] = "manifest.json";
inline const char kLevelsVdbFile[] = "levels.vdb";

// `folder/file`.
inline std::string inFolder(const std::string& folder, const std::string& file) {
  return folder + "/" + file;
}
// The 8-bit brick cache of a variable: dens.q8.
inline std::string q8FileName(const std::string& var) {
  return var + ".q8";
}
// The float brick cache of a variable: dens.f32.
inline std::string f32FileName(const std::string& var) {
  return var + ".f32";
}
// The uniform mesh of a variable: uniform-dens.q8 and uniform-dens.vdb.
inline std::string uniformQ8FileName(const std::string& var) {
  return "uniform-" + var + ".q8";
}
inline std::string uniformVdbFileName(const std::string& var) {
  return "uniform-" + var + ".vdb";
}
// levels.vdb: the FloatGrid of a variable at a 0-based level, named by its refine level (from 1
// at the root, as FLASH counts: level 2 is dens.L3), and the topology Int32Grid of a level
// (blocks.L3).
inline std::string levelGridName(const std::string& var, int level) {
  return var + ".L" + std::to_string(level + 1);
}
inline std::string topologyGridName(int level) {
  return "blocks.L" + std::to_string(level + 1);
}

}  // namespace amrcast::dataset
