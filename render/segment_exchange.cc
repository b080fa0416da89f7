// Segment exchange; see segment_exchange.h.
#include "render/segment_exchange.h"

#include <algorithm>
#include <chrono>
#include <cstring>

#include "common/error.h"
#include "common/name_table.h"
#include "render/over.h"

namespace amrcast::render {
namespace {
constexpr int kTile = 16;
}  // namespace

namespace {
constexpr NameTable<ImagePartition, 3> kPartitionNames{"--image-partition",
                                                       {{ImagePartition::kPixel, "pixel"},
                                                        {ImagePartition::kScanline, "scanline"},
                                                        {ImagePartition::kTile, "tile"}}};
}  // namespace

ImagePartition parseImagePartition(const std::string& name) {
  return kPartitionNames.parse(name);
}
const char* toString(ImagePartition p) {
  return kPartitionNames.name(p);
}

PixelMap::PixelMap(ImagePartition p, int width, int height, int ranks)
    : partition_(p),
      width_(width),
      height_(height),
      ranks_(ranks),
      byWidth_(width),
      byRanks_(ranks),
      tilesAcross_((width + kTile - 1) / kTile) {}

// Pixel partition: pixel mod P. Scanline: the row mod P. Tile: the kTile² tile holding the pixel,
// numbered row by row, mod P.
int PixelMap::owner(int pixel) const {
  auto mod = [&](int n) { return n - byRanks_.of(n) * ranks_; };
  switch (partition_) {
    case ImagePartition::kPixel:
      return mod(pixel);
    case ImagePartition::kScanline:
      return mod(byWidth_.of(pixel));
    case ImagePartition::kTile: {
      const int y = byWidth_.of(pixel), x = pixel - y * width_;
      return mod((y / kTile) * tilesAcross_ + x / kTile);
    }
  }
  return 0;
}

// The pixel's rank-th share: pixel / P; the owned rows packed together; the owned tiles packed
// together, each row by row.
std::size_t PixelMap::slot(int pixel) const {
  const int y = byWidth_.of(pixel), x = pixel - y * width_;
  switch (partition_) {
    case ImagePartition::kPixel:
      return static_cast<std::size_t>(byRanks_.of(pixel));
    case ImagePartition::kScanline:
      return static_cast<std::size_t>(byRanks_.of(y)) * static_cast<std::size_t>(width_) +
             static_cast<std::size_t>(x);
    case ImagePartition::kTile: {
      const int tile = (y / kTile) * tilesAcross_ + x / kTile;
      return static_cast<std::size_t>(byRanks_.of(tile)) * kTile * kTile +
             static_cast<std::size_t>((y % kTile) * kTile + x % kTile);
    }
  }
  return 0;
}

int pixelOwner(ImagePartition p, int pixel, int width, int height, int ranks) {
  return PixelMap(p, width, height, ranks).owner(pixel);
}

std::size_t pixelSlot(ImagePartition p, int pixel, int width, int height, int ranks) {
  return PixelMap(p, width, height, ranks).slot(pixel);
}

std::size_t ownedSlots(ImagePartition p, int width, int height, int ranks) {
  return PixelMap(p, width, height, ranks).ownedSlots();
}

std::size_t PixelMap::ownedSlots() const {
  const auto P = static_cast<std::size_t>(ranks_), W = static_cast<std::size_t>(width_),
             H = static_cast<std::size_t>(height_);
  switch (partition_) {
    case ImagePartition::kPixel:
      return (W * H + P - 1) / P;
    case ImagePartition::kScanline:
      return (H + P - 1) / P * W;
    case ImagePartition::kTile: {
      const std::size_t tiles = ((W + kTile - 1) / kTile) * ((H + kTile - 1) / kTile);
      return (tiles + P - 1) / P * kTile * kTile;
    }
  }
  return 0;
}

SegmentExchange::SegmentExchange(Communicator& comm, ImagePartition partition, int width,
                                 int height, std::size_t bufferBytes)
    : comm_(comm),
      partition_(partition),
      width_(width),
      height_(height),
      map_(partition, width, height, comm.size()),
      bufferBytes_(bufferBytes),
      out_(static_cast<std::size_t>(comm.size())),
      filled_(static_cast<std::size_t>(comm.size()), 0) {}

void SegmentExchange::append(int pixel, const RaySegment& s) {
  if (mine_.empty() || mine_.back().size() == kChunk) mine_.emplace_back().reserve(kChunk);
  mine_.back().emplace_back(pixel, s);
  ++mineCount_;
}

void SegmentExchange::add(const Record* records, std::size_t n) {
  produced_ += n;
  const int me = comm_.rank();
  for (const Record* r = records; r != records + n; ++r) {
    const int pixel = r->first;
    const RaySegment& s = r->second;
    const int dest = map_.owner(pixel);
    if (dest == me) {
      append(pixel, s);
      continue;
    }
    Bytes& b = out_[static_cast<std::size_t>(dest)];
    std::size_t& filled = filled_[static_cast<std::size_t>(dest)];
    // A buffer is sized once (growing it from empty copied each buffer about twice) and a
    // record copied into it at its end (an insert went byte by byte: Bytes has its own
    // allocator, so the library does not use memcpy).
    if (b.empty()) b.resize(std::max(bufferBytes_, kRecord));
    const std::int32_t p = pixel;
    std::uint8_t* record = b.data() + filled;
    std::memcpy(record, &p, 4);
    std::memcpy(record + 4, &s.depth, 8);
    std::memcpy(record + 12, s.rgba, 16);
    filled += kRecord;
    if (filled + kRecord > bufferBytes_) sendBuffer(dest);
  }
}

void SegmentExchange::sendBuffer(int dest) {
  Bytes& b = out_[static_cast<std::size_t>(dest)];
  std::size_t& n = filled_[static_cast<std::size_t>(dest)];
  if (n == 0) return;
  b.resize(n);
  comm_.send(dest, kTag, std::move(b));
  b = Bytes();
  n = 0;
}

void SegmentExchange::receive(const Bytes& b) {
  if (b.size() % kRecord != 0) throw Error("segment exchange: a message of the wrong size");
  for (const std::uint8_t* r = b.data(); r != b.data() + b.size(); r += kRecord) {
    std::int32_t pixel;
    std::memcpy(&pixel, r, 4);
    if (pixel < 0 || pixel >= width_ * height_)
      throw Error("segment exchange: a segment for pixel " + std::to_string(pixel) +
                  ", outside the " + std::to_string(width_) + "x" + std::to_string(height_) +
                  " image");
    if (map_.owner(pixel) != comm_.rank())
      throw Error("segment exchange: a segment for pixel " + std::to_string(pixel) +
                  ", which rank " + std::to_string(comm_.rank()) + " does not own");
    RaySegment s;
    std::memcpy(&s.depth, r + 4, 8);
    std::memcpy(s.rgba, r + 12, 16);
    append(pixel, s);
  }
}

// Segment buffers are never empty, so an empty message on the same tag means "done"; per
// (source, tag) messages arrive in order, so a rank's segments always precede its "done".
void SegmentExchange::poll() {
  Bytes b;
  int from = -1;
  while (comm_.tryRecv(kAnySource, kTag, &b, &from)) {
    if (b.empty()) {
      ++doneFrom_;
    } else {
      receive(b);
    }
  }
}

void SegmentExchange::finish() {
  const int P = comm_.size();
  for (int d = 0; d < P; ++d) {
    if (d != comm_.rank()) sendBuffer(d);
  }
  for (int d = 0; d < P; ++d) {
    if (d != comm_.rank()) comm_.send(d, kTag, Bytes());
  }
  while (doneFrom_ < P - 1) {
    Bytes b;
    comm_.recv(kAnySource, kTag, &b);
    if (b.empty()) {
      ++doneFrom_;
    } else {
      receive(b);
    }
  }
}

// The records by pixel, and by depth within a pixel, ties in arrival order (what a stable sort by
// (pixel, depth) gives): counted into place by pixel (by its slot among the pixels this rank
// owns: the tables were the whole image's on every rank), then each pixel's few segments, which
// mostly arrive front to back already, sorted by insertion.
SegmentExchange::Records SegmentExchange::sortedByPixelAndDepth() {
  using Index =
      std::vector<std::size_t, LargeBufferAllocator<std::size_t>>;  // 2 MiB at 512², P = 1
  auto slot = [&](const Record& r) { return map_.slot(r.first); };
  Index start(map_.ownedSlots() + 1, 0);
  for (const Chunk& c : mine_) {
    for (const Record& r : c) ++start[slot(r) + 1];
  }
  for (std::size_t p = 1; p < start.size(); ++p) start[p] += start[p - 1];
  Records out(mineCount_);
  Index next(start.begin(), start.end() - 1);
  for (const Chunk& c : mine_) {
    for (const Record& r : c) out[next[slot(r)]++] = r;
  }
  mine_.clear();
  mineCount_ = 0;
  const auto byDepth = [](const Record& a, const Record& b) {
    return a.second.depth < b.second.depth;
  };
  for (std::size_t p = 0; p + 1 < start.size(); ++p) {
    if (start[p + 1] - start[p] > 16) {  // many ranks' streams interleaved: no quadratic case
      std::stable_sort(out.begin() + static_cast<std::ptrdiff_t>(start[p]),
                       out.begin() + static_cast<std::ptrdiff_t>(start[p + 1]), byDepth);
      continue;
    }
    for (std::size_t i = start[p] + 1; i < start[p + 1]; ++i) {
      const Record r = out[i];
      std::size_t j = i;
      for (; j > start[p] && out[j - 1].second.depth > r.second.depth; --j) out[j] = out[j - 1];
      out[j] = r;
    }
  }
  return out;
}

Image SegmentExchange::composite(double earlyTermination) {
  const auto t0 = std::chrono::steady_clock::now();
  const Records sorted = sortedByPixelAndDepth();
  // Rank 0 writes its own pixels into the image; the others send theirs (pixel, RGBA).
  const bool root = comm_.rank() == 0;
  Image img = root ? Image(width_, height_) : Image();
  // Other ranks' pixels as records copied whole (a put per value took 2.8 ms of rank 1's 6 ms at
  // P = 2 on the bow shock): at most one per segment, trimmed at the end.
  Bytes px(root ? 0 : sorted.size() * sizeof(PixelRecord));
  std::size_t pixels = 0;
  for (std::size_t i = 0; i < sorted.size();) {
    const int pixel = sorted[i].first;
    double acc[4] = {0, 0, 0, 0};
    bool done = false;
    for (; i < sorted.size() && sorted[i].first == pixel; ++i) {
      if (done) continue;
      over(acc, sorted[i].second.rgba, acc);
      done = earlyTermination < 1 && acc[3] >= earlyTermination;
    }
    if (root) {
      float* d = img.rgba.data() + static_cast<std::size_t>(pixel) * 4;
      for (int c = 0; c < 4; ++c) d[c] = static_cast<float>(acc[c]);
      continue;
    }
    const PixelRecord rec{pixel,
                          {static_cast<float>(acc[0]), static_cast<float>(acc[1]),
                           static_cast<float>(acc[2]), static_cast<float>(acc[3])}};
    std::memcpy(px.data() + pixels++ * sizeof(PixelRecord), &rec, sizeof rec);
  }
  px.resize(pixels * sizeof(PixelRecord));
  compositeSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Gathered all = comm_.gatherInPlace(px, 0);
  if (!root) return {};
  for (int rank = 0; rank < all.ranks(); ++rank) {
    if (all.size(rank) % sizeof(PixelRecord) != 0)
      throw Error("segment exchange: a message of composited pixels has the wrong size");
    for (std::size_t pos = 0; pos < all.size(rank); pos += sizeof(PixelRecord)) {
      PixelRecord rec;
      std::memcpy(&rec, all.data(rank) + pos, sizeof rec);
      if (rec.pixel < 0 || rec.pixel >= width_ * height_)
        throw Error("segment exchange: a composited pixel " + std::to_string(rec.pixel) +
                    " outside the image");
      std::memcpy(img.rgba.data() + static_cast<std::size_t>(rec.pixel) * 4, rec.rgba,
                  sizeof rec.rgba);
    }
  }
  return img;
}

}  // namespace amrcast::render
