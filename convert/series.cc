// Series conversion; see series.h and docs/conversion.md ("Time series").
#include "convert/series.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "common/error.h"
#include "common/progress.h"
#include "dataset/manifest.h"
#include "dataset/names.h"
#include "flash/flash_file.h"

namespace amrcast::convert {
namespace fs = std::filesystem;
using dataset::Series;
using dataset::SeriesStep;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string text(Index3 n) {
  return std::to_string(n.i) + "x" + std::to_string(n.j) + "x" + std::to_string(n.k);
}

// One input file, described before anything is converted.
struct Input {
  std::string path, name;  // name: the dataset folder inside the series (the file's name)
  SeriesStep step;
  int dims = 3;
  Index3 blockCells;
  bool convert = true;  // false: already in the series, unchanged
};

// The inputs, checked against each other and the series: one dimensionality and block size,
// the variables in every file, no name twice.
std::vector<Input> describeInputs(const SeriesOptions& o, const Series* existing) {
  std::vector<Input> in;
  std::map<std::string, std::string> names;
  for (const std::string& path : o.inputs) {
    const flash::FlashFile file(path);
    const flash::FlashInfo& info = file.info();
    Input x;
    x.path = path;
    x.name = fs::path(path).filename().string();
    x.dims = info.dims;
    x.blockCells = info.blockCells;
    if (!names.emplace(x.name, path).second)
      throw UsageError(path + ": the series already has a file named " + x.name + " (" +
                       names[x.name] + ")");
    x.step.dataset = x.name;
    x.step.input = fs::absolute(path).lexically_normal().string();
    x.step.time = info.time;
    x.step.nstep = info.nstep;
    x.step.inputCrc32 = fileCrc32(path, &x.step.inputBytes);
    const Input* first = in.empty() ? nullptr : &in.front();
    const int dims = existing ? existing->dims : first ? first->dims : x.dims;
    const Index3 cells = existing ? existing->blockSize : first ? first->blockCells : x.blockCells;
    const std::string other = existing ? "the series " + o.output : first ? first->path : "";
    if (x.dims != dims)
      throw UsageError(path + ": a " + std::to_string(x.dims) + "D file, but " + other + " is " +
                       std::to_string(dims) + "D: a series has one dimensionality");
    if (!(x.blockCells == cells))
      throw UsageError(path + ": blocks of " + text(x.blockCells) + " cells, but " + other +
                       " has " + text(cells) + ": a series has one block size");
    for (const std::string& v : o.convert.variables) {
      if (!file.hasVariable(v))
        throw UsageError(path + ": no variable '" + v +
                         "' (--vars; every file of a series needs it)");
    }
    in.push_back(std::move(x));
  }
  return in;
}

// The manifest of a step's dataset when it was converted from this very file (same size and
// CRC-32); none when it is missing, damaged or from another file.
std::optional<dataset::Manifest> sameInput(const Input& x, const fs::path& folder) {
  try {
    dataset::Manifest m = dataset::readManifest(folder.string());
    if (m.input.bytes == x.step.inputBytes && m.input.crc32 == x.step.inputCrc32) return m;
  } catch (const Error&) {
  }
  return std::nullopt;
}

// Whether a step's dataset is already there from the same file and the same options.
bool reusable(const Input& x, const fs::path& folder, const ConvertOptions& c) {
  if (!dataset::isSeriesFolder(folder.parent_path().string())) return false;
  const std::optional<dataset::Manifest> m = sameInput(x, folder);
  return m && (c.variables.empty() || m->options.variables == c.variables) &&
         m->options.quantize == dataset::toString(c.quantize) && m->options.uniform == c.uniform;
}

// One step's manifest into the series' ranges: the union of the cell and vertex ranges, the
// smallest log floor, and the smallest cell.
void addRanges(Series* s, const dataset::Manifest& m, const ConvertOptions& c) {
  const Vec3 cell = m.perLevel.back().cellSize;
  s->finestCell = std::min({s->finestCell, cell.x, cell.y, m.dims == 3 ? cell.z : cell.x});
  for (const dataset::ManifestVariable& v : m.variables) {
    dataset::SeriesVariable* sv = nullptr;
    for (dataset::SeriesVariable& x : s->variables)
      if (x.name == v.name) sv = &x;
    if (!sv) {
      s->variables.push_back(
          {v.name, v.cellMin, v.cellMax, v.vertexMin, v.vertexMax, v.mapping, v.quantFloor});
      sv = &s->variables.back();
    }
    sv->cellMin = std::min(sv->cellMin, v.cellMin);
    sv->cellMax = std::max(sv->cellMax, v.cellMax);
    sv->vertexMin = std::min(sv->vertexMin, v.vertexMin);
    sv->vertexMax = std::max(sv->vertexMax, v.vertexMax);
    if (v.mapping == "log" && v.quantFloor > 0)
      sv->floor = sv->floor > 0 ? std::min(sv->floor, v.quantFloor) : v.quantFloor;
    if (c.logFloor > 0) sv->floor = c.logFloor;
  }
}

// The series' ranges over all its steps, from their manifests.
void gatherRanges(Series* s, const ConvertOptions& c) {
  s->variables.clear();
  s->finestCell = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s->steps.size(); ++i)
    addRanges(s, dataset::readManifest(s->stepFolder(i)), c);
}

