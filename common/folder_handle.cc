// Dataset folders read as one whole; see folder_handle.h.
#include "common/folder_handle.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>

#include "common/error.h"

namespace amrcast {
namespace {

std::mutex registryMutex;
std::map<std::string, std::string>& registry() {  // path() → the folder as named
  static std::map<std::string, std::string> r;
  return r;
}

}  // namespace

FolderHandle::FolderHandle(const std::string& folder) : folder_(folder) {
  // Between the open and the lock a conversion may have swapped a new folder in and removed
  // this one (it is then unlinked: no links left); the name then leads to the new one.
  for (int attempt = 0; attempt < 64 && fd_ < 0; ++attempt) {
    const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) throw Error(folder + ": cannot open the folder (" + std::strerror(errno) + ")");
    struct stat st {};
    if (::flock(fd, LOCK_SH) != 0 || ::fstat(fd, &st) != 0) {
      const int why = errno;
      ::close(fd);
      throw Error(folder + ": cannot lock the folder for reading (" + std::strerror(why) + ")");
    }
    if (st.st_nlink > 0) {
      fd_ = fd;
    } else {
      ::close(fd);
    }
  }
  if (fd_ < 0) throw Error(folder + ": the folder was replaced 64 times while opening it");
  path_ = "/proc/self/fd/" + std::to_string(fd_);
  // Without /proc (a container that does not mount it) the folder is read by its name: the
  // lock still keeps a conversion from removing it, but not from swapping another in.
  if (::access(path_.c_str(), R_OK | X_OK) != 0) path_ = folder_;
  const std::lock_guard<std::mutex> lock(registryMutex);
  registry()[path_] = folder_;
}

// The path stays in the registry: an error thrown while the handle was alive is often printed
// after it is gone. A later handle on the same descriptor number replaces it.
FolderHandle::~FolderHandle() {
  ::close(fd_);  // and with it the shared lock
}

std::string showUserPaths(std::string message) {
  const std::lock_guard<std::mutex> lock(registryMutex);
  for (const auto& [path, folder] : registry()) {
    for (std::size_t at = message.find(path); at != std::string::npos;
         at = message.find(path, at)) {
      const std::size_t end = at + path.size();
      if (end < message.size() && std::isdigit(static_cast<unsigned char>(message[end]))) {
        at = end;  // another descriptor's path: /proc/self/fd/12 is not /proc/self/fd/1
        continue;
      }
      message.replace(at, path.size(), folder);
      at += folder.size();
    }
  }
  return message;
}

bool removeUnlessRead(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return true;
    throw Error(dir + ": cannot open the folder to remove it (" + std::strerror(errno) + ")");
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return false;  // a reader holds it
  }
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  ::close(fd);
  if (ec) throw Error(dir + ": cannot remove the folder (" + ec.message() + ")");
  return true;
}

}  // namespace amrcast
