// The timing reports; see reports.h.
#include "report/reports.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "common/error.h"
#include "common/image.h"

namespace amrcast::report {
namespace {

std::string fmt(double v, const char* f = "%.4g") {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// The paper's three cases first, in its order; any other combination after them.
int caseOrder(const std::string& name) {
  if (name == "uniform form, uniform sampling") return 0;
  if (name == "adaptive form, uniform sampling") return 1;
  if (name == "adaptive form, adaptive sampling") return 2;
  return 3;
}

// The uniform form's k-d subdomains as the wait report names them.
std::string subdomainsName(const std::string& subdomains) {
  return subdomains == "equal" ? "equal cells" : subdomains;
}

// Every P = 1 run of a case (repeats), for calibration.
std::vector<const ViewRun*> onesOf(const std::vector<ViewRun>& runs, const std::string& name,
                                   const std::string& distribution = "") {
  std::vector<const ViewRun*> out;
  for (const ViewRun& r : runs) {
    if (!r.reference && r.ranks == 1 && r.caseName() == name &&
        (distribution.empty() || r.distribution == distribution))
      out.push_back(&r);
  }
  return out;
}

// The fastest run of each (case, P).
std::map<std::string, std::map<int, const ViewRun*>> bestByCase(const std::vector<ViewRun>& runs) {
  std::map<std::string, std::map<int, const ViewRun*>> best;
  for (const ViewRun& r : runs) {
    if (r.reference) continue;
    const ViewRun*& slot = best[r.caseName()][r.ranks];
    if (!slot || r.totalSeconds < slot->totalSeconds) slot = &r;
  }
  return best;
}

std::vector<std::string> orderedCases(
    const std::map<std::string, std::map<int, const ViewRun*>>& best) {
  std::vector<std::string> names;
  for (const auto& kv : best) names.push_back(kv.first);
  std::stable_sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    return caseOrder(a) < caseOrder(b);
  });
  return names;
}

std::vector<int> powersOfTwo(int maxRanks) {
  std::vector<int> p;
  for (int n = 1; n <= maxRanks; n *= 2) p.push_back(n);
  return p;
}

const char* kLineStyles[] = {"-", "--", ":", "-."};
const char* kPointStyles[] = {"o", "s", "^", "D"};

}  // namespace

