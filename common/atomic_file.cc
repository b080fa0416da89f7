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

AtomicFile& AtomicFileSet::add(const std::string& path, const std::string& suffix) {
  files_.push_back(std::make_unique<AtomicFile>(path, suffix));
  return *files_.back();
}

void AtomicFileSet::commitAll() {
  for (std::size_t i = 0; i < files_.size(); ++i) {
    try {
      files_[i]->commit();
    } catch (const Error&) {
      for (std::size_t j = 0; j < i; ++j) std::remove(files_[j]->path().c_str());
      files_.clear();
      throw;
    }
  }
  files_.clear();
}

void writeTextFile(const std::string& path, const std::string& text) {
  AtomicFile file(path);
  writeTextFile(file, text);
  file.commit();
}

void writeTextFile(AtomicFile& file, const std::string& text) {
  std::ofstream out(file.temp());
  if (!out) throw Error(file.path() + ": cannot create (" + std::strerror(errno) + ")");
  out << text;
  out.close();
  if (!out) throw Error(file.path() + ": cannot write (disk full?)");
}

}  // namespace amrcast
