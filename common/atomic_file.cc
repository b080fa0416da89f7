// Write-then-rename; see atomic_file.h.
#include "common/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "common/error.h"

namespace amrcast {

AtomicFile::AtomicFile(std::string path, const std::string& suffix)
    : path_(std::move(path)), temp_(path_ + ".tmp-" + std::to_string(getpid()) + suffix) {}

AtomicFile::~AtomicFile() {
  if (!committed_) std::remove(temp_.c_str());
}

void AtomicFile::commit() {
  if (std::rename(temp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    std::remove(temp_.c_str());
    committed_ = true;  // nothing left to remove
    throw Error(path_ + ": cannot rename the finished file into place (" + std::strerror(err) +
                ")");
  }
  committed_ = true;
}

void writeTextFile(const std::string& path, const std::string& text) {
  AtomicFile file(path);
  std::ofstream out(file.temp());
  out << text;
  out.close();
  if (!out) throw Error(path + ": cannot write (disk full?)");
  file.commit();
}

}  // namespace amrcast
