#!/usr/bin/env bash
# Example 1: what a FLASH file holds, and whether it is valid.
# Writes a small synthetic Sedov blast (a FLASH 4 plot file), then describes and checks it.
# Usage: examples/01-describe-a-flash-file.sh [BIN_DIR] [OUT_DIR]
set -euo pipefail
bin="${1:-$(dirname "$0")/../build/bin}"
out="${2:-$(mktemp -d)}"
mkdir -p "$out"
"$bin/amrcast-synth" sedov -q -o "$out/sedov_hdf5_plt_cnt_0000" --force
"$bin/amrcast-info" "$out/sedov_hdf5_plt_cnt_0000"
"$bin/amrcast-info" --check "$out/sedov_hdf5_plt_cnt_0000"
