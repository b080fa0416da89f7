#!/usr/bin/env bash
# Mutation testing: each line of tests/mutants/mutants.txt is a small deliberate break of the
# source; this applies each to a scratch worktree of HEAD, builds it (ccache keeps that to the
# changed file and its links) and runs the tests named for it. A mutant whose tests still pass
# "survived": the tests are blind to what it broke. Not run by CI (minutes per mutant).
#
#   ID <tab> FILE <tab> PERL SUBSTITUTION <tab> CTEST REGEX
#
# The substitution must change FILE (else the line is reported as stale). Lines starting with #
# are comments.
# Usage: scripts/mutants.sh [ID_REGEX]    (last result: docs/testing.md)
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
list="$root/tests/mutants/mutants.txt"
only="${1:-.}"
work="${AMRCAST_MUTANT_DIR:-/tmp/amrcast-mutants}"
export CCACHE_BASEDIR="$work" CCACHE_NOHASHDIR=1
if [[ ! -d "$work/.git" && ! -f "$work/.git" ]]; then
  git -C "$root" worktree add -f --detach "$work" HEAD >/dev/null
fi
# A run stopped midway leaves a mutated file behind: the scratch tree is forced back to HEAD.
git -C "$work" checkout -q -f --detach "$(git -C "$root" rev-parse HEAD)" ||
  { echo "cannot check out HEAD in $work"; exit 2; }
git -C "$work" clean -qfd -e build
cmake -S "$work" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DAMRCAST_BUILD_BENCH=OFF >/dev/null
echo "building the unmutated tree once"
cmake --build "$work/build" --parallel "$(nproc)" >/dev/null || { echo "build of HEAD failed"; exit 2; }
killed=0 survived=0 stale=0
survivors=()
while IFS=$'\t' read -r id file subst tests; do
  id="$(echo "$id" | xargs)"
  [[ -z "$id" || "$id" == \#* ]] && continue
  [[ "$id" =~ $only ]] || continue
  file="$(echo "$file" | xargs)"; tests="$(echo "$tests" | xargs)"
  subst="$(echo "$subst" | sed -e 's/^ *//' -e 's/ *$//')"
  cp "$work/$file" "$work/$file.orig"
  perl -0pi -e "$subst" "$work/$file"
  if cmp -s "$work/$file" "$work/$file.orig"; then
    echo "STALE    $id: the substitution no longer matches $file"
    stale=$((stale + 1))
  elif ! cmake --build "$work/build" --parallel "$(nproc)" </dev/null >/tmp/mutant-build.log 2>&1; then
    echo "KILLED   $id (does not compile)"
    killed=$((killed + 1))
  # A mutant that hangs a test (a schedule that deadlocks) is stopped after 10 minutes; a run
  # stopped so with no failure yet is reported as HUNG, never counted as caught. A test that
  # crashes is a failure: CTest calls it "***Exception: SegFault" and lists it as (SEGFAULT).
  elif (cd "$work/build" && timeout --kill-after=10 600 ctest -R "$tests" </dev/null \
          >/tmp/mutant-test.log 2>&1); then
    echo "SURVIVED $id: $tests all pass"
    survived=$((survived + 1))
    survivors+=("$id")
  elif ! grep -qE '\*\*\*Failed|\*\*\*Exception|\((Failed|SEGFAULT|ILLEGAL|BUS|OTHER_FAULT|Child aborted)\)' \
      /tmp/mutant-test.log; then
    echo "HUNG     $id: stopped after 10 minutes with no failure yet ($(grep -E 'Start' /tmp/mutant-test.log | tail -1 | sed 's/.*: //'))"
    survived=$((survived + 1))
    survivors+=("$id")
  else
    # The summary lists each failing test once: "  12 - Name (Failed)".
    failed=$(grep -cE '^[[:space:]]+[0-9]+ - .*\(' /tmp/mutant-test.log)
    first=$(grep -E '^[[:space:]]+[0-9]+ - ' /tmp/mutant-test.log | head -1 | sed 's/^[[:space:]]*[0-9]* - //')
    [[ -z "$first" ]] && first="then stopped: $(grep -E '\*\*\*Failed' /tmp/mutant-test.log | head -1 | sed 's/.*Test *#[0-9]*: //; s/ \..*//')"
    echo "KILLED   $id: $failed test(s) failed ($first)"
    killed=$((killed + 1))
  fi
  mv "$work/$file.orig" "$work/$file"
done <"$list"  # every command in the loop reads /dev/null: mpiexec would eat the list
cmake --build "$work/build" --parallel "$(nproc)" >/dev/null 2>&1
echo "$killed killed, $survived survived, $stale stale"
[[ $survived -eq 0 && $stale -eq 0 ]]
