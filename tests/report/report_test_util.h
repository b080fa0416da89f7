// timings.json text as amrcast-render writes it, for report tests: a run of one view with the
// given per-rank times, and optional visible blocks with their per-block costs on rank 0.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace amrcast::report::test {

struct FakeRun {
  std::string form = "adaptive", sampling = "adaptive", distribution = "round-robin";
  std::string subdomains = "balanced";
  std::string compositor = "binary-swap", output = "img.exr", vertexMode = "conforming";
  double stepFactor = 1, segmentBuffer = 1400;
  std::vector<double> render{1.0}, composite{0.1}, wait{0.0};
  std::uint64_t segments = 0;
  int width = 10, height = 10;
  // Visible blocks: {seconds, segments} per block on rank 0 (one rank only).
  std::vector<std::pair<double, std::uint64_t>> blocks;
  double setup = 0;  // rank 0's tables and tiles (setup_s)
};

nlohmann::json fakeTimings(const FakeRun& f);

}  // namespace amrcast::report::test
