// series.json, the description of a series folder (docs/formats.md): the steps of a simulation
// in time order, each a dataset folder beside it, and per variable the range over the whole
// series. Written by amrcast-convert FILE... -o SERIES, read by amrcast-render SERIES.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry.h"

namespace amrcast::dataset {

constexpr const char* kSeriesFile = "series.json";
constexpr int kSeriesVersion = 1;

struct SeriesStep {
  std::string dataset;  // the dataset folder's name inside the series folder
  std::string input;    // the FLASH file it came from (absolute path)
  std::uint64_t inputBytes = 0;
  std::uint32_t inputCrc32 = 0;
  double time = 0;
  std::int64_t nstep = 0;
};

struct SeriesVariable {
  std::string name;
  double cellMin = 0, cellMax = 0;      // over every step's leaves
  double vertexMin = 0, vertexMax = 0;  // over every step's vertices: the one quantizer's range
  std::string mapping = "linear";       // linear | log
  double floor = 0;                     // log: the smallest positive vertex value of the series
};

struct Series {
  std::string folder;  // where it was read from (not stored)
  int dims = 3;
  Index3 blockSize;
  double finestCell = 0;  // the smallest cell edge of every step: one reference length
  // True when every step's .q8 files use the series' quantizer (so the same byte is the same
  // value in every frame); false while a conversion is under way, or with --range-per-file.
  bool oneQuantization = false;
  bool rangePerFile = false;
  std::vector<SeriesStep> steps;  // in time order
  std::vector<SeriesVariable> variables;

  std::string stepFolder(std::size_t i) const;
  const SeriesVariable* variable(const std::string& name) const;
};

bool isSeriesFolder(const std::string& folder);
// Writes folder/series.json atomically.
void writeSeries(const std::string& folder, const Series& s);
// Throws FormatError naming the file and the field.
Series readSeries(const std::string& folder);

}  // namespace amrcast::dataset
