// Threads with mailboxes: the in-process Communicator; see communicator.h.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "common/error.h"
#include "render/comm/communicator.h"

namespace amrcast::render {
namespace {

struct Message {
  int source, tag;
  Bytes data;
};

struct World {
  explicit World(int n) : boxes(n), reduce(n), sums(n), gatherSlots(n) {}
  struct Box {
    std::mutex m;
    std::condition_variable cv;
    std::deque<Message> q;
  };
  std::vector<Box> boxes;
  std::mutex m;
  std::condition_variable cv;
  bool failed = false;
  // Collective state: generation-counted so that repeated collectives do not mix.
  std::vector<double> reduce;
  std::vector<std::uint64_t> sums;
  std::vector<Bytes> gatherSlots;
  int arrived = 0;
  long generation = 0;

  void fail() {
    {
      std::lock_guard<std::mutex> l(m);
      failed = true;
    }
    cv.notify_all();
    for (Box& b : boxes) {
      std::lock_guard<std::mutex> l(b.m);
      b.cv.notify_all();
    }
  }
  void checkFailed() {
    if (failed) throw Error("another rank failed");
  }
  // All ranks arrive; the last one runs `last` under the lock.
  template <typename F>
  void collective(F&& last) {
    std::unique_lock<std::mutex> l(m);
    const long gen = generation;
    if (++arrived == static_cast<int>(boxes.size())) {
      last();
      arrived = 0;
      ++generation;
      cv.notify_all();
      return;
    }
    cv.wait(l, [&] { return generation != gen || failed; });
    if (generation == gen) throw Error("another rank failed");
  }
};

class InProcess : public Communicator {
 public:
  InProcess(World& w, int rank) : w_(w), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return static_cast<int>(w_.boxes.size()); }

  void send(int dest, int tag, Bytes data) override {
    stats.bytesSent += data.size();
    stats.messagesSent++;
    World::Box& b = w_.boxes.at(static_cast<std::size_t>(dest));
    {
      std::lock_guard<std::mutex> l(b.m);
      b.q.push_back({rank_, tag, std::move(data)});
    }
    b.cv.notify_all();
  }

  bool take(int source, int tag, Bytes* data, int* from) {
    World::Box& b = w_.boxes[static_cast<std::size_t>(rank_)];
    for (auto it = b.q.begin(); it != b.q.end(); ++it) {
      if (it->tag == tag && (source == kAnySource || it->source == source)) {
        *data = std::move(it->data);
        *from = it->source;
        b.q.erase(it);
        stats.bytesReceived += data->size();
        stats.messagesReceived++;
        return true;
      }
    }
    return false;
  }

  int recv(int source, int tag, Bytes* data) override {
    const auto t0 = std::chrono::steady_clock::now();
    World::Box& b = w_.boxes[static_cast<std::size_t>(rank_)];
    std::unique_lock<std::mutex> l(b.m);
    int from = -1;
    b.cv.wait(l, [&] { return take(source, tag, data, &from) || w_.failed; });
    stats.waitSeconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (from < 0) throw Error("another rank failed");
    return from;
  }

  bool tryRecv(int source, int tag, Bytes* data, int* from) override {
    World::Box& b = w_.boxes[static_cast<std::size_t>(rank_)];
    std::lock_guard<std::mutex> l(b.m);
    return take(source, tag, data, from);
  }

  double allreduceMax(double v) override {
    double out = 0;
    w_.reduce[static_cast<std::size_t>(rank_)] = v;
    w_.collective([&] {
      double m = w_.reduce[0];
      for (double x : w_.reduce) m = std::max(m, x);
      for (double& x : w_.reduce) x = m;
    });
    out = w_.reduce[static_cast<std::size_t>(rank_)];
    // A second collective so nobody overwrites reduce[] before all have read it.
    w_.collective([] {});
    return out;
  }

  std::uint64_t exscanSum(std::uint64_t v) override {
    w_.sums[static_cast<std::size_t>(rank_)] = v;
    w_.collective([] {});
    std::uint64_t below = 0;
    for (int r = 0; r < rank_; ++r) below += w_.sums[static_cast<std::size_t>(r)];
    w_.collective([] {});  // nobody overwrites sums[] before all have read it
    return below;
  }

  Gathered gatherInPlace(const Bytes& mine, int root) override {
    w_.gatherSlots[static_cast<std::size_t>(rank_)] = mine;
    Gathered out;
    w_.collective([] {});
    if (rank_ == root) {
      out.offsets.push_back(0);
      for (const Bytes& b : w_.gatherSlots) {
        out.all.insert(out.all.end(), b.begin(), b.end());
        out.offsets.push_back(out.all.size());
      }
    }
    w_.collective([] {});
    return out;
  }

 private:
  World& w_;
  int rank_;
};

}  // namespace

void runInProcess(int size, const std::function<void(Communicator&)>& fn) {
  World world(size);
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(size));
  std::vector<std::thread> threads;
  for (int r = 0; r < size; ++r) {
    threads.emplace_back([&, r] {
      InProcess comm(world, r);
      try {
        fn(comm);
      } catch (...) {
        errors[static_cast<std::size_t>(r)] = std::current_exception();
        world.fail();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  // The first failure that is not just another rank's failure.
  std::exception_ptr first;
  for (auto& e : errors) {
    if (!e) continue;
    try {
      std::rethrow_exception(e);
    } catch (const Error& x) {
      if (std::string(x.what()) != "another rank failed") {
        first = e;
        break;
      }
      if (!first) first = e;
    } catch (...) {
      first = e;
      break;
    }
  }
  if (first) std::rethrow_exception(first);
}

}  // namespace amrcast::render
