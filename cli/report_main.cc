// amrcast-report: reports from what the tools wrote (manifests now; timings as they land).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>

#include "cli/cli_util.h"
#include "cli/storage_report.h"
#include "common/error.h"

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
  CLI::App app{"Reports built from the files amrcast tools write; every number comes from them.", "amrcast-report"};
  app.require_subcommand(1);
  std::string folder, markdown, csv;
  CLI::App* storage = app.add_subcommand(
      "storage", "the paper's storage comparison for a dataset folder: uniform vs adaptive, float vs 8-bit, "
                 "measured sizes beside the formulas, and ratios");
  storage->add_option("dataset", folder, "dataset folder written by amrcast-convert")->required();
  storage->add_option("-o,--markdown", markdown, "also write the Markdown to this file");
  storage->add_option("--csv", csv, "also write the table as CSV to this file");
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
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return amrcast::cli::runTool("amrcast-report", run, argc, argv); }
