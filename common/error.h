// The one exception family amrcast throws: what failed and where (file, dataset, block, option).
#pragma once

#include <stdexcept>
#include <string>

namespace amrcast {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file that cannot be read as what it claims to be (not HDF5, missing dataset, wrong shape).
class FormatError : public Error {
 public:
  using Error::Error;
};

// A file that reads, but whose AMR hierarchy breaks a rule of DESIGN §2.
class ValidationError : public Error {
 public:
  using Error::Error;
};

// A command-line option or a combination of options that cannot be honoured.
class UsageError : public Error {
 public:
  using Error::Error;
};

// The data is valid but outside what the tool supports (1D/2D for a volume tool, ...).
class UnsupportedError : public Error {
 public:
  using Error::Error;
};

}  // namespace amrcast
