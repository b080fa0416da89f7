// A dataset folder read as one whole while a conversion may replace it (docs/conversion.md,
// "Concurrent use"). amrcast-convert --force swaps a finished folder in with one
// renameat2(RENAME_EXCHANGE), then removes the previous folder. A reader that opened files one
// by one by path could take some from the old folder and some from the new. A FolderHandle
// instead holds the folder open, with a shared flock on it, and every file is opened below
// path() = "/proc/self/fd/N": the same directory whatever name it has now. The converter
// removes a previous folder only when it gets an exclusive flock on it (removeUnlessRead); a
// folder still being read is kept under another name until a later conversion finds it free.
#pragma once

#include <string>

namespace amrcast {

class FolderHandle {
 public:
  // Throws Error naming the folder when it cannot be opened.
  explicit FolderHandle(const std::string& folder);
  ~FolderHandle();
  FolderHandle(const FolderHandle&) = delete;
  FolderHandle& operator=(const FolderHandle&) = delete;

  // The folder as opened: files below it are this folder's, even after it was renamed.
  const std::string& path() const { return path_; }
  // The folder as the user named it.
  const std::string& folder() const { return folder_; }

 private:
  std::string folder_, path_;
  int fd_ = -1;
};

// `message` with the path() of every FolderHandle made (the latest on each descriptor) replaced
// by the folder the user named, so that errors name the user's files (cli::runTool applies it
// to every message).
std::string showUserPaths(std::string message);

// Removes folder `dir` if no FolderHandle holds it (an exclusive flock, not waited for) and
// returns true; returns false, leaving it, while one does. Throws Error when removal fails.
bool removeUnlessRead(const std::string& dir);

}  // namespace amrcast
