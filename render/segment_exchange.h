// Buffered asynchronous direct-send of ray segments (DESIGN §6, paper §5): pixels are owned by
// ranks (pixel, scanline or tile interleaving); a rank buffers the segments it produces per
// destination and sends a buffer when it fills (0 bytes: one message per segment, the naive
// baseline), receives others' segments while it renders, ends with one "done" message to every
// rank instead of a barrier, and composites the segments of the pixels it owns by depth.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/image.h"
#include "render/comm/communicator.h"
#include "render/raycaster.h"

namespace amrcast::render {

enum class ImagePartition { kPixel, kScanline, kTile };
ImagePartition parseImagePartition(const std::string& name);
const char* toString(ImagePartition p);

// Which rank owns each pixel of a width × height image (pixel = y·width + x), and the pixels a
// rank owns numbered densely: slot() of an owned pixel lies in [0, ownedSlots()), and distinct
// owned pixels have distinct slots. A rank's compositing indexes its pixels by slot, so that its
// tables hold about width·height / ranks entries, not the image's.
// The exchange asks both for every segment it hands over or takes in, so the divisions by the
// width and by the rank count are made by reciprocal: a hardware division takes tens of cycles,
// and four per segment were most of the hand-over's cost.
class PixelMap {
 public:
  PixelMap(ImagePartition p, int width, int height, int ranks);
  int owner(int pixel) const;
  std::size_t slot(int pixel) const;
  std::size_t ownedSlots() const;

  // n / d for 0 <= n < 2^31 and d >= 1: n times the rounded reciprocal, truncated, then raised
  // by one where that fell short. It falls short only where n / d is whole (49 / 49 gives
  // 0.99999999999999989): the product's error, below 2^-21 / d, is less than the distance 1 / d
  // from any other n / d to the next whole number, so the guess is never too large.
  class Divisor {
   public:
    explicit Divisor(int d) : d_(d), inverse_(1.0 / d) {}
    int of(int n) const {
      auto q = static_cast<std::int64_t>(n * inverse_);
      if ((q + 1) * d_ <= n) ++q;
      return static_cast<int>(q);
    }

   private:
    std::int64_t d_;
    double inverse_;
  };

 private:
  ImagePartition partition_;
  int width_, height_, ranks_;
  Divisor byWidth_, byRanks_;
  int tilesAcross_;
};
int pixelOwner(ImagePartition p, int pixel, int width, int height, int ranks);
std::size_t pixelSlot(ImagePartition p, int pixel, int width, int height, int ranks);
std::size_t ownedSlots(ImagePartition p, int width, int height, int ranks);

class SegmentExchange {
 public:
  SegmentExchange(Communicator& comm, ImagePartition partition, int width, int height,
                  std::size_t bufferBytes);
  void add(int pixel, const RaySegment& s) {
    const Record r{pixel, s};
    add(&r, 1);
  }
  // Hands over n segments at once (castBlocks's batch of a tile).
  void add(const SegmentRecord* records, std::size_t n);
  void poll();  // takes in whatever has arrived
  // Flushes, says "done" to every rank, and receives until every rank has said so.
  void finish();
  // The owned pixels composited front to back (stable by depth), gathered on rank 0. A pixel
  // takes no further segment once its opacity reaches earlyTermination (< 1), as in the
  // one-process renderer.
  Image composite(double earlyTermination);
  std::uint64_t produced() const { return produced_; }
  double compositeSeconds() const { return compositeSeconds_; }
  static constexpr std::size_t kRecord = 4 + 8 + 16;  // bytes per segment: pixel, depth, RGBA
  static constexpr int kTag = 200;  // the segments' messages (an empty one: "done")

 private:
  using Record = SegmentRecord;  // pixel, segment
  struct PixelRecord {           // a composited pixel on its way to rank 0
    std::int32_t pixel;
    float rgba[4];
  };
  static_assert(sizeof(PixelRecord) == 20, "sent as 20 bytes");
  using Records = SegmentRecords;
  void append(int pixel, const RaySegment& s);
  Records sortedByPixelAndDepth();
  void sendBuffer(int dest);
  void receive(const Bytes& b);

  Communicator& comm_;
  ImagePartition partition_;
  int width_, height_;
  PixelMap map_;
  std::size_t bufferBytes_;
  std::vector<Bytes> out_;           // per destination: a buffer, sized once
  std::vector<std::size_t> filled_;  // and the bytes of it filled
  // The segments of pixels this rank owns, in arrival order, in chunks of kChunk records that
  // are never moved (a growing vector copied them at every doubling) and sit in huge pages (a
  // 4 KiB page fault costs about 10 µs on the development VM: 184 k segments took 15 ms).
  using Chunk = Records;
  static constexpr std::size_t kChunk = (std::size_t{2} << 20) / sizeof(Record);
  std::vector<Chunk> mine_;
  std::size_t mineCount_ = 0;
  std::uint64_t produced_ = 0;
  int doneFrom_ = 0;
  double compositeSeconds_ = 0;
};

}  // namespace amrcast::render
