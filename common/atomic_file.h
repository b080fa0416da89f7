// Write-then-rename, the one way amrcast writes an output file (DESIGN §8): a writer fills
// temp(), then commit() renames it over the final path; an AtomicFile destroyed without a
// commit removes its temporary, so that a failed run leaves no half-written file.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace amrcast {

class AtomicFile {
 public:
  // The temporary is `path.tmp-<pid><suffix>` beside path (a suffix such as ".exr" for
  // writers that choose the format by extension).
  explicit AtomicFile(std::string path, const std::string& suffix = "");
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& path() const { return path_; }
  const std::string& temp() const { return temp_; }
  // Renames the temporary into place; throws Error naming the path when it cannot.
  void commit();

 private:
  std::string path_, temp_;
  bool committed_ = false;
};

// Outputs that appear together or not at all (an image's EXR, PNG and timings): each is written
// to its temporary, then commitAll() renames every one; when a rename fails, those already in
// place are removed. Destroyed without commitAll(), it removes every temporary.
class AtomicFileSet {
 public:
  AtomicFile& add(const std::string& path, const std::string& suffix = "");
  void commitAll();
  bool empty() const { return files_.empty(); }

 private:
  std::vector<std::unique_ptr<AtomicFile>> files_;
};

// Writes text to path atomically; throws Error naming the path (and leaves nothing) when it
// cannot.
void writeTextFile(const std::string& path, const std::string& text);
// The same into an uncommitted AtomicFile.
void writeTextFile(AtomicFile& out, const std::string& text);

}  // namespace amrcast
