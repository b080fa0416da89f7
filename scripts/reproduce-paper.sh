#!/usr/bin/env bash
# Reproduces and extends the paper's study on the default bow shock and writes docs/results.md:
# synthesize -> convert (with the uniform mesh) -> the three cases at P = 1, 2, 4, 8 under
# mpiexec -> storage, scaling (with the model), wait and trade-off reports -> OpenVDB's own
# vdb_render on the same uniform mesh -> a batch orbit. Every table and figure in
# docs/results.md is written by this run; the raw runs (timings.json, EXR) stay in out/paper/.
# Environment: AMRCAST_OUT (default out/), AMRCAST_SIZE (512x512), AMRCAST_REPEATS (3; the
# fastest repeat of each scaling run is reported), AMRCAST_MAX_P (8), AMRCAST_RESULTS (the folder
# that gets results.md and results/; default docs), AMRCAST_SKIP_BUILD=1 (use the build as is).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AMRCAST_BUILD:-$root/build}"
# Paths in the reports are relative to the repository, so that docs/results.md names them so.
cd "$root"
out="${AMRCAST_OUT:-out}/paper"
size="${AMRCAST_SIZE:-512x512}"
repeats="${AMRCAST_REPEATS:-3}"
maxp="${AMRCAST_MAX_P:-8}"
docs="${AMRCAST_RESULTS:-docs}"
res="$docs/results"
bin="$build/bin"
bench="bench/machines"
py=/usr/bin/python3
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
say() { echo "reproduce-paper: $*" >&2; }
seconds() { date +%s.%N; }

[[ "${AMRCAST_SKIP_BUILD:-0}" == 1 ]] || "$root/scripts/build.sh" >/dev/null
rm -rf "$out"
mkdir -p "$out/fig7" "$out/fig8" "$out/tradeoff" "$out/orbit" "$res"
view=(--size "$size" --eye 2.2,2.0,4.2 --look-at -0.1,0,0 --force)

say "synthesize and convert"
"$bin/amrcast-synth" bowshock -q -o "$out/bowshock_hdf5_plt_cnt_0000"
"$bin/amrcast-convert" -q "$out/bowshock_hdf5_plt_cnt_0000" -o "$out/bowshock" \
  --uniform-vdb --uniform-vars dens
"$bin/amrcast-convert" -q "$out/bowshock_hdf5_plt_cnt_0000" -o "$out/bowshock-average" \
  --vars dens --vertex-mode average
"$bin/amrcast-report" storage "$out/bowshock" -o "$res/storage.md" --csv "$res/storage.csv" >/dev/null

say "measure this machine (latency, bandwidth, blend cost)"
mpiexec -np 2 "$bin/machine_probe" "$res/machine.json" >/dev/null

say "Fig. 7 runs: three cases, P = 1..$maxp, $repeats repeats, one thread per rank"
cases=("uniform uniform" "adaptive uniform" "adaptive adaptive")
for c in "${cases[@]}"; do
  read -r form sampling <<<"$c"
  for ((P = 1; P <= maxp; P *= 2)); do
    for ((r = 1; r <= repeats; r++)); do
      name="$out/fig7/$form-form-$sampling-sampling-P$P-r$r"
      png=()
      [[ $P -eq 1 && $r -eq 1 ]] && png=(--png "$res/$form-form-$sampling-sampling.png")
      mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$out/bowshock" --threads 1 \
        --form "$form" --sampling "$sampling" "${view[@]}" -o "$name.exr" "${png[@]}" \
        --timings "$name.json" >/dev/null
    done
  done
