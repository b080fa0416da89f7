// See report_test_util.h.
#include "tests/report/report_test_util.h"

namespace amrcast::report::test {

nlohmann::json fakeTimings(const FakeRun& f) {
  using nlohmann::json;
  const int P = static_cast<int>(f.render.size());
  json ranks = json::array();
  for (int r = 0; r < P; ++r) {
    json rk = {{"rank", r},
               {"load_s", 0.0},
               {"render_s", f.render[r]},
               {"composite_s", f.composite[r]},
               {"wait_s", f.wait[r]},
               {"total_s", f.render[r] + f.composite[r]},
               {"cpu_s", f.render[r]},
               {"bytes_read", 0},
               {"bytes_sent", 0},
               {"bytes_received", 0},
               {"messages_sent", 0},
               {"messages_received", 0},
               {"segments", r == 0 ? f.segments : 0},
               {"samples", 1000},
               {"blocks_held", 1}};
    if (r == 0 && !f.blocks.empty()) {
      json cast = json::array();
      for (std::size_t b = 0; b < f.blocks.size(); ++b)
        cast.push_back({b, f.blocks[b].first, 10, f.blocks[b].second});
      rk["blocks_cast"] = cast;
    }
    ranks.push_back(rk);
  }
  json visible = json::array();
  for (std::size_t b = 0; b < f.blocks.size(); ++b)
    visible.push_back({b, 0, b, 0, 0, 0.25 * b, 0, 0, 0.25 * (b + 1), 1, 1});
  const std::string cam = "eye 0.5 0.5 5\nlook_at 0.5 0.5 0\nup 0 1 0\northo 1\nsize " +
                          std::to_string(f.width) + "x" + std::to_string(f.height) + "\n";
  json view = {{"view", 0},          {"output", f.output},
               {"png", ""},          {"camera", "--eye 0.5,0.5,5"},
               {"camera_text", cam}, {"ranks", ranks}};
  return {{"command", "amrcast-render fake"},
          {"settings",
           {{"form", f.form},
            {"sampling", f.sampling},
            {"data", "q8"},
            {"distribution", f.distribution},
            {"compositor", f.compositor},
            {"image_partition", "pixel"},
            {"vertex_mode", f.vertexMode},
            {"step_factor", f.stepFactor},
            {"early_termination", 0.99},
            {"segment_buffer", f.segmentBuffer},
            {"reference", false},
            {"ranks", P}}},
          {"dataset",
           {{"domain", {0, 0, 0, 1, 1, 1}},
            {"levels", 1},
            {"uniform_cells", {10, 10, 10}},
            {"finest_cell", 0.1}}},
          {"visible_blocks", visible},
          {"views", json::array({view})}};
}

}  // namespace amrcast::report::test
