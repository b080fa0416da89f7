#!/usr/bin/env bash
# The main job on the built-in example: set up and build, synthesize the paper's bow-shock
# dataset (361 blocks of 8^3 cells in 7 levels), describe it, convert it (with the 513^3
# uniform mesh of dens) and print the storage comparison.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AMRCAST_BUILD:-$root/build}"
out="${AMRCAST_OUT:-$root/out}"
"$root/scripts/build.sh" >/dev/null
mkdir -p "$out"
bin="$build/bin"
"$bin/amrcast-synth" bowshock -o "$out/bowshock_hdf5_plt_cnt_0000" --force
"$bin/amrcast-info" --check "$out/bowshock_hdf5_plt_cnt_0000"
echo
"$bin/amrcast-convert" "$out/bowshock_hdf5_plt_cnt_0000" -o "$out/bowshock" --uniform --uniform-vars dens --force
echo
"$bin/amrcast-report" storage "$out/bowshock" -o "$out/bowshock-storage.md" --csv "$out/bowshock-storage.csv"
