// The uniform mesh (DESIGN §4): the conforming field resampled on the finest level's vertex
// lattice, (2^(L−1)·n·roots + 1) points per axis (513³ for the default bow shock).
#pragma once

#include <cstdint>
#include <functional>

#include "common/hierarchy.h"
#include "convert/vertex_field.h"

namespace amrcast::convert {

// Vertices per axis of the finest level's lattice (1 along z for a 2D hierarchy: one layer).
Index3 uniformLattice(const Hierarchy& h);
// Bytes that uniform resampling allocates: one byte per lattice point, plus four when float
// values are kept too (for a VDB export).
std::uint64_t uniformBytes(const Hierarchy& h, bool keepFloat);

// Calls `storeRow(first, values, count)` with runs of consecutive lattice points along x so that
// every point, index = (k·ny + j)·nx + i, is stored exactly once, with value = sampleField(h, f, p)
// — the leaf findLeaf() picks for p interpolates it, so the mesh is exactly the adaptive
// field's trilinear sampling. Runs in parallel over leaves: `storeRow` must accept concurrent
// calls (they never overlap). `progress(done, total)` may be null.
using RowSink = std::function<void(std::uint64_t first, const float* values, std::size_t count)>;
void resampleUniform(const Hierarchy& h, const VertexField& f, const RowSink& storeRow,
                     const std::function<void(std::size_t, std::size_t)>& progress = nullptr);

}  // namespace amrcast::convert
