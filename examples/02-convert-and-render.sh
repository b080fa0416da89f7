#!/usr/bin/env bash
# Example 2: convert a FLASH file into a dataset folder and volume-render its adaptive form.
# Usage: examples/02-convert-and-render.sh [BIN_DIR] [OUT_DIR]
set -euo pipefail
bin="${1:-$(dirname "$0")/../build/bin}"
out="${2:-$(mktemp -d)}"
mkdir -p "$out"
"$bin/amrcast-synth" sedov -q -o "$out/sedov" --force
"$bin/amrcast-convert" -q "$out/sedov" -o "$out/sedov-ds" --vars dens --force
"$bin/amrcast-info" "$out/sedov-ds"
"$bin/amrcast-render" "$out/sedov-ds" --size 96x96 -o "$out/sedov.exr" --png "$out/sedov.png" \
  --timings "$out/sedov.json" --force
echo "wrote $out/sedov.exr, $out/sedov.png and $out/sedov.json"
