#!/usr/bin/env bash
# Example 4: the MPI renderer on two ranks, with its per-rank table; the image equals the
# one-process image.
# Usage: examples/04-parallel-render.sh [BIN_DIR] [OUT_DIR]
set -euo pipefail
bin="${1:-$(dirname "$0")/../build/bin}"
out="${2:-$(mktemp -d)}"
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
"$bin/amrcast-synth" sedov -q -o "$out/sedov" --force
"$bin/amrcast-convert" -q "$out/sedov" -o "$out/ds" --vars dens --force
"$bin/amrcast-render" "$out/ds" --size 64x64 -o "$out/serial.exr" --force
mpiexec -np 2 --oversubscribe "$bin/amrcast-render" "$out/ds" --size 64x64 -o "$out/parallel.exr" --force
"$bin/amrcast-report" compare "$out/serial.exr" "$out/parallel.exr"
