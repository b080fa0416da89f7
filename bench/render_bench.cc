// Rendering throughput: the inner loop (q8 brick, trilinear, transfer function, compositing)
// in samples per second on one core, and 512×512 renders of the default bow shock in the
// paper's three cases on one core, each with its PSNR against the reference renderer.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <random>

#include "common/image.h"
#include "convert/conversion.h"
#include "flash/flash_file.h"
#include "render/raycaster.h"
#include "render/volume.h"
#include "synth/datasets.h"

namespace {

using namespace amrcast;

// state.range(0): samples per cell edge along the ray (the step is 1/range of a cell);
// state.range(1): 1 for the AVX2 kernel (where the CPU has it), 0 for the portable one;
// state.range(2): 1 for pre-integration, 0 for point integration.
void BM_InnerLoopQ8(benchmark::State& state) {
  render::Volume v;
  v.domain = {{0, 0, 0}, {1, 1, 1}};
  v.finestCell = 1.0 / 8;
  v.quantizer = dataset::Quantizer::make(dataset::Mapping::kLinear, 0, 1, 0);
  render::VolumeBlock b;
  b.box = v.domain;
  b.cell = {1.0 / 8, 1.0 / 8, 1.0 / 8};
  b.verts = {9, 9, 9};
  b.sampled = b.loaded = true;
  b.upperClosed[0] = b.upperClosed[1] = b.upperClosed[2] = true;
  std::vector<std::uint8_t> brick(729);
  std::mt19937 rng(1);
  for (auto& x : brick) x = static_cast<std::uint8_t>(rng() % 256);
  b.q8 = brick.data();
  v.blocks.push_back(b);
  v.roots = {0};
  render::Camera cam;
  cam.ortho = true;
  cam.orthoWidth = 1;
  cam.eye = {0.5, 0.5, 3};
  cam.lookAt = {0.5, 0.5, 0};
  cam.width = cam.height = 256;
  const render::TransferFunction tf = render::TransferFunction::preset("density", 0, 1);
  render::RenderOptions o;
  o.sampling = render::Sampling::kUniform;
  o.stepFactor = 1.0 / static_cast<double>(state.range(0));
  o.threads = 1;
  o.simd = state.range(1) != 0;
  o.integration =
      state.range(2) != 0 ? render::Integration::kPreintegrated : render::Integration::kPoint;
  std::uint64_t samples = 0;
  for (auto _ : state) {
    render::RenderStats s;
    Image img = render::renderVolume(v, cam, tf, o, &s);
    benchmark::DoNotOptimize(img.rgba.data());
    samples += s.samples;
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_InnerLoopQ8)
    ->ArgsProduct({{4, 32}, {1, 0}, {0, 1}})
    ->ArgNames({"per_cell", "simd", "preintegrated"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

bool gDatasetMade = false;

const std::string& bowShockDataset() {
  static const std::string ds = [] {
    gDatasetMade = true;
    const std::string dir = "/tmp/amrcast-bench-render-" + std::to_string(getpid());
    std::filesystem::create_directories(dir);
    flash::WriteOptions w;
    w.overwrite = true;
    flash::writeFlash(dir + "/bow", synth::bowShock({}), w);
    convert::ConvertOptions o;
    o.input = dir + "/bow";
    o.output = dir + "/ds";
    o.progress = false;
    o.force = true;
    o.variables = {"dens"};
    o.uniform = true;
    o.uniformVdb = true;
    convert::convertDataset(o);
    return dir + "/ds";
  }();
  return ds;
}

render::Camera camera() {
  return render::Camera::frame({{-1, -1, -1}, {1, 1, 1}}, 512, 512);
}

const render::TransferFunction& tf() {
  static const render::TransferFunction t = [] {
    // The vertex range of dens (see the manifest) spread over the density preset.
    return render::TransferFunction::preset("density", 0.225, 4.367);
  }();
  return t;
}

const Image& reference() {
  static const Image ref = [] {
    render::LoadOptions lo;
    lo.data = render::DataKind::kFloat;
    render::Volume v = render::loadVolume(bowShockDataset(), "dens", lo, tf(), camera(), nullptr);
    render::RenderOptions o;
    o.sampling = render::Sampling::kUniform;
    o.stepFactor = 0.25;
    return render::renderVolume(v, camera(), tf(), o);
  }();
  return ref;
}

void paperCase(benchmark::State& state, render::Form form, render::Sampling sampling) {
  render::LoadOptions lo;
  lo.form = form;
  render::Volume v = render::loadVolume(bowShockDataset(), "dens", lo, tf(), camera(), nullptr);
  render::RenderOptions o;
  o.sampling = sampling;
  o.threads = 1;
  o.earlyTermination = 0.99;
  Image img;
  std::uint64_t samples = 0;
  for (auto _ : state) {
    render::RenderStats s;
    img = render::renderVolume(v, camera(), tf(), o, &s);
    samples += s.samples;
  }
  const ImageMetrics m = compareImages(reference(), img);
  state.counters["psnr_dB"] = m.psnr;
  state.counters["ssim"] = m.ssim;
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
}

void BM_UniformSamplingUniformForm(benchmark::State& s) {
  paperCase(s, render::Form::kUniform, render::Sampling::kUniform);
}
void BM_UniformSamplingAdaptiveForm(benchmark::State& s) {
  paperCase(s, render::Form::kAdaptive, render::Sampling::kUniform);
}
void BM_AdaptiveSamplingAdaptiveForm(benchmark::State& s) {
  paperCase(s, render::Form::kAdaptive, render::Sampling::kAdaptive);
}
BENCHMARK(BM_UniformSamplingUniformForm)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
BENCHMARK(BM_UniformSamplingAdaptiveForm)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
BENCHMARK(BM_AdaptiveSamplingAdaptiveForm)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);

// The renderer's cost against its samples (issue: "the cost follows the samples"): the adaptive
// form with adaptive sampling, 512×512, on the default view (0), the oblique one (1) and a close
// up (2, for telling the cost per ray from the cost per segment), at step
// factor range(1)/4, on range(2) threads. Counters: the rays cast, the samples and the segments
// (chords that gave colour), for fitting a cost per ray, segment and sample
// (bench/fit_render_cost.py).
render::Camera view(int which) {
  if (which == 0) return camera();
  render::Camera c;
  if (which == 1) {
    c.eye = {3.2, -2.6, 1.9}, c.lookAt = {-0.2, 0, 0}, c.up = {0, 0, 1}, c.fovDeg = 35;
  } else {  // close up: many rays, few blocks each
    c.eye = {0.9, 0.6, 1.5}, c.lookAt = {-0.4, 0, 0}, c.up = {0, 1, 0}, c.fovDeg = 50;
  }
  c.width = c.height = 512;
  return c;
}

void BM_CostFollowsSamples(benchmark::State& state) {
  const render::Camera cam = view(static_cast<int>(state.range(0)));
  render::Volume v = render::loadVolume(bowShockDataset(), "dens", {}, tf(), cam, nullptr);
  render::RenderOptions o;
  o.stepFactor = static_cast<double>(state.range(1)) / 4;
  o.threads = static_cast<int>(state.range(2));
  o.earlyTermination = 0.99;
  render::RenderStats s;
  Image img;
  for (auto _ : state) img = render::renderVolume(v, cam, tf(), o, &s);
  state.counters["rays"] = static_cast<double>(s.rays);
  state.counters["samples"] = static_cast<double>(s.samples);
  state.counters["segments"] = static_cast<double>(s.segments);
}
BENCHMARK(BM_CostFollowsSamples)
    ->ArgsProduct({{0, 1, 2}, {2, 4, 8, 16}, {1, 2}})
    ->ArgNames({"view", "step_x4", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(0.5);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (gDatasetMade)
    std::filesystem::remove_all(std::filesystem::path(bowShockDataset()).parent_path());
  return 0;
}
