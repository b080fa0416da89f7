// See report_test_util.h.
#include "tests/report/report_test_util.h"

#include "render/run_record.h"

namespace amrcast::report::test {

nlohmann::json fakeTimings(const FakeRun& f) {
  const int P = static_cast<int>(f.render.size());
  render::RunRecord run;
  run.command = "amrcast-render fake";
  render::RenderJob& job = run.settings;
  job.form = render::parseForm(f.form);
  job.sampling = render::parseSampling(f.sampling);
  job.distribution = render::parseDistribution(f.distribution);
  job.subdomains = render::parseSubdomains(f.subdomains);
  job.compositor = render::parseCompositor(f.compositor);
  job.vertexMode = f.vertexMode;
  job.stepFactor = f.stepFactor;
  job.segmentBuffer = static_cast<std::size_t>(f.segmentBuffer);
  job.ranks = P;
  run.dataset.domain = {{0, 0, 0}, {1, 1, 1}};
  run.dataset.uniformCells = {10, 10, 10};
  run.dataset.finestCell = 0.1;
  render::ViewRecord view;
  view.output = f.output;
  view.camera = "--eye 0.5,0.5,5";
  view.cameraText = "eye 0.5 0.5 5\nlook_at 0.5 0.5 0\nup 0 1 0\northo 1\nsize " +
                    std::to_string(f.width) + "x" + std::to_string(f.height) + "\n";
  for (int r = 0; r < P; ++r) {
    render::RankTimings t;
    t.rank = r;
    t.renderSeconds = f.render[r];
    t.compositeSeconds = f.composite[r];
    t.waitSeconds = f.wait[r];
    t.totalSeconds = f.render[r] + f.composite[r];
    t.cpuSeconds = f.render[r];
    t.segments = r == 0 ? f.segments : 0;
    t.samples = 1000;
    t.blocksHeld = 1;
    if (r == 0) {
      t.setupSeconds = f.setup;
      for (std::size_t b = 0; b < f.blocks.size(); ++b)
        t.blockCosts.push_back({static_cast<int>(b), f.blocks[b].first, 10, f.blocks[b].second});
    }
    view.ranks.push_back(t);
  }
  view.summarize();
  for (std::size_t b = 0; b < f.blocks.size(); ++b) {
    run.visible.push_back({static_cast<int>(b),
                           0,
                           {static_cast<std::int64_t>(b), 0, 0},
                           {{0.25 * b, 0, 0}, {0.25 * (b + 1), 1, 1}}});
  }
  run.views = {view};
  return run.toJson();
}

}  // namespace amrcast::report::test
