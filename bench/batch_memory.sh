#!/usr/bin/env bash
# Batch rendering keeps its memory flat: peak RSS of `--orbit 10` against `--orbit 360` at 256²
# on one dataset (every per-view buffer is reused; the images are written and dropped view by
# view). Usage: bench/batch_memory.sh BIN_DIR DATASET
set -euo pipefail
bin="$1" ds="$2"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
rss() {  # peak RSS in KiB of one batch of $1 views
  /usr/bin/time -f "%M" "$bin/amrcast-render" "$ds" --size 256x256 --orbit "$1" --force \
    -o "$out/v.exr" 2>&1 >/dev/null | tail -1
}
few=$(rss 10)
many=$(rss 360)
echo "peak RSS: --orbit 10 ${few} KiB, --orbit 360 ${many} KiB, difference $(( many - few )) KiB"
