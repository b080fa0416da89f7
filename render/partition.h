// Data distribution (DESIGN §6): the k-d partition of the uniform mesh into P subdomains of equal
// cell counts or equal costs, with its visibility order for a view, and the distributions of
// AMR leaf blocks.
#pragma once

#include <string>
#include <vector>

#include "common/geometry.h"
#include "render/camera.h"

namespace amrcast::render {

// The tree is built so that binary-swap and radix-k pair siblings: ranks 0..p2−1 (p2 the
// largest power of two ≤ P) are the leaves of a balanced binary tree over index halves, and
// for i < P − p2 the leaf i is split once more between ranks i and p2 + i (folded first).
struct KdPartition {
  struct Node {
    int axis = -1;     // split axis; -1 for a leaf
    double split = 0;  // world coordinate of the split plane
    int lower = -1, upper = -1;
    int rank = -1;  // leaf
  };
  int ranks = 1, p2 = 1;
  std::vector<Index3> cellLo, cellHi;  // per rank: finest-lattice cells [lo, hi)
  std::vector<Box3> box;               // per rank, world
  std::vector<Node> nodes;
  int root = 0;
  // position[rank]: 0 for the subdomain nearest the camera, increasing away from it.
  std::vector<int> visibility(const Camera& camera) const;
};

// Subdomains of equal cell counts; or, given a cost per cell (i fastest, ≥ 0; the uniform form's
// tiles: 1 where the transfer function and view show the tile, else 0), of nearly equal costs
// where planes between cells allow it.
KdPartition partitionLattice(Index3 cells, const Box3& domain, int ranks,
                             const std::vector<double>& cellCost = {});

// The uniform form's k-d subdomains: of nearly equal numbers of the tiles the transfer function
// and views show (the default), or of equal cells (the paper's).
enum class Subdomains { kBalanced, kEqual };
Subdomains parseSubdomains(const std::string& name);
const char* toString(Subdomains s);

enum class Distribution { kRoundRobin, kMorton, kCost };
Distribution parseDistribution(const std::string& name);
const char* toString(Distribution d);

struct BlockInfo {
  Index3 coord;
  int level = 0;
  Box3 box;
};
// owner[i] for each block i (only the sampled ones matter): round-robin in table order,
// contiguous ranges of the Morton order (at the finest level's lattice), or contiguous Morton
// ranges balanced by the estimated cost (projected area × samples along the view).
std::vector<int> distributeBlocks(const std::vector<BlockInfo>& blocks,
                                  const std::vector<bool>& sampled, int ranks, Distribution d,
                                  const Camera& camera, int levels);

}  // namespace amrcast::render
