#!/usr/bin/env bash
# A run in which one rank cannot read its data (one damaged brick of the .q8 cache, held by one
# rank) exits non-zero on all ranks within seconds, with one message naming the file; and a FLASH
# file given in place of a dataset folder under mpirun is refused the same way, with the reason,
# and so are an option without effect and a 2D dataset (a map); a batch view that cannot be
# written stops every rank.
# Usage: failure.sh BIN_DIR DATASET
set -euo pipefail
bin="$1" ds="$2"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp -r "$ds" "$work/ds"
# Damage the brick of the first visible leaf: set one byte above its stored maximum.
/usr/bin/python3 - "$work/ds/dens.q8" <<'PY'
import struct, sys
path = sys.argv[1]
b = bytearray(open(path, 'rb').read())
n = struct.unpack_from('<Q', b, 136)[0]
stride = struct.unpack_from('<Q', b, 232)[0]
for i in range(n):
    e = 256 + 40 * i
    kind, qmin, qmax = b[e + 4], b[e + 5], b[e + 6]
    if kind == 1 and qmax < 255 and qmax > 30:
        off = struct.unpack_from('<Q', b, e + 32)[0]
        b[off + 100] = 255
        print("damaged block", i + 1)
        break
open(path, 'wb').write(b)
PY
start=$(date +%s)
set +e
timeout 60 mpiexec --oversubscribe -np 4 "$bin/amrcast-render" "$work/ds" --size 64x64 -o "$work/x.exr" 2>"$work/err" >/dev/null
code=$?
set -e
elapsed=$(( $(date +%s) - start ))
cat "$work/err"
lines=$(grep -c "amrcast-render:" "$work/err" || true)
passed=0 failed=0
if [[ $code -ne 0 && $code -ne 124 && $elapsed -lt 20 ]] && grep -q "dens.q8: block .*brick bytes disagree" "$work/err" \
   && [[ $lines -eq 1 ]] && [[ ! -e "$work/x.exr" ]]; then
  passed=$((passed + 1))
else
  echo "FAIL damaged brick: exit code $code after ${elapsed}s, $lines message line(s)"
  failed=$((failed + 1))
fi
# refused WHAT MESSAGE ARG...: `mpiexec -np 2 amrcast-render ARG...` exits non-zero on every
# rank with one message line holding MESSAGE, and writes no image.
refused() {
  local what="$1" message="$2" code lines
  shift 2
  rm -f "$work/z.exr"
  set +e
  timeout 60 mpiexec --oversubscribe -np 2 "$bin/amrcast-render" "$@" --size 64x64 \
    -o "$work/z.exr" 2>"$work/err2" >/dev/null </dev/null
  code=$?
  set -e
  cat "$work/err2"
  lines=$(grep -c "amrcast-render:" "$work/err2" || true)
  if [[ $code -ne 0 && $code -ne 124 && $lines -eq 1 ]] && [[ ! -e "$work/z.exr" ]] \
     && grep -q -- "$message" "$work/err2"; then
    passed=$((passed + 1))
  else
    echo "FAIL $what: exit code $code, $lines message line(s)"
    failed=$((failed + 1))
  fi
}
plotfile="$(dirname "$ds")/bow"
refused "FLASH file under mpirun" "$plotfile: under mpirun, render a dataset folder" "$plotfile"
# Options without effect in the mode chosen.
refused "--compositor on the adaptive form" "--compositor: has no effect on the adaptive form" \
  "$ds" --compositor radix-k
refused "--subdomains on the adaptive form" "--subdomains: has no effect on the adaptive form" \
  "$ds" --subdomains equal
refused "--subdomains balanced with float data" \
  "--subdomains balanced: has no effect with float data" \
  "$ds" --form uniform --sampling uniform --data float --subdomains balanced
# A 2D dataset is a map, drawn in one process.
"$bin/amrcast-synth" sedov --dims 2 --levels 3 -q -o "$work/s2d"
"$bin/amrcast-convert" -q "$work/s2d" -o "$work/ds2d" --vars dens
refused "a 2D dataset under mpirun" "a 2D dataset: maps are drawn in one process, not under mpirun" \
  "$work/ds2d"
# A batch whose third view cannot be put in place (a folder in the way): the failed write stops
# every rank, with one message naming the file; the two views before it are written, nothing
# after it, and no timings.
mkdir -p "$work/batch/orbit-0002.exr"
set +e
timeout 60 mpiexec --oversubscribe -np 2 "$bin/amrcast-render" "$ds" --size 48x32 --orbit 5 \
  -o "$work/batch/orbit.exr" --timings "$work/batch/orbit.json" --force 2>"$work/err3" >/dev/null </dev/null
code=$?
set -e
cat "$work/err3"
lines=$(grep -c "amrcast-render:" "$work/err3" || true)
left="$(cd "$work/batch" && ls | tr '\n' ' ')"
if [[ $code -ne 0 && $code -ne 124 && $lines -eq 1 ]] \
   && grep -q "orbit-0002.exr: cannot rename the finished file into place" "$work/err3" \
   && [[ "$left" == "orbit-0000.exr orbit-0001.exr orbit-0002.exr " ]]; then
  passed=$((passed + 1))
else
  echo "FAIL a batch view that cannot be written: exit code $code, $lines message line(s), left: $left"
  failed=$((failed + 1))
fi
echo "$passed passed, $failed failed"
[[ $failed -eq 0 && $passed -eq 7 ]]
