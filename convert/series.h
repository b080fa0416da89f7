// amrcast-convert FILE... -o SERIES: many plot files of one simulation into one series folder
// (dataset/series.h), one dataset per file, in time order, every frame quantized over the range
// of the whole series so that the same byte means the same value in every frame.
#pragma once

#include <string>
#include <vector>

#include "convert/conversion.h"
#include "dataset/series.h"
#include "render/comm/communicator.h"

namespace amrcast::convert {

struct SeriesOptions {
  ConvertOptions convert;  // for every file; input, output, threads and progress set per file
  std::vector<std::string> inputs;
  std::string output;
  bool rangePerFile = false;  // keep each file's own quantization
  int jobs = 0;               // files converted at once; 0: the cores
  bool progress = true;
  // Under mpirun: the files are dealt to the ranks (file k to rank k mod P), each converting
  // its own; rank 0 writes series.json. Null: one process.
  render::Communicator* comm = nullptr;
};

struct SeriesResult {
  dataset::Series series;
  int converted = 0, reused = 0;  // files converted now, and files already in the series
  int requantized = 0;            // datasets rewritten to the series' quantizer
  double convertSeconds = 0, requantizeSeconds = 0, seconds = 0;
  std::vector<std::string> failures;  // one line per file that failed ("FILE: why")
  std::vector<std::string> notes;
};

// Converts the files not yet in the series (a file already there, with the same size and
// checksum, is reused), then rewrites the datasets whose quantizer differs from the series' one
// (only those: when new files do not widen the range, old frames are left alone), then writes
// series.json. series.json is rewritten after each file, so a killed run leaves a valid series
// of the files finished so far (under mpirun only at the end). Files that fail are reported in
// `failures` (each rank its own); the others are kept. Under mpirun every rank must call it.
SeriesResult convertSeries(const SeriesOptions& options);

}  // namespace amrcast::convert
