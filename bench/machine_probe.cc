// Measures what the scaling model needs of this machine and writes it as a machine file
// (report/scaling_model.h): message latency and bandwidth through amrcast's own communicator
// (ping-pong between ranks 0 and 1 under mpiexec -np 2), the cost of compositing one RGBA pixel
// with 'over', and the core count. Usage: mpiexec -np 2 bench/machine_probe OUT.json
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "render/comm/mpi_communicator.h"
#include "render/compositing/compositing.h"

namespace {

using namespace amrcast;
using Clock = std::chrono::steady_clock;

// The fastest of `repeats` timings of `rounds` ping-pongs of n bytes, per one-way message.
double pingPong(render::Communicator& c, std::size_t n, int rounds, int repeats) {
  double best = 1e300;
  for (int k = 0; k < repeats; ++k) {
    const auto t0 = Clock::now();
    for (int i = 0; i < rounds; ++i) {
      render::Bytes b(n, 1);
      if (c.rank() == 0) {
        c.send(1, 1, std::move(b));
        c.recv(1, 2, &b);
      } else {
        c.recv(0, 1, &b);
        c.send(0, 2, std::move(b));
      }
    }
    c.flush();
    best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count() / (2 * rounds));
  }
  return best;
}

double blendCost() {
  const int W = 1024, H = 1024;
  render::PartialImage dst(W, H, {0, 0, W, H});
  std::vector<float> piece(static_cast<std::size_t>(W) * H * 4, 0.25f);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) dst.at(x, y)[3] = 0.5f;
  }
  const render::Rect all{0, 0, W, H};
  double best = 1e300;
  for (int k = 0; k < 5; ++k) {
    const auto t0 = Clock::now();
    render::compositing::overPiece(dst, all, piece.data(), k % 2 == 0);
    best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return best / (static_cast<double>(W) * H);
}

}  // namespace

int main(int argc, char** argv) {
  render::MpiSession mpi(&argc, &argv);
  render::Communicator& c = mpi.world();
  if (argc != 2 || c.size() != 2) {
    if (c.rank() == 0) std::fprintf(stderr, "usage: mpiexec -np 2 machine_probe OUT.json\n");
    return 1;
  }
  const double latency = pingPong(c, 8, 2000, 5);
  const std::size_t big = 8 << 20;
  const double bandwidth = static_cast<double>(big) / pingPong(c, big, 10, 3);
  if (c.rank() == 0) {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    nlohmann::json j = {{"name", "this machine (" + std::to_string(cores) + " cores)"},
                        {"cpu_scale", 1.0},
                        {"latency_s", latency},
                        {"bandwidth_Bps", bandwidth},
                        {"blend_s_per_pixel", blendCost()},
                        {"cores", cores},
                        {"measured_by", "bench/machine_probe under mpiexec -np 2"}};
    std::ofstream out(argv[1]);
    out << j.dump(1) << "\n";
    std::printf("%s\n", j.dump().c_str());
    if (!out) return 1;
  }
  return 0;
}