void sortSteps(Series* s) {
  std::stable_sort(s->steps.begin(), s->steps.end(), [](const SeriesStep& a, const SeriesStep& b) {
    if (a.time != b.time) return a.time < b.time;
    if (a.nstep != b.nstep) return a.nstep < b.nstep;
    return a.dataset < b.dataset;
  });
}

// The sum over the ranks of a count, on rank 0 (its own count elsewhere).
int sumOnRoot(render::Communicator& comm, int mine) {
  const std::string text = std::to_string(mine);
  int sum = 0;
  for (const render::Bytes& r : comm.gather(render::Bytes(text.begin(), text.end()), 0))
    sum += std::stoi(std::string(r.begin(), r.end()));
  return comm.rank() == 0 ? sum : mine;
}

// Runs fn(i) for i < n on `jobs` threads; returns when all are done.
template <typename Fn>
void forEachJob(std::size_t n, int jobs, Fn fn) {
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < jobs; ++t) {
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < n; i = next++) fn(i);
    });
  }
  for (std::thread& t : pool) t.join();
}

}  // namespace

namespace {

// One run of convertSeries: the series folder checked and opened, the files converted (this
// rank's share), then one quantization.
struct SeriesRun {
  const SeriesOptions& o;
  fs::path out;
  Series series;
  std::vector<Input> inputs;
  std::vector<std::size_t> todo;  // inputs to convert
  int rank = 0, ranks = 1, cores = 1;
  SeriesResult r;
  std::mutex mu;
  std::unique_ptr<OutputLock> folderLock;

