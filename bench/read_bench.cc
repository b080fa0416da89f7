// Reading and validating the default bow shock (361 blocks, 8 variables) from a FLASH file.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include "flash/flash_file.h"
#include "synth/datasets.h"

namespace {

const std::string& bowShockFile() {
  static const std::string path = [] {
    std::string p = "/tmp/amrcast-bench-bowshock-" + std::to_string(getpid()) + ".h5";
    amrcast::flash::WriteOptions w;
    w.overwrite = true;
    amrcast::flash::writeFlash(p, amrcast::synth::bowShock({}), w);
    return p;
  }();
  return path;
}

void BM_ReadAndValidateBowShock(benchmark::State& state) {
  const std::string& path = bowShockFile();
  for (auto _ : state) {
    amrcast::flash::FlashData d = amrcast::flash::readFlash(path);
    if (!d.violations.empty()) state.SkipWithError("bow shock is invalid");
    benchmark::DoNotOptimize(d.hierarchy.blocks.data());
  }
  state.SetBytesProcessed(state.iterations() * 361LL * 512 * 8 * 4);
}
BENCHMARK(BM_ReadAndValidateBowShock)->Unit(benchmark::kMillisecond);

void BM_ReadStructureOnly(benchmark::State& state) {
  const std::string& path = bowShockFile();
  amrcast::flash::ReadOptions o;
  o.loadFields = false;
  for (auto _ : state) {
    amrcast::flash::FlashData d = amrcast::flash::readFlash(path, o);
    benchmark::DoNotOptimize(d.hierarchy.blocks.data());
  }
}
BENCHMARK(BM_ReadStructureOnly)->Unit(benchmark::kMillisecond);

void BM_ReadOneVariable(benchmark::State& state) {
  const std::string& path = bowShockFile();
  amrcast::flash::ReadOptions o;
  o.variables = {"dens"};
  for (auto _ : state) {
    amrcast::flash::FlashData d = amrcast::flash::readFlash(path, o);
    benchmark::DoNotOptimize(d.hierarchy.variables.data());
  }
}
BENCHMARK(BM_ReadOneVariable)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::remove(bowShockFile().c_str());
  return 0;
}
