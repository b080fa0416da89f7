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
passed=0 failed=0
# reference candidate timings label: the candidate matches the one-process image within 1e-5, and
# its timings.json shows P ranks that each rendered.
check() {
  local err ranks
  err=$("$bin/amrcast-report" compare --json "$1" "$2" | /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['max_error'])")
  ranks=$(/usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); r=j['views'][0]['ranks']; print(j['settings']['ranks'] if len(r) == j['settings']['ranks'] and [x['rank'] for x in r] == list(range(len(r))) else -1)" "$3")
  if [[ "$ranks" != "$P" ]]; then
    echo "FAIL P=$P $4: timings.json shows $ranks ranks, not $P"
    failed=$((failed + 1))
  elif /usr/bin/python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= 1e-5 else 1)" "$err"; then
    echo "ok   P=$P $4 max error $err"
    passed=$((passed + 1))
  else
    echo "FAIL P=$P $4 max error $err"
    failed=$((failed + 1))
  fi
}
"$bin/amrcast-render" "$ds" --form uniform --sampling uniform "${common[@]}" -o "$out/serial-uniform.exr"
for c in binary-swap radix-k direct-send; do
  mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$ds" --form uniform --sampling uniform --compositor "$c" \
    "${common[@]}" -o "$out/u-$c.exr" --timings "$out/u-$c.json" >/dev/null
  check "$out/serial-uniform.exr" "$out/u-$c.exr" "$out/u-$c.json" "uniform form, $c"
done
"$bin/amrcast-render" "$ds" --form adaptive --sampling adaptive "${common[@]}" -o "$out/serial-adaptive.exr"
for d in round-robin morton cost; do
  for p in pixel scanline tile; do
    mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$ds" --distribution "$d" --image-partition "$p" \
      "${common[@]}" -o "$out/a-$d-$p.exr" --timings "$out/a-$d-$p.json" >/dev/null
    check "$out/serial-adaptive.exr" "$out/a-$d-$p.exr" "$out/a-$d-$p.json" "adaptive form, $d, $p"
  done
done
echo "$passed passed, $failed failed"
[[ $failed -eq 0 && $passed -eq 12 ]]
