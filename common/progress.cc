// Progress display, interruption and sizes; see progress.h.
#include "common/progress.h"

#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <csignal>
#include <cstdio>

#include "common/error.h"

namespace amrcast {
namespace {
std::atomic<int> gSignal{0};
extern "C" void onSignal(int s) {
  gSignal.store(s);
}
}  // namespace

Progress::Progress(bool enabled) : show_(enabled && isatty(STDERR_FILENO)) {}
Progress::~Progress() {
  if (open_) std::fputc('\n', stderr);
}

void Progress::begin(const std::string& stage, std::uint64_t total) {
  end();
  stage_ = stage;
  total_ = total;
  last_ = {};
  update(0);
}

void Progress::update(std::uint64_t done) {
  checkInterrupted();
  if (!show_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  const double pct =
      total_ ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 100.0;
  std::fprintf(stderr, "\r%-40s %5.1f%%", stage_.c_str(), pct);
  std::fflush(stderr);
  open_ = true;
}

void Progress::end() {
  if (open_) {
    std::fprintf(stderr, "\r%-40s done  \n", stage_.c_str());
    open_ = false;
  }
}

void installInterruptHandlers() {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  ignoreFileSizeSignal();
}

void ignoreFileSizeSignal() {
  std::signal(SIGXFSZ, SIG_IGN);
}
bool interruptRequested() {
  return gSignal.load() != 0;
}
void checkInterrupted() {
  if (const int s = gSignal.load())
    throw Error("interrupted by signal " + std::to_string(s) + "; nothing was written");
}

std::uint64_t parseSize(const std::string& text, const std::string& option) {
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(text, &pos);
  } catch (...) {
    throw UsageError(option + ": '" + text + "' is not a size like 512M, 4G or 1.5GiB");
  }
  std::string unit = text.substr(pos);
  for (char& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  double mult = 1;
  if (unit.empty() || unit == "B")
    mult = 1;
  else if (unit == "K" || unit == "KB" || unit == "KIB")
    mult = 1024.0;
  else if (unit == "M" || unit == "MB" || unit == "MIB")
    mult = 1024.0 * 1024;
  else if (unit == "G" || unit == "GB" || unit == "GIB")
    mult = 1024.0 * 1024 * 1024;
  else if (unit == "T" || unit == "TB" || unit == "TIB")
    mult = 1024.0 * 1024 * 1024 * 1024;
  else
    throw UsageError(option + ": unknown unit in '" + text + "' (use K, M, G or T)");
  if (!(v >= 0) || !std::isfinite(v * mult) || v * mult > 1.8e19) {
    throw UsageError(option + ": '" + text + "' is not a valid size");
  }
  // 0 would read as "no limit" to some and "nothing" to others.
  if (v * mult < 1) throw UsageError(option + ": '" + text + "' is less than one byte");
  return static_cast<std::uint64_t>(v * mult);
}

std::string formatBytes(double b) {
  const char* unit[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int u = 0;
  while (b >= 1024 && u < 5) {
    b /= 1024;
    ++u;
  }
  char s[64];
  std::snprintf(s, sizeof s, u ? "%.2f %s" : "%.0f %s", b, unit[u]);
  return s;
}

std::uint64_t physicalMemory() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0
             ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(size)
             : 0;
}

std::uint64_t peakRss() {
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::uint64_t>(u.ru_maxrss) * 1024;
}

}  // namespace amrcast