namespace {

// The predictions on another machine (a table and a panel), from each case's calibration.
void predictedSection(const Machine& m, const std::vector<std::string>& cases,
                      const std::map<std::string, Calibration>& cal, const ScalingOptions& o,
                      std::size_t adaptiveBlocks, std::ostringstream& md, std::ostringstream& csv,
                      Plot& plot) {
  const std::string uu = "uniform form, uniform sampling", aa = "adaptive form, adaptive sampling";
  md << "\n### Predicted on " << m.name << "\n\n"
     << "Compute × " << fmt(m.cpuScale) << " of the measured machine, latency "
     << fmt(m.latency * 1e6) << " µs, bandwidth " << fmt(m.bandwidth / 1e6) << " MB/s"
     << (m.cores > 0 ? ", " + std::to_string(m.cores) + " cores" : ", a core per rank")
     << ".\n\n| P |";
  for (const std::string& c : cases) md << " " << c << " s |";
  md << " adaptive blocks per rank |\n|---:|";
  for (std::size_t i = 0; i < cases.size(); ++i) md << "---:|";
  md << "---:|\n";
  Panel panel{"predicted, " + m.name, "processors P", "seconds", true, true, {}, {}};
  std::map<std::string, std::vector<double>> totals;
  int fewBlocks = 0;
  int style = 0;
  for (const std::string& c : cases) {
    Series s{c, {}, {}, std::string(kLineStyles[style % 4]) + "o", {}, "C" + std::to_string(style)};
    ++style;
    for (int P : powersOfTwo(o.maxRanks)) {
      const Prediction p = predict(cal.at(c), P, m);
      s.x.push_back(P);
      s.y.push_back(p.total);
      totals[c].push_back(p.total);
      if (cal.at(c).run.form == "adaptive" && p.blocksPerRank < 2 && fewBlocks == 0) fewBlocks = P;
      csv << "\"predicted " << m.name << ": " << c << "\"," << P << ",,,,,," << p.total << ",,\n";
    }
    panel.series.push_back(s);
  }
  const std::vector<int> ps = powersOfTwo(o.maxRanks);
  for (std::size_t i = 0; i < ps.size(); ++i) {
    md << "| " << ps[i] << " |";
    for (const std::string& c : cases) md << " " << fmt(totals[c][i]) << " |";
    md << " " << fmt(static_cast<double>(adaptiveBlocks) / ps[i], "%.1f") << " |\n";
  }
  if (fewBlocks > 0) {
    panel.vlines.push_back({fewBlocks, "< 2 blocks per rank"});
    md << "\nFrom P = " << fewBlocks
       << " each rank holds fewer than two blocks of the adaptive form: the largest block's "
          "cast time bounds the total (the paper's load imbalance at 128 and 256 PEs).\n";
  }
  if (totals.count(uu) && totals.count(aa)) {
    // Processors uniform sampling needs to match adaptive sampling's time.
    md << "\nProcessors uniform sampling on the uniform form needs to match adaptive "
          "sampling on the adaptive form:";
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps[i] != 4 && ps[i] != 32 && ps[i] != 256) continue;
      std::size_t j = 0;
      while (j < ps.size() && totals[uu][j] > totals[aa][i]) ++j;
      md << " adaptive on " << ps[i] << " ≈ uniform on "
         << (j < ps.size() ? std::to_string(ps[j]) : "more than " + std::to_string(o.maxRanks))
         << ";";
    }
    md << "\n";
  }
  plot.panels.push_back(panel);
}

}  // namespace

