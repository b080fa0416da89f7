#!/usr/bin/env bash
# Conversion speed of one variable (issue #16, docs/conversion.md "Measured"): RUNS conversions
# of VAR from one FLASH file, each phase's median from the manifest's timings, and the whole
# conversion's rate in cells per second. With a second BIN_DIR (an older build), the same runs
# of it, interleaved with the first's so that both see the same machine, and the ratios.
# The paper-scale file: amrcast-synth bowshock --levels 10 --blocks 80001 (1.3 GB, ~6 min).
# Usage: bench/convert_speed.sh BIN_DIR FLASH_FILE [RUNS=5] [VAR=dens] [BASELINE_BIN_DIR]
set -euo pipefail
bin="$1" file="$2" runs="${3:-5}" var="${4:-dens}" base="${5:-}"
out="$(mktemp -d "$(dirname "$(realpath "$file")")/convert-speed.XXXX")"
trap 'rm -rf "$out"' EXIT
builds=("$bin")
[[ -n "$base" ]] && builds+=("$base")
for ((r = 0; r < runs; r++)); do
  for b in "${!builds[@]}"; do
    "${builds[$b]}/amrcast-convert" "$file" -o "$out/d$b" --vars "$var" -q --force
    cp "$out/d$b/manifest.json" "$out/run$b-$r.json"
  done
done
/usr/bin/python3 - "$out" "${#builds[@]}" "$runs" "${builds[@]}" <<'EOF'
import json, statistics, sys
out, nb, runs = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
names = sys.argv[4:]
phases = ("open_s", "read_s", "vertex_s", "q8_s", "vdb_s", "total_s")
medians = []
for b in range(nb):
    ms = [json.load(open(f"{out}/run{b}-{r}.json")) for r in range(runs)]
    cells = ms[0]["blocks"] * ms[0]["block_size"][0] * ms[0]["block_size"][1] * ms[0]["block_size"][2]
    med = {p: statistics.median(m["timings"][p] for m in ms) for p in phases}
    medians.append(med)
    print(f"{names[b]}: median of {runs} runs, {cells / 1e6:.2f} M cells")
    print("  " + "  ".join(f"{p[:-2]} {med[p]:.3f} s" for p in phases))
    print(f"  whole conversion: {cells / med['total_s'] / 1e6:.1f} M cells/s")
if nb == 2:
    print("ratios, baseline / this build: " +
          "  ".join(f"{p[:-2]} {medians[1][p] / medians[0][p]:.1f}x" for p in phases))
EOF
