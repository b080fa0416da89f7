#!/usr/bin/env bash
# A series converted under mpirun (files dealt to the ranks) equals the one-process series byte
# for byte; rendered under mpirun, its frames are dealt to the ranks, every frame is written,
# and each equals the one-process frame exactly. (One file under mpirun: convert_one_file.sh.)
# Usage: series.sh BIN_DIR
set -euo pipefail
bin="$1"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$bin/amrcast-synth" sedov --series 7 --levels 3 -q -o "$work/run"
"$bin/amrcast-convert" -q "$work"/run_hdf5_plt_cnt_* -o "$work/S"
timeout 120 mpiexec --oversubscribe -np 3 "$bin/amrcast-convert" -q "$work"/run_hdf5_plt_cnt_* \
  -o "$work/SM" </dev/null
failed=0
for d in "$work"/S/run_hdf5_plt_cnt_*; do
  for q in "$d"/*.q8; do
    if ! cmp -s "$q" "$work/SM/$(basename "$d")/$(basename "$q")"; then
      echo "FAIL $q differs when converted under mpirun"
      failed=1
    fi
  done
done
"$bin/amrcast-render" "$work/S" --size 48 -o "$work/serial.exr"
timeout 120 mpiexec --oversubscribe -np 3 "$bin/amrcast-render" "$work/S" --size 48 \
  -o "$work/mpi.exr" </dev/null
for i in 0 1 2 3 4 5 6; do
  f="$(printf %04d "$i")"
  if [[ ! -e "$work/mpi-$f.exr" ]]; then
    echo "FAIL frame $i was not written under mpirun"
    failed=1
    continue
  fi
  out="$("$bin/amrcast-report" compare "$work/serial-$f.exr" "$work/mpi-$f.exr")"
  if [[ "$out" != *"max error 0 "* ]]; then
    echo "FAIL frame $i differs: $out"
    failed=1
  fi
done
[[ $failed -eq 0 ]] && echo "the series converted and its 7 frames rendered under mpirun -np 3 equal the one-process ones"
exit $failed
