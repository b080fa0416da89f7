#!/usr/bin/env bash
# The main job on the built-in example: set up and build, synthesize the paper's bow-shock
# dataset (361 blocks of 8^3 cells in 7 levels) and describe it.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AMRCAST_BUILD:-$root/build}"
out="${AMRCAST_OUT:-$root/out}"
"$root/scripts/build.sh" >/dev/null
mkdir -p "$out"
"$build/bin/amrcast-synth" bowshock -o "$out/bowshock_hdf5_plt_cnt_0000" --force
"$build/bin/amrcast-info" --check "$out/bowshock_hdf5_plt_cnt_0000"
