// The helpers of bytes.h that touch files.
#include "dataset/bytes.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>

#include "common/error.h"

namespace amrcast::dataset::bytes {

const std::uint8_t* mapReadOnly(const std::string& path, std::uint64_t minSize, const char* kind,
                                std::uint64_t* size) {
  auto fail = [&](const std::string& what) -> void { throw FormatError(path + ": " + what); };
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) fail(std::string("cannot open (") + std::strerror(errno) + ")");
  struct stat st {};
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    fail("not a regular file");
  }
  *size = static_cast<std::uint64_t>(st.st_size);
  if (*size < minSize) {
    ::close(fd);
    fail(std::string("too small to be an amrcast ") + kind + " (" + std::to_string(*size) +
         " bytes)");
  }
  void* m = mmap(nullptr, *size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (m == MAP_FAILED) fail(std::string("cannot map (") + std::strerror(errno) + ")");
  return static_cast<const std::uint8_t*>(m);
}

void trailerFor(const std::vector<std::uint8_t>& head, uLong dataCrc, std::uint64_t dataBytes,
                std::uint8_t out[8]) {
  uLong c = crcOn(crc32(0L, Z_NULL, 0), head.data(), head.size());
  c = crc32_combine(c, dataCrc, static_cast<z_off_t>(dataBytes));
  const std::uint32_t c32 = static_cast<std::uint32_t>(c);
  std::memset(out, 0, 8);
  std::memcpy(out, &c32, 4);
}

void finishFile(std::FILE*& f, bool ok, const std::vector<std::uint8_t>& head,
                const std::uint8_t trailer[8], const std::string& path) {
  ok = ok && std::fwrite(trailer, 1, 8, f) == 8;
  ok = ok && std::fseek(f, 0, SEEK_SET) == 0 &&
       std::fwrite(head.data(), 1, head.size(), f) == head.size();
  ok = (std::fflush(f) == 0) && ok;
  ok = (std::fclose(f) == 0) && ok;
  f = nullptr;
  if (!ok) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
}

}  // namespace amrcast::dataset::bytes
