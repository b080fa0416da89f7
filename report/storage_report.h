// The paper's storage comparison for one dataset, as Markdown and CSV (amrcast-report storage).
#pragma once

#include <string>

#include "dataset/manifest.h"

namespace amrcast::report {

struct StorageReport {
  std::string markdown;
  std::string csv;
};
StorageReport storageReport(const dataset::Manifest& m);

}  // namespace amrcast::report
