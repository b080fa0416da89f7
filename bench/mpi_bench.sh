#!/usr/bin/env bash
# MPI rendering benchmark on the default bow shock (run by hand, not a test):
#  - total render time (local render + compositing, read excluded, as in the paper's Fig. 7) for
#    P = 1, 2, 4 at 512x512 in the three paper cases, with per-rank wait and CPU time;
#  - compositing time alone for binary-swap, radix-k and direct-send at 1024^2 and 2048^2;
#  - messages with --segment-buffer 0 against the default buffer.
# On a 2-core machine P > 2 is oversubscribed: compare CPU time beside wall time.
# Usage: bench/mpi_bench.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
out="${2:-$(mktemp -d)}"
bin="$build/bin"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$out"
[[ -d "$out/ds" ]] || {
  "$bin/amrcast-synth" bowshock -q -o "$out/bow" --force
  "$bin/amrcast-convert" -q "$out/bow" -o "$out/ds" --vars dens --uniform --force
}
py=/usr/bin/python3
summary() {  # timings.json -> "total_s max_wait_s sum_cpu_s messages"
  $py - "$1" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
r = j["ranks"]
total = max(x["render_s"] + x["composite_s"] for x in r)
print("%.3f %.3f %.3f %d %s" % (total, max(x["wait_s"] for x in r), sum(x["cpu_s"] for x in r),
      sum(x["messages_sent"] for x in r), ",".join("%.3f" % x["wait_s"] for x in r)))
PY
}
run() {  # P outfile args...
  local P=$1 f=$2
  shift 2
  mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$out/ds" --threads 1 --force --timings "$f" -o "$out/img.exr" "$@" >/dev/null
}
echo "## Total render time (render + composite, read excluded), 512x512"
echo
echo "| case | P | total s | max wait s | CPU s (all ranks) | messages | wait per rank s |"
echo "|---|---:|---:|---:|---:|---:|---|"
for c in "uniform uniform" "adaptive uniform" "adaptive adaptive"; do
  read -r form sampling <<<"$c"
  for P in 1 2 4; do
    run "$P" "$out/t.json" --size 512x512 --form "$form" --sampling "$sampling"
    read -r total wait cpu msgs waits <<<"$(summary "$out/t.json")"
    echo "| $form form, $sampling sampling | $P | $total | $wait | $cpu | $msgs | $waits |"
  done
done
echo
echo "## Compositing alone (uniform form, composite_s of the slowest rank)"
echo
echo "| compositor | image | P=2 s | P=4 s |"
echo "|---|---|---:|---:|"
for c in binary-swap radix-k direct-send; do
  for s in 1024x1024 2048x2048; do
    row="| $c | $s |"
    for P in 2 4; do
      run "$P" "$out/t.json" --size "$s" --form uniform --sampling uniform --step-factor 4 --compositor "$c"
      row="$row $($py -c "import json,sys; print('%.3f' % max(x['composite_s'] for x in json.load(open(sys.argv[1]))['ranks']))" "$out/t.json") |"
    done
    echo "$row"
  done
done
echo
echo "## Segment buffering, adaptive form, 512x512, P=4"
echo
for b in 0 65536; do
  run 4 "$out/t.json" --size 512x512 --segment-buffer "$b"
  read -r total wait cpu msgs waits <<<"$(summary "$out/t.json")"
  echo "- --segment-buffer $b: $msgs messages, total $total s"
done
