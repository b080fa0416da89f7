// Agreeing on failure; see communicator.h.
#include "render/comm/communicator.h"

namespace amrcast::render {

void agree(Communicator& comm, const std::string& error) {
  if (comm.allreduceMax(error.empty() ? 0.0 : 1.0) == 0) return;
  std::vector<Bytes> all = comm.gather(Bytes(error.begin(), error.end()), 0);
  std::string first = "another rank failed";
  for (int r = 0; r < static_cast<int>(all.size()); ++r) {
    if (!all[r].empty()) {
      first = std::string(all[r].begin(), all[r].end());
      if (all.size() > 1) first += " (rank " + std::to_string(r) + ")";
      break;
    }
  }
  throw AgreedFailure(first, comm.rank() == 0);
}

}  // namespace amrcast::render