Report scalingReport(const std::vector<ViewRun>& runs, const ScalingOptions& o) {
  const auto best = bestByCase(runs);
  if (best.empty()) throw UsageError("scaling: no runs (other than reference renders) given");
  const std::vector<std::string> cases = orderedCases(best);
  std::map<std::string, Calibration> cal;
  if (o.model) {
    for (const std::string& c : cases) {
      if (!best.at(c).count(1))
        throw UsageError("scaling --model: no P = 1 run of '" + c + "' to calibrate from");
      cal[c] = calibrate(onesOf(runs, c), o.measured);
    }
  }
  std::ostringstream md, csv;
  md << "## Total rendering time against P (paper Fig. 7)\n\n"
     << "Local render + compositing of the slowest rank, read excluded; the fastest of repeated "
        "runs.";
  if (o.model) {
    md << " Model: calibrated on each case's P = 1 runs (each block's fastest cast over the "
          "repeats), on "
       << o.measured.name << ".";
  }
  md << "\n\n| case | P | total s | render s | composite s | speedup | efficiency |"
     << (o.model ? " model s | model error |" : "") << " from |\n"
     << "|---|---:|---:|---:|---:|---:|---:|" << (o.model ? "---:|---:|" : "") << "---|\n";
  csv << "case,ranks,total_s,render_s,composite_s,speedup,efficiency,model_s,model_error,file\n";
  Plot plot;
  plot.title = "Total rendering time (local render + compositing)";
  Panel measured{
      "measured" + std::string(o.model ? " (points) and model (lines), " + o.measured.name : ""),
      "processors P",
      "seconds",
      true,
      true,
      {},
      {}};
  double worstError = 0;
  int style = 0;
  for (const std::string& c : cases) {
    const auto& byP = best.at(c);
    const ViewRun* one = byP.count(1) ? byP.at(1) : nullptr;
    const std::string colour = "C" + std::to_string(style);
    Series pts{c, {}, {}, std::string(kPointStyles[style % 4]), {}, colour};
    Series line{"model, " + c, {}, {}, std::string(kLineStyles[style % 4]), {}, colour};
    for (const auto& [P, r] : byP) {
      const double speedup = one ? one->totalSeconds / r->totalSeconds : NAN;
      const double eff = speedup / P;
      double model = NAN, err = NAN;
      if (o.model) {
        model = predict(cal.at(c), P, o.measured).total;
        err = (model - r->totalSeconds) / r->totalSeconds;
        worstError = std::max(worstError, std::fabs(err));
        line.x.push_back(P);
        line.y.push_back(model);
      }
      md << "| " << c << " | " << P << " | " << fmt(r->totalSeconds) << " | "
         << fmt(r->renderSeconds) << " | " << fmt(r->compositeSeconds) << " | " << fmt(speedup)
         << " | " << fmt(eff * 100, "%.0f%%") << " |";
      if (o.model) md << " " << fmt(model) << " | " << fmt(err * 100, "%+.0f%%") << " |";
      md << " `" << r->file << "` |\n";
      csv << '"' << c << "\"," << P << "," << r->totalSeconds << "," << r->renderSeconds << ","
          << r->compositeSeconds << "," << speedup << "," << eff << "," << model << "," << err
          << ",\"" << r->file << "\"\n";
      pts.x.push_back(P);
      pts.y.push_back(r->totalSeconds);
    }
    measured.series.push_back(pts);
    if (o.model) measured.series.push_back(line);
    ++style;
  }
  plot.panels.push_back(measured);
  // The paper's effect at equal P: uniform sampling on the uniform form over adaptive sampling
  // on the adaptive form.
  const std::string uu = "uniform form, uniform sampling", aa = "adaptive form, adaptive sampling";
  if (best.count(uu) && best.count(aa)) {
    md << "\n**Adaptive sampling on the adaptive form against uniform sampling on the uniform "
          "form, at equal P (measured):**";
    for (const auto& [P, r] : best.at(aa)) {
      if (best.at(uu).count(P))
        md << " P = " << P << ": " << fmt(best.at(uu).at(P)->totalSeconds / r->totalSeconds, "%.1f")
           << "×;";
    }
    md << "\n";
  }
  if (o.model) {
    md << "\nLargest model error against the measurements above: "
       << fmt(worstError * 100, "%.0f%%") << " (on " << o.measured.name;
    if (o.measured.cores > 0)
      md << ", " << o.measured.cores << " cores: runs with more ranks share them";
    md << ").\n";
    // Visible blocks of the adaptive form (the last adaptive case's, as in its column).
    std::size_t adaptiveBlocks = 0;
    for (const std::string& c : cases) {
      if (cal.at(c).run.form == "adaptive") adaptiveBlocks = cal.at(c).run.visible.size();
    }
    for (const Machine& m : o.machines)
      predictedSection(m, cases, cal, o, adaptiveBlocks, md, csv, plot);
  }
  return {md.str(), csv.str(), plot};
}

