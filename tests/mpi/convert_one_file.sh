#!/usr/bin/env bash
# One FLASH file converted under mpirun -np 1…4 (the ranks share the vertex pass) equals the
# one-process conversion: every .q8 and .f32 byte, levels.vdb byte for byte apart from the UUID OpenVDB
# writes into each file's header, and the manifest apart from its time stamp, timings, command
# line and peak RSS. On the bow shock, a random tree of 3×2×2 root blocks and a 2:1-balanced
# tree of 16³ blocks; with --compress lz4 and zstd on the random tree. A NaN under --nonfinite error ends every rank with one message, and a
# rank killed midway leaves the previous dataset as it was.
# Usage: convert_one_file.sh BIN_DIR
set -euo pipefail
bin="$1"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
failed=0

manifest() {  # the manifest without what differs from run to run
  /usr/bin/python3 - "$1" <<'EOF'
import json, sys
m = json.load(open(sys.argv[1] + "/manifest.json"))
for k in ("timings", "created", "command", "peak_rss_bytes"):
    m.pop(k, None)
m["outputs"] = sorted(m["outputs"], key=lambda o: o["file"])
print(json.dumps(m, sort_keys=True, indent=1))
EOF
}

same_dataset() {  # DATASET_A DATASET_B WHAT
  local a="$1" b="$2" what="$3" q
  for q in "$a"/*.q8 "$a"/*.f32; do
    if ! cmp -s "$q" "$b/$(basename "$q")"; then
      echo "FAIL $what: $(basename "$q") differs"
      failed=1
    fi
  done
  if [[ $(ls "$a"/*.f32 | wc -l) -ne $(ls "$a"/*.q8 | wc -l) ]]; then
    echo "FAIL $what: not every .q8 cache has its .f32 cache"
    failed=1
  fi
  # OpenVDB's header holds a random UUID at bytes 22…57; everything else must be equal.
  local other
  other=$( (cmp -l "$a/levels.vdb" "$b/levels.vdb" 2>&1 || true) | awk '$1 < 22 || $1 > 57' | wc -l)
  if [[ $(stat -c %s "$a/levels.vdb") != $(stat -c %s "$b/levels.vdb") || $other -ne 0 ]]; then
    echo "FAIL $what: levels.vdb differs outside its UUID ($other bytes)"
    failed=1
  fi
  if ! diff <(manifest "$a") <(manifest "$b") >/dev/null; then
    echo "FAIL $what: the manifests differ"
    diff <(manifest "$a") <(manifest "$b") | head -20
    failed=1
  fi
}

"$bin/amrcast-synth" bowshock -q -o "$work/bow"
"$bin/amrcast-synth" random --roots 3x2x2 --levels 4 --blocks 700 --seed 5 -q -o "$work/roots"
"$bin/amrcast-synth" random --block-size 16 --levels 4 --blocks 150 --seed 2 -q -o "$work/big"
for f in bow roots big; do
  "$bin/amrcast-convert" -q "$work/$f" -o "$work/$f.serial"
  for P in 1 2 3 4; do
    timeout 300 mpiexec --oversubscribe -np "$P" "$bin/amrcast-convert" -q "$work/$f" \
      -o "$work/$f.np$P" </dev/null
    same_dataset "$work/$f.serial" "$work/$f.np$P" "$f under mpirun -np $P"
  done
done
# Compressed caches too: each rank encodes a run of blocks, placed at its MPI_Exscan offset.
for codec in lz4 zstd; do
  "$bin/amrcast-convert" -q "$work/roots" -o "$work/roots.$codec" --compress "$codec"
  for P in 2 3; do
    timeout 300 mpiexec --oversubscribe -np "$P" "$bin/amrcast-convert" -q "$work/roots" \
      -o "$work/roots.$codec.np$P" --compress "$codec" </dev/null
    same_dataset "$work/roots.$codec" "$work/roots.$codec.np$P" "--compress $codec, -np $P"
  done
done

# A NaN found in one rank's share: every rank stops, one message, no dataset.
/usr/bin/python3 - "$work/bow" "$work/nan" <<'EOF'
import shutil, sys, h5py, numpy
shutil.copy(sys.argv[1], sys.argv[2])
with h5py.File(sys.argv[2], "r+") as f:
    d = f["dens"][...]
    d[300, 1, 2, 3] = numpy.nan
    f["dens"][...] = d
EOF
set +e
timeout 120 mpiexec --oversubscribe -np 3 "$bin/amrcast-convert" "$work/nan" -o "$work/nan.ds" \
  </dev/null >/dev/null 2>"$work/err"
code=$?
set -e
lines=$(grep -c "amrcast-convert:" "$work/err" || true)
if [[ $code -eq 0 || $lines -ne 1 || -e "$work/nan.ds" ]] ||
   ! grep -q "block 301: variable 'dens' has 1 NaN/Inf" "$work/err"; then
  echo "FAIL a NaN under mpirun: exit code $code, $lines message line(s)"
  cat "$work/err"
  failed=1
fi
if ls -d "$work"/nan.ds.tmp-* >/dev/null 2>&1; then
  echo "FAIL a NaN under mpirun left a temporary folder"
  failed=1
fi

# A rank killed midway: the dataset being replaced stays as it was.
before="$(manifest "$work/big.serial")"
"$bin/amrcast-synth" random --block-size 16 --levels 5 --blocks 3000 --seed 3 -q -o "$work/huge"
set +e
timeout 120 mpiexec --oversubscribe -np 3 "$bin/amrcast-convert" -q --force "$work/huge" \
  -o "$work/big.serial" </dev/null >/dev/null 2>&1 &
job=$!
sleep 1.5
pkill -KILL -n -f "^$bin/amrcast-convert -q --force $work/huge"  # one rank, not mpiexec
wait "$job"
code=$?
set -e
if [[ $code -eq 0 ]]; then
  echo "FAIL the conversion finished before a rank was killed: the check below proves nothing"
  failed=1
fi
if [[ "$(manifest "$work/big.serial")" != "$before" ]]; then
  echo "FAIL a killed rank changed the dataset it was replacing"
  failed=1
fi
for q in "$work"/big.serial/*.q8; do
  cmp -s "$q" "$work/big.np1/$(basename "$q")" || { echo "FAIL $(basename "$q") changed"; failed=1; }
done

[[ $failed -eq 0 ]] && echo "one file converted under mpirun -np 1..4 equals the one-process dataset, three trees"
exit $failed
