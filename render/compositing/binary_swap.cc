// Binary-swap compositing (Ma et al. 1994): radix-k with every factor 2 — at each stage partners
// r and r xor 2^s split their region in two, exchange halves and composite in visibility order.
#include "render/compositing/compositing.h"

namespace amrcast::render::compositing {

Image binarySwap(Communicator& comm, CompositeInput& in) {
  return radixExchange(comm, in, binarySwapSchedule(comm.size()));
}

}  // namespace amrcast::render::compositing
