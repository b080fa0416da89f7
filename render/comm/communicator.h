// The one small interface MPI hides behind (DESIGN §6, STYLE: IceT's communicator table): point
// to point messages of bytes, a max-reduction, and gathers. MPI is one implementation
// (mpi_communicator.h); threads with mailboxes the other (runInProcess), so that every
// compositing strategy is tested in one process.
#pragma once

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/large_buffer.h"

namespace amrcast::render {

// Messages of up to megabytes (image pieces, segment batches, gathers): large ones in huge pages,
// whose first touch costs a fraction of 4 KiB pages' faults (large_buffer.h).
using Bytes = std::vector<std::uint8_t, LargeValueAllocator<std::uint8_t>>;
constexpr int kAnySource = -1;

struct CommStats {
  std::uint64_t bytesSent = 0, bytesReceived = 0, messagesSent = 0, messagesReceived = 0;
  double waitSeconds = 0;  // blocked in receives, and in gathers until every rank is there
};

// Every rank's bytes end to end, as a gather delivers them to its root: rank r's are
// [offsets[r], offsets[r + 1]) of `all`.
struct Gathered {
  Bytes all;
  std::vector<std::size_t> offsets;  // one per rank, and the end
  int ranks() const { return offsets.empty() ? 0 : static_cast<int>(offsets.size()) - 1; }
  const std::uint8_t* data(int r) const {
    return all.data() + offsets[static_cast<std::size_t>(r)];
  }
  std::size_t size(int r) const {
    return offsets[static_cast<std::size_t>(r) + 1] - offsets[static_cast<std::size_t>(r)];
  }
};

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Non-blocking: the message is taken over and delivered in order per (source, tag).
  virtual void send(int dest, int tag, Bytes data) = 0;
  // Blocking; source may be kAnySource. Returns the source.
  virtual int recv(int source, int tag, Bytes* data) = 0;
  // Non-blocking: false if nothing from `source` with `tag` is waiting.
  virtual bool tryRecv(int source, int tag, Bytes* data, int* from) = 0;
  virtual double allreduceMax(double value) = 0;
  // The sum of `value` over the ranks below this one (MPI_Exscan; 0 on rank 0).
  virtual std::uint64_t exscanSum(std::uint64_t value) = 0;
  // Every rank's bytes on `root` in one buffer, as they arrive (empty elsewhere): for the
  // image's pieces, which a buffer per rank would copy once more.
  virtual Gathered gatherInPlace(const Bytes& mine, int root) = 0;
  // The same, a buffer per rank (small gathers: messages, summaries).
  std::vector<Bytes> gather(const Bytes& mine, int root) {
    const Gathered g = gatherInPlace(mine, root);
    std::vector<Bytes> out;
    for (int r = 0; r < g.ranks(); ++r) out.emplace_back(g.data(r), g.data(r) + g.size(r));
    return out;
  }
  // Completes outstanding sends.
  virtual void flush() {}
  CommStats stats;
};

// Runs fn on `size` threads, each with its own in-process communicator. An exception on any
// rank is rethrown (the first one) after every thread ended; receives never wait forever for a
// rank that failed.
void runInProcess(int size, const std::function<void(Communicator&)>& fn);

// Serialization helpers for messages.
template <typename T>
void put(Bytes& b, const T& v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  b.insert(b.end(), p, p + sizeof(T));
}
template <typename T>
T take(const Bytes& b, std::size_t* pos) {
  T v{};
  if (*pos + sizeof(T) <= b.size())
    std::copy(b.begin() + *pos, b.begin() + *pos + sizeof(T), reinterpret_cast<std::uint8_t*>(&v));
  *pos += sizeof(T);
  return v;
}

}  // namespace amrcast::render

namespace amrcast::render {

// A failure every rank agreed on; what() is the failing rank's message on rank 0.
class AgreedFailure : public Error {
 public:
  AgreedFailure(const std::string& what, bool reporter) : Error(what), reporter_(reporter) {}
  bool reporter() const { return reporter_; }  // the rank that should print it (rank 0)

 private:
  bool reporter_;
};

// Collective: every rank passes its error ("" for none). If any rank failed, every rank throws
// AgreedFailure carrying (on rank 0) the message of the lowest failing rank — so that a failure
// on one rank never leaves the others waiting in a collective.
void agree(Communicator& comm, const std::string& error);

}  // namespace amrcast::render
