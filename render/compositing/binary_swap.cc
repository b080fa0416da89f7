// Binary-swap compositing (Ma et al. 1994): radix-k with every factor 2 — at each stage partners
// r and r xor 2^s split their region in two, exchange halves and composite in visibility order.
#include "render/compositing/compositing.h"

namespace amrcast::render::compositing {

Image binarySwap(Communicator& comm, CompositeInput& in) {
  int p2 = 1;
  while (p2 * 2 <= comm.size()) p2 *= 2;
  std::vector<int> radices;
  for (int left = p2; left > 1; left /= 2) radices.push_back(2);
  return radixExchange(comm, in, radices);
}

}  // namespace amrcast::render::compositing
