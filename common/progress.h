// Progress on long work: a one-line display on a terminal (stderr), silent otherwise, and the
// cooperative interruption point that SIGINT/SIGTERM handlers set.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace amrcast {

class Progress {
 public:
  // Shows progress only when `enabled` and stderr is a terminal.
  explicit Progress(bool enabled);
  ~Progress();
  void begin(const std::string& stage, std::uint64_t total);
  void update(std::uint64_t done);  // throws Error("interrupted") once interruption is requested
  void end();

 private:
  bool show_;
  std::string stage_;
  std::uint64_t total_ = 0;
  std::chrono::steady_clock::time_point last_;
  bool open_ = false;
};

// Installs SIGINT/SIGTERM handlers that only request interruption; work checks it at safe
// points (Progress::update, checkInterrupted) and unwinds, so temporary outputs are removed.
void installInterruptHandlers();
// Past a file-size limit, writes then fail with EFBIG (and are cleaned up) instead of SIGXFSZ
// killing the process with a half-written file. Every tool calls it (runTool does).
void ignoreFileSizeSignal();
bool interruptRequested();
void checkInterrupted();  // throws Error("interrupted by signal N")

// "512M", "4G", "1.5GiB", "1000000" (bytes) → bytes; throws UsageError naming `option`.
std::uint64_t parseSize(const std::string& text, const std::string& option);
std::string formatBytes(double bytes);
// Physical memory of this machine in bytes (0 if unknown).
std::uint64_t physicalMemory();
// Peak resident set size of this process so far, bytes.
std::uint64_t peakRss();

}  // namespace amrcast
