#!/usr/bin/env bash
# Example 3: the paper's comparison in miniature. The same data as a uniform mesh and as AMR
# blocks: storage, and the image of each against the reference renderer.
# Usage: examples/03-uniform-against-adaptive.sh [BIN_DIR] [OUT_DIR]
set -euo pipefail
bin="${1:-$(dirname "$0")/../build/bin}"
out="${2:-$(mktemp -d)}"
mkdir -p "$out"
"$bin/amrcast-synth" sedov -q -o "$out/sedov" --force
"$bin/amrcast-convert" -q "$out/sedov" -o "$out/ds" --vars dens --uniform --force
"$bin/amrcast-report" storage "$out/ds"
view=(--size 64x64 --force)
"$bin/amrcast-render" "$out/ds" --reference "${view[@]}" -o "$out/reference.exr"
"$bin/amrcast-render" "$out/ds" --form uniform --sampling uniform "${view[@]}" -o "$out/uniform.exr"
"$bin/amrcast-render" "$out/ds" "${view[@]}" -o "$out/adaptive.exr"
echo "uniform form, uniform sampling:   $("$bin/amrcast-report" compare "$out/reference.exr" "$out/uniform.exr")"
echo "adaptive form, adaptive sampling: $("$bin/amrcast-report" compare "$out/reference.exr" "$out/adaptive.exr")"
