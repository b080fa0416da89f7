// The MPI implementation of the Communicator, and the MPI session of a tool.
#pragma once

#include <memory>

#include "render/comm/communicator.h"

namespace amrcast::render {

// Initializes MPI (a singleton run without mpirun works too) and finalizes it.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  Communicator& world();
  // Ends every rank at once (for failures that cannot be agreed on).
  [[noreturn]] static void abort(int code);

 private:
  std::unique_ptr<Communicator> world_;
};

}  // namespace amrcast::render