done
"$bin/amrcast-report" scaling "$out"/fig7/*.json --model --machine "$res/machine.json" \
  --predict "$bench/t3e.json" --predict "$bench/modern.json" \
  -o "$res/scaling.md" --csv "$res/scaling.csv" --plot "$res/scaling.png" >/dev/null

say "Fig. 8: wait per rank: the uniform form's k-d subdomains and the adaptive form's blocks, the defaults and the paper's"
mpiexec --oversubscribe -np "$maxp" "$bin/amrcast-render" "$out/bowshock" --threads 1 \
  --form uniform --sampling uniform --subdomains equal "${view[@]}" \
  -o "$out/fig8/uniform-form-equal-cells-P$maxp.exr" \
  --timings "$out/fig8/uniform-form-equal-cells-P$maxp.json" >/dev/null
for P in 1 "$maxp"; do  # P = 1 calibrates the model's round-robin prediction
  mpiexec --oversubscribe -np "$P" "$bin/amrcast-render" "$out/bowshock" --threads 1 \
    --distribution round-robin "${view[@]}" -o "$out/fig8/adaptive-form-round-robin-P$P.exr" \
    --timings "$out/fig8/adaptive-form-round-robin-P$P.json" >/dev/null
done
"$bin/amrcast-report" wait "$out/fig7/uniform-form-uniform-sampling-P$maxp-r1.json" \
  "$out/fig8/uniform-form-equal-cells-P$maxp.json" \
  "$out/fig7/adaptive-form-adaptive-sampling-P$maxp-r1.json" \
  "$out/fig8/adaptive-form-round-robin-P$maxp.json" \
  --model --machine "$res/machine.json" --predict "$bench/t3e.json" --ranks 256 \
  --calibration "$out/fig7/uniform-form-uniform-sampling-P1-r1.json" \
  "$out/fig7/adaptive-form-adaptive-sampling-P1-r1.json" \
  "$out/fig8/adaptive-form-round-robin-P1.json" \
  -o "$res/wait.md" --csv "$res/wait.csv" --plot "$res/wait.png" >/dev/null

say "reference renderer (float data, step 0.1 of the finest cell, no early termination)"
"$bin/amrcast-render" "$out/bowshock" --reference "${view[@]}" -o "$out/reference.exr" \
  --png "$res/reference.png" --timings "$out/reference.json"

say "speed against accuracy: the sweep (one process, one thread)"
sweep() {  # dataset name args...: $repeats runs (the report keeps the fastest)
  local ds=$1 name=$2 r
  shift 2
  for ((r = 1; r <= repeats; r++)); do
    "$bin/amrcast-render" "$ds" --threads 1 "${view[@]}" "$@" -o "$out/tradeoff/$name-r$r.exr" \
      --timings "$out/tradeoff/$name-r$r.json"
  done
}
for sampling in uniform adaptive; do
  for f in 0.5 1 2 4; do
    for data in q8 float; do
      sweep "$out/bowshock" "adaptive-$sampling-$f-$data" --sampling "$sampling" --step-factor "$f" --data "$data" --integration point
    done
  done
done
for f in 0.25 0.5 1 2 4; do
  sweep "$out/bowshock" "adaptive-adaptive-$f-q8-preintegrated" --step-factor "$f" --integration preintegrated
done
for f in 1 2; do
  sweep "$out/bowshock-average" "average-adaptive-$f-q8" --sampling adaptive --step-factor "$f"
  sweep "$out/bowshock" "uniform-uniform-$f-q8" --form uniform --sampling uniform --step-factor "$f"
done
sweep "$out/bowshock-average" "average-uniform-1-q8" --sampling uniform --step-factor 1
sweep "$out/bowshock" "uniform-uniform-1-float" --form uniform --sampling uniform --data float
"$bin/amrcast-report" tradeoff "$out"/tradeoff/*.json --reference "$out/reference.exr" \
  -o "$res/tradeoff.md" --csv "$res/tradeoff.csv" --plot "$res/tradeoff.png" >/dev/null

say "speed against accuracy with a sharp transfer function (two opacity peaks 2% wide)"
sharp=(--cmap viridis --opacity peaks:1.5,3.0)
mkdir -p "$out/tradeoff-sharp"
"$bin/amrcast-render" "$out/bowshock" --reference --step-factor 0.05 "${sharp[@]}" "${view[@]}" \
  -o "$out/reference-sharp.exr"
# Point sampling down to step 0.0625, where it reaches what pre-integration gives at step 1-2:
# the front then compares the two at equal PSNR.
for integration in point preintegrated; do
  steps=(0.25 0.5 1 2)
  [[ "$integration" == point ]] && steps=(0.0625 0.125 "${steps[@]}")
  for f in "${steps[@]}"; do
    for ((r = 1; r <= repeats; r++)); do
      "$bin/amrcast-render" "$out/bowshock" --threads 1 "${view[@]}" "${sharp[@]}" \
        --step-factor "$f" --integration "$integration" -o "$out/tradeoff-sharp/$integration-$f-r$r.exr" \
        --timings "$out/tradeoff-sharp/$integration-$f-r$r.json"
    done
  done
done
"$bin/amrcast-report" tradeoff "$out"/tradeoff-sharp/*.json --reference "$out/reference-sharp.exr" \
  -o "$res/tradeoff-sharp.md" --csv "$res/tradeoff-sharp.csv" --plot "$res/tradeoff-sharp.png" >/dev/null

say "image error of the Fig. 7 renders"
{
  echo "| case | PSNR dB | SSIM | max error | image |"
  echo "|---|---:|---:|---:|---|"
  for c in "${cases[@]}"; do
    read -r form sampling <<<"$c"
    img="$out/fig7/$form-form-$sampling-sampling-P1-r1.exr"
    "$bin/amrcast-report" compare --json "$out/reference.exr" "$img" |
      $py -c "import json,sys; m=json.load(sys.stdin); print('| $form form, $sampling sampling | %.1f | %.4f | %.4g | \`%s\` |' % (m['psnr'], m['ssim'], m['max_error'], sys.argv[1]))" "$img"
  done
} >"$res/error.md"

say "peer comparison: OpenVDB's vdb_render on the same uniform mesh"
t0=$(seconds)
vdb_render "$out/bowshock/uniform-dens.vdb" "$res/vdb_render.png" -res "$size" \
  -translate 2.2,2.0,4.2 -lookat -0.1,0,0 -fov 30 -step 1 -shadowstep 1000 \
  -absorb 0.002,0.002,0.002 -scatter 0.004,0.004,0.004 -v >"$out/vdb_render.log" 2>&1
t1=$(seconds)
vdb_trace=$(grep -A1 "ray-tracing" "$out/vdb_render.log" | grep -o "completed in [0-9.]* [a-z]*" | tail -1)
peer() {  # name args...: wall time of the whole command, and its render_s
  local name=$1
  shift
  local a b
  a=$(seconds)
  "$bin/amrcast-render" "$out/bowshock" "${view[@]}" "$@" -o "$out/peer-$name.exr" \
    --timings "$out/peer-$name.json" >/dev/null
  b=$(seconds)
  $py -c "import json,sys; j=json.load(open(sys.argv[1])); print('%.3f %.3f' % (float(sys.argv[3]) - float(sys.argv[2]), j['render_s']))" \
    "$out/peer-$name.json" "$a" "$b"
}
read -r uu_wall uu_render <<<"$(peer uniform --form uniform --sampling uniform)"
read -r aa_wall aa_render <<<"$(peer adaptive --form adaptive --sampling adaptive)"
$py - "$t0" "$t1" "$vdb_trace" "$uu_wall" "$uu_render" "$aa_wall" "$aa_render" "$size" "$(nproc)" \
  >"$res/peer.md" <<'PY'
import sys
t0, t1, trace, uuw, uur, aaw, aar, size, cores = sys.argv[1:]
vdb = float(t1) - float(t0)
uuw, uur, aaw, aar = map(float, (uuw, uur, aaw, aar))
trace_s = float(trace.split()[2]) if trace else float("nan")
print("| renderer | data | wall s (read + render) | render s | vdb_render / this |")
print("|---|---|---:|---:|---:|")
print("| OpenVDB vdb_render (-step 1 voxel) | uniform-dens.vdb, 513³ float | %.2f | %.2f | 1 |" % (vdb, trace_s))
print("| amrcast-render, uniform sampling, uniform form | uniform-dens.q8, 513³ 8-bit | %.2f | %.3f | %.0f× |" % (uuw, uur, trace_s / uur))
print("| amrcast-render, adaptive sampling, adaptive form | dens.q8, 361 blocks | %.2f | %.3f | %.0f× |" % (aaw, aar, trace_s / aar))
print()
print("All at %s on %s cores (every renderer uses all of them). vdb_render integrates single "
      "scattering toward a light, with the shadow step set past the volume (-shadowstep 1000) so "
      "that each primary sample costs about one lookup; it has no transfer function, so its "
      "picture is a density fog, not the same image." % (size, cores))
PY

say "batch rendering: an orbit of 8 views, data read once"
t0=$(seconds)
"$bin/amrcast-render" "$out/bowshock" --size 256x256 --eye 2.2,2.0,4.2 --look-at -0.1,0,0 \
  --orbit 8 -o "$out/orbit/orbit.exr" --png "$out/orbit/orbit.png" --timings "$out/orbit/orbit.json"
t1=$(seconds)
oiiotool "$out"/orbit/orbit-000?.png --mosaic 8x1 -o "$res/orbit.png"
$py - "$out/orbit/orbit.json" "$t0" "$t1" >"$res/orbit.md" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
views = j["views"]
render = sum(v["render_s"] for v in views)
print("%d views at 256×256 in one run: %.2f s wall, %.3f s of rendering (%.3f s per view), "
      "data loaded once in %.3f s (%d blocks, %d bytes). Source: `%s`."
      % (len(views), float(sys.argv[3]) - float(sys.argv[2]), render, render / len(views),
         j["load_s"], j["blocks"]["loaded"], j["bytes_read"], sys.argv[1]))
PY

say "$docs/results.md"
commit=$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
{
  cat <<EOF
# Results: the paper's study, reproduced and extended

Written by \`scripts/reproduce-paper.sh\` on $(date -u +%Y-%m-%d) at commit \`$commit\`, on
$cpu ($(nproc) cores). Every table and figure below was written by that run; the raw runs
(\`timings.json\` and EXR for every render) are in \`out/paper/\`, named in the tables. Images
are $size; runs under \`mpiexec\` use one thread per rank (\`--threads 1\`), and runs with more
ranks than cores share them (\`--oversubscribe\`).

## Storage (paper §6: ~800×)

$(sed 1d "$res/storage.md")

EOF
  sed 's/^## /## /' "$res/scaling.md"
  cat <<EOF

![Fig. 7: total time against P, measured and predicted](results/scaling.png)

Figure data: \`results/scaling.plot.json\`, \`results/scaling.csv\`; machine parameters:
\`results/machine.json\` (measured by \`bench/machine_probe\`), \`bench/machines/t3e.json\`,
\`bench/machines/modern.json\`.

### Image error of the renders above (against the reference renderer)

$(cat "$res/error.md")

| uniform sampling, uniform form | uniform sampling, adaptive form | adaptive sampling, adaptive form | reference |
|---|---|---|---|
| ![](results/uniform-form-uniform-sampling.png) | ![](results/adaptive-form-uniform-sampling.png) | ![](results/adaptive-form-adaptive-sampling.png) | ![](results/reference.png) |

EOF
  cat "$res/wait.md"
  cat <<EOF

![Fig. 8: wait time per rank](results/wait.png)

EOF
  cat "$res/tradeoff.md"
  cat <<EOF

![Speed against accuracy, Pareto front marked](results/tradeoff.png)

### The same trade with a sharp transfer function

\`--cmap viridis --opacity peaks:1.5,3.0\` (two opacity peaks 2% of the range wide), against a
reference at step 0.05. Pre-integrated settings are marked "preintegrated". Point sampling is
swept down to step 0.0625, so that the two methods can be compared at equal PSNR: read the time
each needs for a given PSNR off the front.

$(sed '1,2d' "$res/tradeoff-sharp.md")

![Speed against accuracy, sharp transfer function](results/tradeoff-sharp.png)

## Peer comparison: OpenVDB's vdb_render on the same uniform mesh

$(cat "$res/peer.md")

![vdb_render's picture of uniform-dens.vdb](results/vdb_render.png)

## Batch rendering

$(cat "$res/orbit.md")

![An orbit of 8 views](results/orbit.png)
EOF
} >"$docs/results.md.tmp"
mv "$docs/results.md.tmp" "$docs/results.md"
say "done: $docs/results.md"
