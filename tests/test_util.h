// Helpers shared by the tests: scratch directories, running the built tools, and editing HDF5
// files directly (through the HDF5 C API, not amrcast's reader) to make malformed inputs.
#pragma once

#include <string>
#include <vector>

#include "common/hierarchy.h"

namespace amrcast::test {

// A fresh empty directory under the test temp dir, unique per call.
std::string scratchDir(const std::string& name);

struct CommandResult {
  int exitCode = -1;
  std::string out, err;
};
// Runs a shell command line, capturing stdout and stderr.
CommandResult run(const std::string& commandLine);

// A file's bytes, and a file made of bytes (replaced whole).
std::string readBytes(const std::string& path);
void writeBytes(const std::string& path, const std::string& bytes);

// Path of a built tool (amrcast-info, amrcast-synth, ...).
std::string tool(const std::string& name);
// Path of a file in tests/data.
std::string dataFile(const std::string& name);

// Direct HDF5 edits.
void deleteDataset(const std::string& file, const std::string& dataset);
void replaceInts(const std::string& file, const std::string& dataset,
                 const std::vector<unsigned long long>& shape, const std::vector<int>& values);
void replaceDoubles(const std::string& file, const std::string& dataset,
                    const std::vector<unsigned long long>& shape, const std::vector<double>& values,
                    bool float32);
// Variable-length strings, as h5py writes a list of Python strings.
void replaceStrings(const std::string& file, const std::string& dataset,
                    const std::vector<unsigned long long>& shape,
                    const std::vector<std::string>& values);
// A compound dataset rewritten with its fixed-length string members as variable-length ones
// (as h5py writes a structured array of Python strings); other members as they were.
void makeStringsVariableLength(const std::string& file, const std::string& dataset);
std::vector<int> readInts(const std::string& file, const std::string& dataset);
std::vector<double> readDoubles(const std::string& file, const std::string& dataset);
std::vector<unsigned long long> shapeOf(const std::string& file, const std::string& dataset);

// Two hierarchies hold the same blocks in the same order, with the same links and fields
// (bit-identical values). Returns "" or a description of the first difference.
std::string compareHierarchies(const Hierarchy& a, const Hierarchy& b);

}  // namespace amrcast::test
