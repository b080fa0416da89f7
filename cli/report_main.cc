// amrcast-report: reports from what the tools wrote (manifests now; timings as they land).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "cli/cli_util.h"
#include "cli/storage_report.h"
#include "common/error.h"
#include "common/image.h"

namespace {

using namespace amrcast;

void writeText(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::ofstream out(tmp);
  out << text;
  out.close();
  if (!out || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot write");
  }
}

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (storage->parsed()) {
    cli::StorageReport r = cli::storageReport(readManifest(folder));
    std::fputs(r.markdown.c_str(), stdout);
    if (!markdown.empty()) writeText(markdown, r.markdown);
    if (!csv.empty()) writeText(csv, r.csv);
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
