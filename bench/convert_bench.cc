// Converting the default bow shock: all 8 variables without the uniform mesh, and with the
// uniform 513³ mesh for dens. Reports wall time and the process's peak resident memory.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "common/progress.h"
#include "convert/conversion.h"
#include "flash/flash_file.h"
#include "synth/datasets.h"

namespace {

const std::string& scratch() {
  static const std::string dir = [] {
    std::string d = "/tmp/amrcast-bench-convert-" + std::to_string(getpid());
    std::filesystem::create_directories(d);
    amrcast::flash::WriteOptions w;
    w.overwrite = true;
    amrcast::flash::writeFlash(d + "/bow", amrcast::synth::bowShock({}), w);
    return d;
  }();
  return dir;
}

void run(benchmark::State& state, bool uniform) {
  amrcast::convert::ConvertOptions o;
  o.input = scratch() + "/bow";
  o.output = scratch() + (uniform ? "/ds-uniform" : "/ds");
  o.force = true;
  o.progress = false;
  o.uniform = uniform;
  o.uniformVariables = {"dens"};
  for (auto _ : state) amrcast::convert::convertDataset(o);
  state.counters["peak_rss_MiB"] = static_cast<double>(amrcast::peakRss()) / (1024.0 * 1024.0);
}

void BM_ConvertBowShock8Vars(benchmark::State& state) {
  run(state, false);
}
BENCHMARK(BM_ConvertBowShock8Vars)->Unit(benchmark::kMillisecond)->UseRealTime();

// Runs after the adaptive case so that its peak memory includes the uniform mesh.
void BM_ConvertBowShock8VarsUniformDens(benchmark::State& state) {
  run(state, true);
}
BENCHMARK(BM_ConvertBowShock8VarsUniformDens)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove_all(scratch());
  return 0;
}
