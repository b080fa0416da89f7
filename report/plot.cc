// Plot specs and drawing them; see plot.h.
#include "report/plot.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"

extern char** environ;

namespace amrcast::report {
namespace {

using nlohmann::json;

json finite(const std::vector<double>& v) {
  json a = json::array();
  for (double d : v) {
    if (std::isfinite(d))
      a.push_back(d);
    else
      a.push_back(nullptr);  // matplotlib leaves a gap
  }
  return a;
}

}  // namespace

std::string Plot::toJson() const {
  json j = {{"title", title}, {"panels", json::array()}};
  for (const Panel& p : panels) {
    json pj = {{"title", p.title},       {"xlabel", p.xlabel}, {"ylabel", p.ylabel},
               {"xlog", p.xlog},         {"ylog", p.ylog},     {"series", json::array()},
               {"vlines", json::array()}};
    for (const Series& s : p.series) {
      pj["series"].push_back({{"label", s.label},
                              {"x", finite(s.x)},
                              {"y", finite(s.y)},
                              {"style", s.style},
                              {"annotations", s.annotations},
                              {"color", s.color}});
    }
    for (const auto& [x, label] : p.vlines) pj["vlines"].push_back({{"x", x}, {"label", label}});
    j["panels"].push_back(pj);
  }
  return j.dump(1) + "\n";
}

void drawPlot(const Plot& plot, const std::string& png) {
  if (png.size() < 5 || png.substr(png.size() - 4) != ".png")
    throw UsageError(png + ": the picture must be a .png file");
  const std::string spec = png.substr(0, png.size() - 4) + ".plot.json";
  AtomicFile specFile(spec);
  const std::string& specTmp = specFile.temp();
  {
    std::ofstream out(specTmp);
    out << plot.toJson();
    if (!out) throw Error(spec + ": cannot write");
  }
  const char* py = std::getenv("AMRCAST_PYTHON");
  const char* script = std::getenv("AMRCAST_PLOT_SCRIPT");
  const std::string python = py && *py ? py : "/usr/bin/python3";
  const std::string plotPy = script && *script ? script : AMRCAST_PLOT_SCRIPT;
  AtomicFile pngFile(png, ".png");
  std::vector<std::string> args{python, plotPy, specTmp, pngFile.temp()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid;
  int status = -1;
  if (posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ) == 0)
    waitpid(pid, &status, 0);
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw Error(png + ": drawing failed (" + python + " " + plotPy +
                " needs matplotlib; scripts/install-deps.sh installs it)");
  }
  pngFile.commit();
  specFile.commit();
}

}  // namespace amrcast::report
