// Building balanced AMR trees for synthetic datasets: 2:1-balanced refinement, refinement by a
// priority until a block budget, FLASH's depth-first block order, and fields from functions.
#pragma once

#include <functional>

#include "common/hierarchy.h"

namespace amrcast::synth {

// A hierarchy of root blocks only (all leaves), linked.
Hierarchy makeRoots(int dims, Box3 domain, Index3 rootBlocks, Index3 blockCells);

// Splits leaf b into its 2^dims children, first refining (recursively) every coarser leaf across
// a face, edge or corner that would otherwise break 2:1 balance. Keeps the hierarchy linked.
// Returns the number of blocks split.
int refineBalanced(Hierarchy& h, int b);

// The number of splits refineBalanced(h, b) would make, without changing h.
int refineCost(const Hierarchy& h, int b);

// Repeatedly splits the leaf of highest priority (priority(h, b) < 0: never) whose level is below
// maxLevel-1, as long as the total block count stays within maxBlocks. Stops when no candidate
// fits. Returns the number of splits.
using Priority = std::function<double(const Hierarchy&, int)>;
int refineByPriority(Hierarchy& h, const Priority& priority, int maxLevels, std::int64_t maxBlocks);

// Reorders blocks as PARAMESH does: roots x fastest, each followed depth-first by its subtree in
// child order. Relinks.
void sortDepthFirst(Hierarchy& h);

// Adds one variable whose cell values are f(cell centre), then parents get their children's
// average (as in FLASH files).
using Field = std::function<double(Vec3)>;
void addField(Hierarchy& h, const std::string& name, const Field& f);

}  // namespace amrcast::synth
