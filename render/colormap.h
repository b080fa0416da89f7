// Named colour maps (the tables in render/colormaps/, from matplotlib, each naming its source)
// and the transfer function a user composes from a map, a range, a scale and an opacity shape
// (docs/rendering.md, "Colour").
#pragma once

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "render/transfer_function.h"

namespace amrcast::render {

// One embedded table: its name and its text (render/colormaps/NAME.txt).
struct ColormapTable {
  const char* name;
  const char* text;
};
const std::vector<ColormapTable>& colormapTables();  // generated at build time

struct Colormap {
  std::string name, source;
  std::vector<std::array<float, 3>> colors;  // sRGB display values, low end first
  // The colour at t ∈ [0, 1] (clamped), interpolated between entries.
  std::array<float, 3> at(double t) const;
};

// The map called `name`; throws UsageError listing the maps when there is none.
const Colormap& colormap(const std::string& name);
std::vector<std::string> colormapNames();

// What the command line asked for (amrcast-render --tf, --cmap, --opacity, --scale, --range).
struct TransferFunctionSpec {
  std::string tf;       // a preset, FILE or FILE:log; empty when not given
  std::string cmap;     // empty: none
  std::string opacity;  // ramp[:A] | flat:A | peaks:V1,V2,...[@WIDTH]; empty: none
  std::string scale = "linear";
  std::optional<std::pair<double, double>> range;  // in data units
};

// The transfer function of `spec` for variable `var` whose leaf cells span [cellMin, cellMax]:
// the map, preset and opacity shapes are placed on --range (default the cell range) in the
// chosen scale. Colours come from --cmap, else --tf (default the density preset); opacity from
// --opacity, else --tf when given, else a ramp. Throws UsageError naming the option.
TransferFunction buildTransferFunction(const TransferFunctionSpec& spec, const std::string& var,
                                       double cellMin, double cellMax);

}  // namespace amrcast::render
