// amrcast-report: reports from what the tools wrote — manifests (storage), EXR images (compare),
// timings.json files (scaling, wait, tradeoff) — as Markdown, CSV and plots.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>

#include "cli/cli_util.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/image.h"
#include "report/reports.h"
#include "report/storage_report.h"

namespace {

using namespace amrcast;

int run(int argc, char** argv) {
  CLI::App app{"Reports built from the files amrcast tools write; every number comes from them.",
               "amrcast-report"};
  app.require_subcommand(1);
  std::string folder, markdown, csv;
  CLI::App* storage = app.add_subcommand(
      "storage",
      "the paper's storage comparison for a dataset folder: uniform vs adaptive, float vs 8-bit, "
      "measured sizes beside the formulas, and ratios");
  storage->add_option("dataset", folder, "dataset folder written by amrcast-convert")->required();
  storage->add_option("-o,--markdown", markdown, "also write the Markdown to this file");
  storage->add_option("--csv", csv, "also write the table as CSV to this file");
  std::string imageA, imageB, diff;
  double gain = 10;
  CLI::App* compare = app.add_subcommand("compare",
                                         "compares two EXR images: PSNR (peak 1, all four "
                                         "channels), SSIM (luminance), RMSE, max error");
  compare->add_option("a", imageA, "first EXR (e.g. the reference)")->required();
  compare->add_option("b", imageB, "second EXR")->required();
  compare->add_option("--diff", diff, "write |a - b| x gain as an EXR (.exr) or PNG (.png)");
  compare->add_option("--gain", gain, "difference image gain")->capture_default_str();
  bool json = false;
  compare->add_flag("--json", json, "print the metrics as JSON");

  // The timing reports share their inputs and outputs.
  std::vector<std::string> timings, calibration, predictFiles;
  std::string plot, machineFile, reference;
  bool model = false, allowMixed = false;
  int maxRanks = 4096, modelRanks = 256;
  auto outputs = [&](CLI::App* c) {
    c->add_option("timings", timings, "timings.json files written by amrcast-render --timings")
        ->required()
        ->check(CLI::ExistingFile);
    c->add_option("-o,--markdown", markdown, "also write the Markdown to this file");
    c->add_option("--csv", csv, "also write the table as CSV to this file");
    c->add_option("--plot", plot,
                  "draw the figure into this PNG (its numbers go to NAME.plot.json beside it)");
    c->add_flag("--allow-mixed", allowMixed,
                "compare runs that differ in dataset, variable, camera or transfer function "
                "(and, for scaling, in a setting other than P); refused otherwise");
  };
  auto modelOptions = [&](CLI::App* c) {
    c->add_flag("--model", model, "add the scaling model's predictions (needs --machine)");
    c->add_option("--machine", machineFile,
                  "the measured machine: JSON with latency_s, bandwidth_Bps, blend_s_per_pixel, "
                  "cores (bench/machine_probe writes it)");
  };
  CLI::App* scaling = app.add_subcommand(
      "scaling",
      "the paper's Fig. 7: total time (render + composite) against P for each case, speedup and "
      "efficiency; with --model, predictions calibrated on each case's P = 1 run (mpiexec -np 1)");
  outputs(scaling);
  modelOptions(scaling);
  scaling->add_option("--predict", predictFiles,
                      "machine files to predict (e.g. bench/machines/t3e.json)");
  scaling->add_option("--max-ranks", maxRanks, "predict for P = 1, 2, 4 ... up to this")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 20));
  CLI::App* wait = app.add_subcommand(
      "wait",
      "the paper's Fig. 8: wait time per rank of each run (e.g. the k-d partition against "
      "round-robin blocks); with --model, predicted at --ranks on the --predict machine");
  outputs(wait);
  modelOptions(wait);
  wait->add_option("--predict", predictFiles, "the machine to predict on (one file)");
  wait->add_option("--ranks", modelRanks, "P of the prediction")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 20));
  wait->add_option("--calibration", calibration, "P = 1 timings.json files of the cases to model")
      ->check(CLI::ExistingFile);
  CLI::App* tradeoff = app.add_subcommand(
      "tradeoff",
      "speed against accuracy: each run's time against its image's PSNR, SSIM and max error "
      "with respect to the reference, with the Pareto front marked");
  outputs(tradeoff);
  tradeoff->add_option("--reference", reference, "the reference renderer's EXR")
      ->required()
      ->check(CLI::ExistingFile);
  if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
  auto readAll = [&](const std::vector<std::string>& files,
                     report::Comparison kind = report::Comparison::kSameScene) {
    std::vector<report::ViewRun> runs;
    for (const std::string& f : files) {
      for (report::ViewRun& r : report::readTimings(f)) runs.push_back(std::move(r));
    }
    if (!allowMixed) report::checkComparable(runs, kind);
    return runs;
  };
  auto emit = [&](const report::Report& r) {
    std::fputs(r.markdown.c_str(), stdout);
    if (!markdown.empty()) writeTextFile(markdown, r.markdown);
    if (!csv.empty()) writeTextFile(csv, r.csv);
    if (!plot.empty()) report::drawPlot(r.plot, plot);
  };
  report::Machine measured;
  if (model) {
    if (machineFile.empty())
      throw UsageError("--model needs --machine FILE (the measured machine)");
    measured = report::readMachine(machineFile);
  }
  if (scaling->parsed()) {
    report::ScalingOptions so;
    so.model = model;
    so.measured = measured;
    for (const std::string& f : predictFiles) so.machines.push_back(report::readMachine(f));
    if (!so.machines.empty() && !model) throw UsageError("--predict needs --model");
    so.maxRanks = maxRanks;
    emit(report::scalingReport(readAll(timings, report::Comparison::kAllButRanks), so));
  }
  if (wait->parsed()) {
    report::WaitOptions wo;
    wo.model = model;
    wo.measured = measured;
    if (model) {
      if (predictFiles.size() != 1) throw UsageError("wait --model needs one --predict FILE");
      wo.machine = report::readMachine(predictFiles[0]);
      wo.calibrationRuns = readAll(calibration);
      if (wo.calibrationRuns.empty())
        throw UsageError("wait --model needs --calibration P=1 timings files");
    }
    wo.modelRanks = modelRanks;
    emit(report::waitReport(readAll(timings), wo));
  }
  if (tradeoff->parsed()) emit(report::tradeoffReport(readAll(timings), reference));
  if (storage->parsed()) {
    const report::StorageReport r = report::storageReport(dataset::readManifest(folder));
    emit({r.markdown, r.csv, {}});
  }
  if (compare->parsed()) {
    const Image a = readExr(imageA), b = readExr(imageB);
    const ImageMetrics m = compareImages(a, b);
    if (json) {
      std::printf("{\"psnr\": %s, \"ssim\": %.6f, \"rmse\": %.6g, \"max_error\": %.6g}\n",
                  std::isinf(m.psnr) ? "null" : std::to_string(m.psnr).c_str(), m.ssim, m.rmse,
                  m.maxError);
    } else {
      std::printf("PSNR %s dB  SSIM %.5f  RMSE %.4g  max error %.4g  (%dx%d)\n",
                  std::isinf(m.psnr) ? "inf" : std::to_string(m.psnr).c_str(), m.ssim, m.rmse,
                  m.maxError, a.width, a.height);
    }
    if (!diff.empty()) {
      const Image d = differenceImage(a, b, static_cast<float>(gain));
      if (diff.size() > 4 && diff.substr(diff.size() - 4) == ".png") {
        const float black[3] = {0, 0, 0};
        writePng(diff, d, black);
      } else {
        writeExr(diff, d, {{"amrcast:diff", imageA + " vs " + imageB}});
      }
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return amrcast::cli::runTool("amrcast-report", run, argc, argv);
}
