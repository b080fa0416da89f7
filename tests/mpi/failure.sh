#!/usr/bin/env bash
# A run in which one rank cannot read its data (one damaged brick of the .q8 cache, held by one
# rank) exits non-zero on all ranks within seconds, with one message naming the file.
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
if [[ $code -ne 0 && $code -ne 124 && $elapsed -lt 20 ]] && grep -q "dens.q8: block .*brick bytes disagree" "$work/err" \
   && [[ $lines -eq 1 ]] && [[ ! -e "$work/x.exr" ]]; then
  echo "1 passed, 0 failed"
  exit 0
fi
echo "exit code $code after ${elapsed}s, $lines message line(s)"
echo "0 passed, 1 failed"
exit 1
