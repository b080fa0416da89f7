// The synthetic FLASH datasets amrcast-synth writes: the paper's bow shock, a Sedov blast
// wave, an analytic slab and seeded random balanced trees.
#pragma once

#include <cstdint>
#include <string>

#include "common/hierarchy.h"

namespace amrcast::synth {

struct BowShockOptions {
  int dims = 3;               // 2: the shock's cross-section z = 0 (blocks one cell deep)
  int levels = 7;             // refinement levels, root included
  std::int64_t blocks = 361;  // exact block count, parents included (1 + 2^dims × refinements)
  Index3 blockCells{8, 8, 8};
  std::uint64_t seed = 0;  // 0: the smooth reference shock; otherwise a rippled one
};
// A solar-wind bow shock ahead of a blunt body: eight MHD variables
// (dens pres velx vely velz magx magy magz), density jumping about 4× across the shock, refined
// nose first along the shock until exactly `blocks` blocks in exactly `levels` levels.
Hierarchy bowShock(const BowShockOptions& o);

// How large a grown tree may become: dimensionality, levels (root included), a block budget and
// the block size.
struct TreeShape {
  int dims = 3;
  int levels = 4;
  std::int64_t maxBlocks = 600;
  Index3 blockCells{8, 8, 8};
};

struct SedovOptions : TreeShape {
  SedovOptions() {
    levels = 5;
    maxBlocks = 5000;
  }
  double shellRadius = 0.35;
  double shellStrength = 1;  // scales the shell's density and pressure excess
};
// A spherical blast wave: a dense thin shell around a hot rarefied interior; dens pres temp.
Hierarchy sedov(const SedovOptions& o);

struct SlabOptions {
  int levels = 1;  // >1 refines the blocks along the slab's faces
  Index3 blockCells{8, 8, 8};
  double inside = 1.0, outside = 0.0;
  Box3 slab{{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}};  // inside the domain [-1, 1]^3
};
// A constant-density box inside a constant background: exact answers for rendering tests.
Hierarchy slab(const SlabOptions& o);

struct RandomOptions : TreeShape {
  Index3 rootBlocks{1, 1, 1};
  std::uint64_t seed = 1;
};
// A seeded random 2:1-balanced tree with smooth random fields dens and pres.
Hierarchy randomTree(const RandomOptions& o);

}  // namespace amrcast::synth
