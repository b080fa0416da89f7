#!/usr/bin/env bash
# Conversion in bounded memory (issue #16, docs/conversion.md "Streaming"): on one FLASH file,
# peak RSS and wall time of amrcast-info, of an unbounded conversion, of one under
# --max-memory BUDGET (streamed) and of one under mpirun -np 2; then whether the three datasets
# are the same (every .q8 byte, levels.vdb outside its UUID, the manifest but its timings).
# The paper-scale file: amrcast-synth bowshock --levels 10 --blocks 80001 (1.3 GB, ~6 min).
# Usage: bench/convert_memory.sh BIN_DIR FLASH_FILE [BUDGET=256M] [VARS=all]
set -euo pipefail
bin="$1" file="$2" budget="${3:-256M}" vars="${4:-}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
out="$(mktemp -d "$(dirname "$(realpath "$file")")/convert-memory.XXXX")"
trap 'rm -rf "$out"' EXIT
args=(-q --force)
[[ -n "$vars" ]] && args+=(--vars "$vars")
measure() {  # LABEL COMMAND...: prints "LABEL: S s, M MiB peak RSS"
  local label="$1"
  shift
  /usr/bin/time -f "%e %M" -o "$out/time" "$@" >/dev/null
  read -r s kb <"$out/time"
  printf '%-28s %8.2f s %9.1f MiB peak RSS\n' "$label:" "$s" "$(echo "$kb / 1024" | bc -l)"
}
measure "amrcast-info" "$bin/amrcast-info" "$file"
measure "convert, unbounded" "$bin/amrcast-convert" "$file" -o "$out/whole" "${args[@]}"
measure "convert, --max-memory $budget" "$bin/amrcast-convert" "$file" -o "$out/streamed" \
  --max-memory "$budget" "${args[@]}"
# mpirun's own processes are not in the ranks' RSS: time -f %M reports the largest rank.
measure "convert, mpirun -np 2" mpiexec --oversubscribe -np 2 "$bin/amrcast-convert" "$file" \
  -o "$out/mpi" "${args[@]}"
manifest() {
  /usr/bin/python3 - "$1" <<'EOF'
import json, sys
m = json.load(open(sys.argv[1] + "/manifest.json"))
for k in ("timings", "created", "command", "peak_rss_bytes"):
    m.pop(k, None)
m["options"].pop("max_memory", None)
m["outputs"] = sorted(m["outputs"], key=lambda o: o["file"])
print(json.dumps(m, sort_keys=True))
EOF
}
for d in streamed mpi; do
  same=yes
  for q in "$out"/whole/*.q8; do cmp -s "$q" "$out/$d/$(basename "$q")" || same="no ($q)"; done
  n=$( (cmp -l "$out/whole/levels.vdb" "$out/$d/levels.vdb" || true) | awk '$1 < 22 || $1 > 57' | wc -l)
  [[ $n -eq 0 ]] || same="no (levels.vdb, $n bytes)"
  [[ "$(manifest "$out/whole")" == "$(manifest "$out/$d")" ]] || same="no (manifest)"
  echo "$d dataset equals the unbounded one: $same"
done