Report waitReport(const std::vector<ViewRun>& runs, const WaitOptions& o) {
  if (runs.empty() && !o.model) throw UsageError("wait: no runs given");
  std::ostringstream md, csv;
  md << "## Wait time per rank (paper Fig. 8)\n\n"
     << "Time each rank spent blocked in receives during render + compositing.\n\n"
     << "| run | P | max wait s | mean wait s | min wait s | render max/mean | from |\n"
     << "|---|---:|---:|---:|---:|---:|---|\n";
  csv << "run,ranks,rank,wait_s,render_s,source\n";
  Plot plot;
  plot.title = "Wait time per rank";
  Panel measured{"measured", "rank", "wait (s)", false, false, {}, {}};
  int style = 0;
  for (const ViewRun& r : runs) {
    const std::string label =
        r.caseName() + ", " +
        (r.form == "uniform" ? "k-d partition, " + subdomainsName(r.subdomains)
                             : r.distribution + " blocks");
    double mx = 0, mn = 1e300, sum = 0, rmax = 0, rsum = 0;
    Series s{label + " (P = " + std::to_string(r.ranks) + ")", {}, {},
             std::string(kPointStyles[style % 4]) + "-",       {}, "C" + std::to_string(style)};
    ++style;
    for (const RankRecord& k : r.rankRecords) {
      mx = std::max(mx, k.waitSeconds), mn = std::min(mn, k.waitSeconds), sum += k.waitSeconds;
      rmax = std::max(rmax, k.renderSeconds), rsum += k.renderSeconds;
      s.x.push_back(k.rank);
      s.y.push_back(k.waitSeconds);
      csv << '"' << label << "\"," << r.ranks << "," << k.rank << "," << k.waitSeconds << ","
          << k.renderSeconds << ",measured\n";
    }
    const double n = static_cast<double>(r.rankRecords.size());
    md << "| " << label << " | " << r.ranks << " | " << fmt(mx) << " | " << fmt(sum / n) << " | "
       << fmt(mn) << " | " << fmt(rsum > 0 ? rmax / (rsum / n) : NAN, "%.2f") << " | `" << r.file
       << "` |\n";
    measured.series.push_back(s);
  }
  if (!runs.empty()) plot.panels.push_back(measured);
  if (o.model) {
    md << "\n### Predicted at P = " << o.modelRanks << " on " << o.machine.name << "\n\n"
       << "The wait of each rank is the slowest rank's render phase minus its own.\n\n"
       << "| case | distribution | max wait s | mean wait s | ranks waiting > half the max | ranks "
          "with no work |\n"
       << "|---|---|---:|---:|---:|---:|\n";
    Panel pred{"predicted, P = " + std::to_string(o.modelRanks) + ", " + o.machine.name,
               "rank",
               "wait (s)",
               false,
               false,
               {},
               {}};
    std::set<std::string> done;
    style = 0;
    for (const ViewRun& r : o.calibrationRuns) {
      if (r.ranks != 1 || r.reference) continue;
      const std::string key = r.caseName() + "/" + r.distribution;
      if (!done.insert(key).second) continue;
      const Prediction p =
          predict(calibrate(onesOf(o.calibrationRuns, r.caseName(), r.distribution), o.measured),
                  o.modelRanks, o.machine);
      // The model splits the uniform form into equal cells, whatever the run's --subdomains.
      const std::string distribution =
          r.form == "uniform" ? "k-d partition, " + subdomainsName("equal") : r.distribution;
      const std::string label = r.caseName() + ", " + distribution;
      Series s{label, {}, {}, std::string(kLineStyles[style % 4]), {}, "C" + std::to_string(style)};
      ++style;
      double mx = 0, sum = 0;
      for (std::size_t k = 0; k < p.wait.size(); ++k) {
        mx = std::max(mx, p.wait[k]), sum += p.wait[k];
        s.x.push_back(static_cast<double>(k));
        s.y.push_back(p.wait[k]);
        csv << '"' << label << "\"," << o.modelRanks << "," << k << "," << p.wait[k] << ","
            << p.rankRender[k] << ",predicted " << o.machine.name << "\n";
      }
      int waiting = 0, idle = 0;
      for (double w : p.wait) waiting += w > 0.5 * mx ? 1 : 0;
      for (double t : p.rankRender) idle += t > 0 ? 0 : 1;
      md << "| " << r.caseName() << " | " << distribution << " | " << fmt(mx) << " | "
         << fmt(sum / static_cast<double>(p.wait.size())) << " | " << waiting << " | " << idle
         << " |\n";
      pred.series.push_back(s);
    }
    plot.panels.push_back(pred);
  }
  return {md.str(), csv.str(), plot};
}

