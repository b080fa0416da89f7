#!/usr/bin/env bash
# Parallel equals serial under real MPI: for P ranks, every compositor (uniform form, without
# early termination) and every distribution × image partition (adaptive form, at the default
# early termination, with an opaque transfer function that stops most rays) give the
# one-process image within 1e-6. With early termination the uniform form stays within the
# documented bound, 1 − threshold.
# Usage: parallel_equals_serial.sh BIN_DIR DATASET P
set -euo pipefail
bin="$1" ds="$2" P="$3"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
common=(--size 64x48 --force)
# Opaque over the bow shock's density range.
printf '0.2 0.9 0.5 0.2 0.35\n4.4 0.2 0.4 1.0 0.9\n' >"$out/opaque.tf"
passed=0 failed=0
# reference candidate timings label [tolerance]: the candidate matches the one-process image
# within the tolerance (1e-6), and its timings.json shows P ranks that each rendered.
check() {
  local tol="${5:-1e-6}"
  local err ranks
  err=$("$bin/amrcast-report" compare --json "$1" "$2" | /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['max_error'])")
  ranks=$(/usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); r=j['views'][0]['ranks']; print(j['settings']['ranks'] if len(r) == j['settings']['ranks'] and [x['rank'] for x in r] == list(range(len(r))) else -1)" "$3")
  if [[ "$ranks" != "$P" ]]; then
    echo "FAIL P=$P $4: timings.json shows $ranks ranks, not $P"
    failed=$((failed + 1))
  elif /usr/bin/python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= float(sys.argv[2]) else 1)" "$err" "$tol"; then
    echo "ok   P=$P $4 max error $err"
    passed=$((passed + 1))
  else
    echo "FAIL P=$P $4 max error $err"
    failed=$((failed + 1))
  fi
}
uniform=(--form uniform --sampling uniform)
"$bin/amrcast-render" "$ds" "${uniform[@]}" --early-termination 1 "${common[@]}" -o "$out/serial-uniform.exr"
"$bin/amrcast-render" "$ds" "${uniform[@]}" --tf "$out/opaque.tf" "${common[@]}" -o "$out/serial-uniform-et.exr"
for c in binary-swap radix-k direct-send; do
  mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$ds" "${uniform[@]}" --compositor "$c" \
    --early-termination 1 "${common[@]}" -o "$out/u-$c.exr" --timings "$out/u-$c.json" >/dev/null
  check "$out/serial-uniform.exr" "$out/u-$c.exr" "$out/u-$c.json" "uniform form, $c"
  mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$ds" "${uniform[@]}" --compositor "$c" \
    --tf "$out/opaque.tf" "${common[@]}" -o "$out/u-et-$c.exr" --timings "$out/u-et-$c.json" >/dev/null
  check "$out/serial-uniform-et.exr" "$out/u-et-$c.exr" "$out/u-et-$c.json" \
    "uniform form, $c, early termination (bound 0.01)" 0.010001
done
# The paper's subdomains of equal cells (the default balances the tiles shown).
mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$ds" "${uniform[@]}" --subdomains equal \
  --early-termination 1 "${common[@]}" -o "$out/u-equal.exr" --timings "$out/u-equal.json" >/dev/null
check "$out/serial-uniform.exr" "$out/u-equal.exr" "$out/u-equal.json" "uniform form, equal cells"
"$bin/amrcast-render" "$ds" --tf "$out/opaque.tf" "${common[@]}" -o "$out/serial-adaptive.exr"
for d in round-robin morton cost; do
  for p in pixel scanline tile; do
    mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$ds" --distribution "$d" --image-partition "$p" \
      --tf "$out/opaque.tf" "${common[@]}" -o "$out/a-$d-$p.exr" --timings "$out/a-$d-$p.json" >/dev/null
    check "$out/serial-adaptive.exr" "$out/a-$d-$p.exr" "$out/a-$d-$p.json" "adaptive form, $d, $p"
  done
done
echo "$passed passed, $failed failed"
[[ $failed -eq 0 && $passed -eq 16 ]]
