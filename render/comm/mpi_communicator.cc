// MPI behind the Communicator interface; see mpi_communicator.h.
#include "render/comm/mpi_communicator.h"

#include <mpi.h>

#include <chrono>
#include <list>

#include "common/error.h"

namespace amrcast::render {
namespace {

class MpiCommunicator : public Communicator {
 public:
  MpiCommunicator() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiCommunicator() override { flush(); }
  int rank() const override { return rank_; }
  int size() const override { return size_; }

  void send(int dest, int tag, Bytes data) override {
    if (data.size() > static_cast<std::size_t>(INT32_MAX)) throw Error("MPI: a message over 2 GiB");
    stats.bytesSent += data.size();
    stats.messagesSent++;
    pending_.push_back({std::move(data), MPI_REQUEST_NULL});
    Pending& p = pending_.back();
    MPI_Isend(p.data.data(), static_cast<int>(p.data.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD,
              &p.request);
    reap();
  }

  int recv(int source, int tag, Bytes* data) override {
    const auto t0 = std::chrono::steady_clock::now();
    MPI_Status st;
    MPI_Probe(source == kAnySource ? MPI_ANY_SOURCE : source, tag, MPI_COMM_WORLD, &st);
    stats.waitSeconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return receive(st, data);
  }

  bool tryRecv(int source, int tag, Bytes* data, int* from) override {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(source == kAnySource ? MPI_ANY_SOURCE : source, tag, MPI_COMM_WORLD, &flag, &st);
    if (!flag) return false;
    *from = receive(st, data);
    return true;
  }

  double allreduceMax(double v) override {
    double out = v;
    MPI_Allreduce(&v, &out, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return out;
  }

  std::uint64_t exscanSum(std::uint64_t v) override {
    std::uint64_t out = 0;
    MPI_Exscan(&v, &out, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
    return rank_ == 0 ? 0 : out;  // undefined on rank 0
  }

  // The gather of the sizes counts as waiting: the root waits there for the slowest rank (the
  // transfer after it, like a receive's, does not).
  Gathered gatherInPlace(const Bytes& mine, int root) override {
    int n = static_cast<int>(mine.size());
    std::vector<int> counts(static_cast<std::size_t>(size_)),
        displs(static_cast<std::size_t>(size_));
    const auto t0 = std::chrono::steady_clock::now();
    MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, root, MPI_COMM_WORLD);
    stats.waitSeconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Gathered out;
    if (rank_ == root) {
      long total = 0;
      for (int r = 0; r < size_; ++r) {
        displs[r] = static_cast<int>(total);
        out.offsets.push_back(static_cast<std::size_t>(total));
        total += counts[r];
      }
      if (total > INT32_MAX) throw Error("MPI: a gather over 2 GiB");
      out.offsets.push_back(static_cast<std::size_t>(total));
      out.all.resize(static_cast<std::size_t>(total));
    }
    MPI_Gatherv(mine.data(), n, MPI_BYTE, out.all.data(), counts.data(), displs.data(), MPI_BYTE,
                root, MPI_COMM_WORLD);
    return out;
  }

  void flush() override {
    for (Pending& p : pending_) MPI_Wait(&p.request, MPI_STATUS_IGNORE);
    pending_.clear();
  }

 private:
  struct Pending {
    Bytes data;
    MPI_Request request;
  };

  int receive(MPI_Status& st, Bytes* data) {
    int count = 0;
    MPI_Get_count(&st, MPI_BYTE, &count);
    data->resize(static_cast<std::size_t>(count));
    MPI_Recv(data->data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    stats.bytesReceived += static_cast<std::uint64_t>(count);
    stats.messagesReceived++;
    return st.MPI_SOURCE;
  }

  // Frees the buffers of completed sends.
  void reap() {
    for (auto it = pending_.begin(); it != pending_.end();) {
      int done = 0;
      MPI_Test(&it->request, &done, MPI_STATUS_IGNORE);
      it = done ? pending_.erase(it) : std::next(it);
    }
  }

  int rank_ = 0, size_ = 1;
  std::list<Pending> pending_;
};

}  // namespace

MpiSession::MpiSession(int* argc, char*** argv) {
  MPI_Init(argc, argv);
  world_ = std::make_unique<MpiCommunicator>();
}

MpiSession::~MpiSession() {
  world_.reset();
  MPI_Finalize();
}

Communicator& MpiSession::world() {
  return *world_;
}

void MpiSession::abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

}  // namespace amrcast::render
