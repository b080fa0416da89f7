#!/usr/bin/env bash
# scripts/reproduce-paper.sh end to end at 64x64, P <= 2, one repeat, into a scratch folder:
# results.md has every section, every figure it shows exists, the sweep has at least 12
# settings with a Pareto front, and the scaling table carries the model's error.
# Usage: reproduce_smoke.sh BUILD_DIR SCRATCH_DIR
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
build="$1" scratch="$2"
rm -rf "$scratch"
AMRCAST_SKIP_BUILD=1 AMRCAST_BUILD="$build" AMRCAST_OUT="$scratch/out" \
  AMRCAST_RESULTS="$scratch/docs" AMRCAST_SIZE=64x64 AMRCAST_REPEATS=1 AMRCAST_MAX_P=2 \
  "$here/../../scripts/reproduce-paper.sh" 2>"$scratch.log" || { cat "$scratch.log"; exit 1; }
md="$scratch/docs/results.md"
fail() { echo "reproduce_smoke: $*" >&2; exit 1; }
for section in "## Storage" "paper Fig. 7" "paper Fig. 8" "## Speed against accuracy" \
  "## Peer comparison" "## Batch rendering" "Predicted on T3E-like" "model error"; do
  grep -q "$section" "$md" || fail "results.md lacks '$section'"
done
grep -o '(results/[^)]*\.png)' "$md" | tr -d '()' | while read -r f; do
  [[ -s "$scratch/docs/$f" ]] || fail "results.md shows $f, which the run did not write"
done
settings=$(grep -c '^| [a-z]*/[a-z]* step ' "$scratch/docs/results/tradeoff.md")
[[ $settings -ge 12 ]] || fail "the sweep has $settings settings, fewer than 12"
grep -q '★ 1' "$scratch/docs/results/tradeoff.md" || fail "no Pareto front marked"
echo "reproduce_smoke: ok ($settings settings)"