  explicit SeriesRun(const SeriesOptions& options) : o(options) {
    out = fs::absolute(o.output).lexically_normal();
    rank = o.comm ? o.comm->rank() : 0;
    ranks = o.comm ? o.comm->size() : 1;
    cores =
        std::max(1, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())) / ranks);
  }

  // The checks, before anything is written; under mpirun they fail on every rank alike and are
  // reported once.
  void open() {
    std::error_code ec;
    bool existing = false;
    std::string error;
    try {
      if (dataset::isSeriesFolder(out.string())) {
        series = dataset::readSeries(out.string());
        existing = true;
        if (series.rangePerFile != o.rangePerFile)
          throw UsageError(o.output + ": the series was converted " +
                           (series.rangePerFile ? "with" : "without") +
                           " --range-per-file; add files to it the same way");
      } else if (fs::exists(out, ec) && !(fs::is_directory(out, ec) && fs::is_empty(out, ec))) {
        throw UsageError(o.output + ": exists and is not a series folder (no series.json)");
      } else if (!fs::is_directory(out.parent_path(), ec)) {
        throw UsageError(o.output + ": the parent folder " + out.parent_path().string() +
                         " does not exist");
      }
      // One conversion per series folder at a time (its temporaries are cleared below).
      if (rank == 0) folderLock = std::make_unique<OutputLock>(o.output);
      inputs = describeInputs(o, existing ? &series : nullptr);
    } catch (const std::exception& e) {
      if (!o.comm) throw;
      error = e.what();
    }
    if (o.comm) render::agree(*o.comm, error);
    series.folder = out.string();
    series.rangePerFile = o.rangePerFile;
    if (!existing) {
      series.dims = inputs.front().dims;
      series.blockSize = inputs.front().blockCells;
    }
    if (rank == 0) {
      fs::create_directories(out, ec);
      // A killed run's temporaries (a dataset being written, or being requantized) are removed.
      for (const auto& e : fs::directory_iterator(out, ec)) {
        const std::string n = e.path().filename().string();
        if (n.find(".tmp-") != std::string::npos || n.find(".requantize-") != std::string::npos)
          fs::remove_all(e.path(), ec);
      }
    }
    if (o.comm) o.comm->allreduceMax(0);  // every rank sees the folder before deciding reuse
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      inputs[i].convert = !reusable(inputs[i], out / inputs[i].name, o.convert);
      if (inputs[i].convert) {
        todo.push_back(i);
      } else {
        ++r.reused;
        list(inputs[i]);  // unlisted reused datasets (a killed run's) join the series
      }
    }
    if (!series.steps.empty()) gatherRanges(&series, o.convert);
  }

  // A step already listed under its name is replaced by this run's.
  void list(const Input& x) {
    series.steps.erase(std::remove_if(series.steps.begin(), series.steps.end(),
                                      [&](const SeriesStep& s) { return s.dataset == x.name; }),
                       series.steps.end());
    series.steps.push_back(x.step);
    sortSteps(&series);
  }

  // This rank's files, `jobs` at a time; series.json after each (one process).
  void convertFiles() {
    // Under mpirun, this rank's share: file k of the work to rank k mod P.
    std::vector<std::size_t> mine;
    for (std::size_t k = 0; k < todo.size(); ++k)
      if (static_cast<int>(k % static_cast<std::size_t>(ranks)) == rank) mine.push_back(todo[k]);
    const int jobs = std::max(1, std::min<int>(o.jobs > 0 ? o.jobs : (o.comm ? 1 : cores),
                                               static_cast<int>(mine.size())));
    const std::uint64_t budget =
        (o.convert.maxMemory ? o.convert.maxMemory : physicalMemory() / 2) / ranks;
    Progress progress(o.progress && rank == 0);
    progress.begin("converting " + std::to_string(todo.size()) + " files", mine.size());
    std::size_t done = 0;
    const auto tc = Clock::now();
    forEachJob(mine.size(), jobs, [&](std::size_t k) {
      const Input& x = inputs[mine[k]];
      ConvertOptions c = o.convert;
      c.input = x.path;
      c.output = (out / x.name).string();
      c.force = true;  // a stale dataset of the same name (another file, other options)
      c.progress = false;
      c.threads = std::max(1, (o.convert.threads > 0 ? o.convert.threads : cores) / jobs);
      c.maxMemory = budget / static_cast<std::uint64_t>(jobs);  // the whole run's budget, shared
      std::string failure;
      try {
        if (!interruptRequested()) convertDataset(c);
      } catch (const std::exception& e) {
        failure = e.what();
        if (failure.rfind(x.path, 0) != 0) failure = x.path + ": " + failure;
      }
      std::lock_guard<std::mutex> lock(mu);
      if (!failure.empty()) {
        r.failures.push_back(failure);
      } else if (!interruptRequested()) {
        list(x);
        ++r.converted;
        series.oneQuantization = false;
        // A killed run keeps what is finished, with its ranges (the steps' own quantizers hold
        // until the requantization). Under mpirun only rank 0 writes, at the end.
        if (!o.comm) {
          // This step into the ranges (gathering every step's manifest after each file would
          // read n²/2 of them); the complete gathering follows the conversions.
          if (series.steps.size() == 1) series.finestCell = std::numeric_limits<double>::infinity();
          addRanges(&series, dataset::readManifest(c.output), o.convert);
          dataset::writeSeries(out.string(), series);
        }
      }
      progress.update(++done);
    });
    progress.end();
    checkInterrupted();
    if (o.comm) {
      // Every rank's files are done (the barrier): each lists every dataset complete now.
      o.comm->allreduceMax(0);
      r.converted = 0;
      for (std::size_t i : todo) {
        if (sameInput(inputs[i], out / inputs[i].name)) {
          list(inputs[i]);
          ++r.converted;
        }
      }
    }
    r.convertSeconds = since(tc);
  }

  // One quantizer per variable over the whole series; only datasets that differ are rewritten.
  void requantize() {
    std::map<std::string, dataset::Quantizer> q;
    for (const dataset::SeriesVariable& v : series.variables) {
      q[v.name] = dataset::Quantizer::make(
          v.mapping == "log" ? dataset::Mapping::kLog : dataset::Mapping::kLinear, v.vertexMin,
          v.vertexMax, v.floor);
    }
    std::atomic<int> rewritten{0};
    Progress progress(o.progress && rank == 0);
    progress.begin("one quantization", series.steps.size());
    std::atomic<std::size_t> finished{0};
    std::vector<std::string> errors(series.steps.size());
    forEachJob(series.steps.size(), std::min<int>(cores, static_cast<int>(series.steps.size())),
               [&](std::size_t i) {
                 if (static_cast<int>(i % static_cast<std::size_t>(ranks)) != rank) return;
                 try {
                   if (!interruptRequested() && requantizeDataset(series.stepFolder(i), q) > 0)
                     ++rewritten;
                 } catch (const std::exception& e) {
                   errors[i] = series.stepFolder(i) + ": " + e.what();
                 }
                 std::lock_guard<std::mutex> lock(mu);
                 progress.update(++finished);
               });
    progress.end();
    checkInterrupted();
    std::string error;
    for (const std::string& e : errors)
      if (error.empty() && !e.empty()) error = e;
    if (o.comm) {
      render::agree(*o.comm, error);  // every rank fails alike, rank 0 names the dataset
    } else if (!error.empty()) {
      throw Error(error);
    }
    r.requantized = o.comm ? sumOnRoot(*o.comm, rewritten) : rewritten.load();
    series.oneQuantization = true;
  }
};

}  // namespace

SeriesResult convertSeries(const SeriesOptions& o) {
  const auto t0 = Clock::now();
  if (o.inputs.empty()) throw UsageError("no input files");
  SeriesRun run(o);
  run.open();
  run.convertFiles();
  if (!run.series.steps.empty()) {
    const auto tq = Clock::now();
    gatherRanges(&run.series, o.convert);
    if (!o.rangePerFile) run.requantize();
    run.r.requantizeSeconds = since(tq);
  }
  if (run.rank == 0) dataset::writeSeries(run.out.string(), run.series);
  run.r.series = run.series;
  run.r.seconds = since(t0);
  return run.r;
}

}  // namespace amrcast::convert
