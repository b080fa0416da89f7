#!/usr/bin/env bash
# Parallel equals serial under real MPI: for P ranks, every compositor (uniform form) and every
# distribution × image partition (adaptive form) give the one-process image within 1e-5.
# Usage: parallel_equals_serial.sh BIN_DIR DATASET P
set -euo pipefail
bin="$1" ds="$2" P="$3"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
common=(--size 64x48 --early-termination 1 --force)
fail=0
check() {  # reference candidate label
  local err
  err=$("$bin/amrcast-report" compare --json "$1" "$2" | /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['max_error'])")
  if /usr/bin/python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= 1e-5 else 1)" "$err"; then
    echo "ok   P=$P $3 max error $err"
  else
    echo "FAIL P=$P $3 max error $err"
    fail=1
  fi
}
"$bin/amrcast-render" "$ds" --form uniform --sampling uniform "${common[@]}" -o "$out/serial-uniform.exr"
for c in binary-swap radix-k direct-send; do
  mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$ds" --form uniform --sampling uniform --compositor "$c" \
    "${common[@]}" -o "$out/u-$c.exr" >/dev/null
  check "$out/serial-uniform.exr" "$out/u-$c.exr" "uniform form, $c"
done
"$bin/amrcast-render" "$ds" --form adaptive --sampling adaptive "${common[@]}" -o "$out/serial-adaptive.exr"
for d in round-robin morton cost; do
  for p in pixel scanline tile; do
    mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$ds" --distribution "$d" --image-partition "$p" \
      "${common[@]}" -o "$out/a-$d-$p.exr" >/dev/null
    check "$out/serial-adaptive.exr" "$out/a-$d-$p.exr" "adaptive form, $d, $p"
  done
done
n=$((P * 3 + P * 9))
echo "$([ $fail = 0 ] && echo 12 || echo 0) passed, $([ $fail = 0 ] && echo 0 || echo 1) failed"
exit $fail