void markParetoFront(std::vector<TradeoffPoint>& pts) {
  for (TradeoffPoint& p : pts) {
    p.front = std::none_of(pts.begin(), pts.end(), [&](const TradeoffPoint& q) {
      return q.seconds <= p.seconds && q.psnr >= p.psnr &&
             (q.seconds < p.seconds || q.psnr > p.psnr);
    });
  }
}

Report tradeoffReport(const std::vector<ViewRun>& runs, const std::string& referenceExr) {
  if (runs.empty()) throw UsageError("tradeoff: no runs given");
  const Image ref = readExr(referenceExr);
  // Repeats of a setting: the fastest one (its image is the same).
  std::map<std::string, const ViewRun*> fastest;
  for (const ViewRun& r : runs) {
    const ViewRun*& slot = fastest[r.settingName()];
    if (!slot || r.totalSeconds < slot->totalSeconds) slot = &r;
  }
  std::vector<TradeoffPoint> pts;
  std::vector<const ViewRun*> from;
  for (const auto& [name, rp] : fastest) {
    const ViewRun& r = *rp;
    const Image img = readExr(r.output);
    if (img.width != ref.width || img.height != ref.height) {
      throw UsageError(r.output + ": " + std::to_string(img.width) + "x" +
                       std::to_string(img.height) + ", but the reference " + referenceExr + " is " +
                       std::to_string(ref.width) + "x" + std::to_string(ref.height));
    }
    const ImageMetrics m = compareImages(ref, img);
    pts.push_back({r.settingName(), r.totalSeconds, m.psnr, m.ssim, m.maxError, r.samples});
    from.push_back(&r);
  }
  markParetoFront(pts);
  std::vector<std::size_t> order(pts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return pts[a].seconds < pts[b].seconds; });
  std::ostringstream md, csv;
  md << "## Speed against accuracy\n\n"
     << "Each setting's render time (slowest rank, read excluded; the fastest of its repeats) "
        "against its error with respect to the reference `"
     << referenceExr
     << "`. ★ marks the Pareto front: no other setting is both as fast and as accurate (numbered "
        "as in the figure).\n\n"
     << "| setting (form/sampling, step factor, data, vertices) | time s | samples | PSNR dB | "
        "SSIM | max error | front | from |\n"
     << "|---|---:|---:|---:|---:|---:|:---:|---|\n";
  csv << "setting,seconds,samples,psnr_db,ssim,max_error,front,file\n";
  Panel panel{"time against error (" + std::to_string(pts.size()) + " settings)",
              "render time (s)",
              "PSNR against the reference (dB)",
              true,
              false,
              {},
              {}};
  Series all{"all settings", {}, {}, "o", {}, "C7"}, front{"Pareto front", {}, {}, "s-", {}, "C3"};
  int onFront = 0;
  for (std::size_t i : order) {
    const TradeoffPoint& p = pts[i];
    const std::string mark = p.front ? "★ " + std::to_string(++onFront) : "";
    md << "| " << p.setting << " | " << fmt(p.seconds) << " | " << p.samples << " | "
       << fmt(p.psnr, "%.1f") << " | " << fmt(p.ssim, "%.4f") << " | " << fmt(p.maxError) << " | "
       << mark << " | `" << from[i]->file << "` |\n";
    csv << '"' << p.setting << "\"," << p.seconds << "," << p.samples << "," << p.psnr << ","
        << p.ssim << "," << p.maxError << "," << (p.front ? 1 : 0) << ",\"" << from[i]->file
        << "\"\n";
    const double y = std::isinf(p.psnr) ? 99.0 : p.psnr;
    all.x.push_back(p.seconds);
    all.y.push_back(y);
    if (p.front) {
      front.x.push_back(p.seconds);
      front.y.push_back(y);
      front.annotations.push_back(std::to_string(onFront));
    }
  }
  panel.series = {all, front};
  Plot plot;
  plot.title = "Speed against accuracy";
  plot.panels.push_back(panel);
  return {md.str(), csv.str(), plot};
}

}  // namespace amrcast::report
