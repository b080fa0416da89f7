#!/usr/bin/env bash
# A run in which one rank cannot read its data (one damaged brick of the .q8 cache, held by one
# rank) exits non-zero on all ranks within seconds, with one message naming the file; and a FLASH
# file given in place of a dataset folder under mpirun is refused the same way, with the reason,
# and so are an option without effect and a 2D dataset (a map).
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
plotfile="$(dirname "$ds")/bow"
set +e
timeout 60 mpiexec --oversubscribe -np 2 "$bin/amrcast-render" "$plotfile" --size 64x64 -o "$work/y.exr" \
  2>"$work/err2" >/dev/null </dev/null
code=$?
set -e
cat "$work/err2"
lines=$(grep -c "amrcast-render:" "$work/err2" || true)
if [[ $code -ne 0 && $code -ne 124 && $lines -eq 1 ]] && [[ ! -e "$work/y.exr" ]] \
   && grep -q "$plotfile: under mpirun, render a dataset folder" "$work/err2"; then
  passed=$((passed + 1))
else
  echo "FAIL FLASH file under mpirun: exit code $code, $lines message line(s)"
  failed=$((failed + 1))
fi
# An option without effect in the mode chosen: refused by every rank, one message.
set +e
timeout 60 mpiexec --oversubscribe -np 2 "$bin/amrcast-render" "$ds" --compositor radix-k \
  --size 64x64 -o "$work/z.exr" 2>"$work/err3" >/dev/null </dev/null
code=$?
set -e
cat "$work/err3"
lines=$(grep -c "amrcast-render:" "$work/err3" || true)
if [[ $code -ne 0 && $code -ne 124 && $lines -eq 1 ]] && [[ ! -e "$work/z.exr" ]] \
   && grep -q -- "--compositor: has no effect on the adaptive form" "$work/err3"; then
  passed=$((passed + 1))
else
  echo "FAIL --compositor on the adaptive form: exit code $code, $lines message line(s)"
  failed=$((failed + 1))
fi
set +e
timeout 60 mpiexec --oversubscribe -np 2 "$bin/amrcast-render" "$ds" --subdomains equal \
  --size 64x64 -o "$work/z.exr" 2>"$work/err5" >/dev/null </dev/null
code=$?
set -e
cat "$work/err5"
lines=$(grep -c "amrcast-render:" "$work/err5" || true)
if [[ $code -ne 0 && $code -ne 124 && $lines -eq 1 ]] && [[ ! -e "$work/z.exr" ]] \
   && grep -q -- "--subdomains: has no effect on the adaptive form" "$work/err5"; then
  passed=$((passed + 1))
else
  echo "FAIL --subdomains on the adaptive form: exit code $code, $lines message line(s)"
  failed=$((failed + 1))
fi
set +e
timeout 60 mpiexec --oversubscribe -np 2 "$bin/amrcast-render" "$ds" --form uniform --sampling uniform \
  --data float --subdomains balanced --size 64x64 -o "$work/z.exr" 2>"$work/err6" >/dev/null </dev/null
code=$?
set -e
cat "$work/err6"
lines=$(grep -c "amrcast-render:" "$work/err6" || true)
if [[ $code -ne 0 && $code -ne 124 && $lines -eq 1 ]] && [[ ! -e "$work/z.exr" ]] \
   && grep -q -- "--subdomains balanced: has no effect with float data" "$work/err6"; then
  passed=$((passed + 1))
else
  echo "FAIL --subdomains balanced with float data: exit code $code, $lines message line(s)"
  failed=$((failed + 1))
fi
# A 2D dataset is a map, drawn in one process: refused by every rank, one message.
"$bin/amrcast-synth" sedov --dims 2 --levels 3 -q -o "$work/s2d"
"$bin/amrcast-convert" -q "$work/s2d" -o "$work/ds2d" --vars dens
set +e
timeout 60 mpiexec --oversubscribe -np 2 "$bin/amrcast-render" "$work/ds2d" \
  -o "$work/m.exr" 2>"$work/err4" >/dev/null </dev/null
code=$?
set -e
cat "$work/err4"
lines=$(grep -c "amrcast-render:" "$work/err4" || true)
if [[ $code -ne 0 && $code -ne 124 && $lines -eq 1 ]] && [[ ! -e "$work/m.exr" ]] \
   && grep -q -- "a 2D dataset: maps are drawn in one process, not under mpirun" "$work/err4"; then
  passed=$((passed + 1))
else
  echo "FAIL a 2D dataset under mpirun: exit code $code, $lines message line(s)"
  failed=$((failed + 1))
fi
echo "$passed passed, $failed failed"
[[ $failed -eq 0 && $passed -eq 6 ]]
