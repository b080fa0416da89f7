#!/usr/bin/env bash
# Short fuzz runs (libFuzzer, clang, ASan+UBSan) of every fuzz target, about a minute each.
# The committed corpus (tests/fuzz/corpus/<target>) seeds each run and is not modified; any
# crash is left in fuzz-artifacts/ — copy it into the corpus folder so that the regression test
# (FuzzRegression.*) keeps checking it, and fix the code.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
build="${AMRCAST_FUZZ_BUILD:-$root/build-fuzz}"
"$root/scripts/install-deps.sh"
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DAMRCAST_FUZZ=ON -DAMRCAST_SANITIZE=ON -DAMRCAST_BUILD_BENCH=OFF >/dev/null
fi
targets=(${AMRCAST_FUZZ_TARGETS:-q8 f32 manifest transfer_function camera block_table flash_reader})
cmake --build "$build" --parallel "$(nproc)" --target "${targets[@]/#/fuzz_}" >/dev/null
mkdir -p "$root/fuzz-artifacts"
status=0
for t in "${targets[@]}"; do
  work="$(mktemp -d)"
  cp "$root/tests/fuzz/corpus/$t/"* "$work/"
  if "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
       -artifact_prefix="$root/fuzz-artifacts/$t-" "$work" >"$root/fuzz-artifacts/$t.log" 2>&1; then
    echo "fuzz_$t: ${seconds}s, no finding: $(grep -E '^#[0-9]+.*DONE' "$root/fuzz-artifacts/$t.log" | tail -1)"
  else
    echo "fuzz_$t: FINDING — see fuzz-artifacts/$t.log"
    status=1
  fi
  rm -rf "$work"
done
exit $status
