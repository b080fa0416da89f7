// Shared command-line helpers; see cli_util.h.
#include "cli/cli_util.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <sstream>

#include "common/error.h"
#include "common/folder_handle.h"
#include "common/progress.h"

namespace amrcast::cli {

Index3 parseTriple(const std::string& text, const std::string& option) {
  Index3 out;
  std::istringstream in(text);
  std::string part;
  int n = 0;
  while (std::getline(in, part, 'x')) {
    if (n >= 3 || part.empty() || part.find_first_not_of("0123456789") != std::string::npos) {
      throw UsageError(option + ": '" + text + "' is not N, NXxNY or NXxNYxNZ");
    }
    out[n++] = std::stoll(part);
  }
  if (n == 1) {
    out.j = out.k = out.i;
  } else if (n == 2) {
    out.k = 1;
  } else if (n != 3) {
    throw UsageError(option + ": '" + text + "' is not N or NXxNYxNZ");
  }
  return out;
}

std::string closest(const std::string& word, const std::vector<std::string>& names) {
  std::string best;
  std::size_t bestDistance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& n : names) {
    // Levenshtein distance, one row at a time.
    std::vector<std::size_t> row(n.size() + 1);
    for (std::size_t j = 0; j <= n.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= word.size(); ++i) {
      std::size_t diagonal = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= n.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (word[i - 1] != n[j - 1])});
        diagonal = up;
      }
    }
    // A prefix of an option also counts as close (--color for --overlay-color is not).
    std::size_t d = row[n.size()];
    if (n.rfind(word, 0) == 0 && word.size() >= 4) d = std::min<std::size_t>(d, 1);
    if (d < bestDistance) bestDistance = d, best = n;
  }
  return best;
}

namespace {

void optionNames(const CLI::App& app, std::vector<std::string>* names) {
  for (const CLI::Option* o : app.get_options()) {
    for (const std::string& l : o->get_lnames()) names->push_back("--" + l);
    for (const std::string& s : o->get_snames()) names->push_back("-" + s);
  }
  for (const CLI::App* group : app.get_subcommands([](const CLI::App*) { return true; }))
    optionNames(*group, names);
}

}  // namespace

int parse(CLI::App& app, int argc, char** argv, bool report) {
  try {
    app.parse(argc, argv);
    return -1;
  } catch (const CLI::ExtrasError& e) {
    std::vector<std::string> names;
    optionNames(app, &names);
    for (std::string extra : app.remaining()) {
      if (extra.size() < 2 || extra[0] != '-') continue;
      extra = extra.substr(0, extra.find('='));
      const std::string near = closest(extra, names);
      if (report) {
        std::fprintf(stderr, "%s: unknown option %s%s\nRun with --help for the options.\n",
                     app.get_name().c_str(), extra.c_str(),
                     near.empty() ? "" : (" (did you mean " + near + "?)").c_str());
      }
      return e.get_exit_code();
    }
    return report ? app.exit(e) : e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    return report ? app.exit(e) : e.get_exit_code();
  }
}

bool launchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"}) {
    if (std::getenv(v)) return true;
  }
  return false;
}

int runTool(const char* tool, int (*fn)(int, char**), int argc, char** argv) {
  ignoreFileSizeSignal();
  try {
    return fn(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: out of memory\n", tool);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", tool, showUserPaths(e.what()).c_str());
  }
  return 1;
}

}  // namespace amrcast::cli
