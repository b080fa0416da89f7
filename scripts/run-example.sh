#!/usr/bin/env bash
# The main job on the built-in example: set up and build, synthesize the paper's bow-shock
# dataset (361 blocks of 8^3 cells in 7 levels), describe it, convert it (with the 513^3
# uniform mesh of dens), render it uniform and adaptive against the reference renderer, and
# print the storage and timing comparison.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AMRCAST_BUILD:-$root/build}"
out="${AMRCAST_OUT:-$root/out}"
size="${AMRCAST_SIZE:-512x512}"
"$root/scripts/build.sh" >/dev/null
mkdir -p "$out"
bin="$build/bin"
"$bin/amrcast-synth" bowshock -o "$out/bowshock_hdf5_plt_cnt_0000" --force
"$bin/amrcast-info" --check "$out/bowshock_hdf5_plt_cnt_0000"
echo
"$bin/amrcast-convert" "$out/bowshock_hdf5_plt_cnt_0000" -o "$out/bowshock" --uniform-vdb --uniform-vars dens --force
echo
"$bin/amrcast-report" storage "$out/bowshock" -o "$out/bowshock-storage.md" --csv "$out/bowshock-storage.csv"
echo
echo "## Rendering $size, one process ($(nproc) cores)"
view=(--size "$size" --eye 2.2,2.0,4.2 --look-at -0.1,0,0 --force)
"$bin/amrcast-render" "$out/bowshock" --reference --step-factor 0.25 "${view[@]}" \
  -o "$out/reference.exr" --timings "$out/reference.json"
printf '| case | render time | samples | PSNR vs reference |\n|---|---:|---:|---|\n'
for c in "uniform uniform" "adaptive uniform" "adaptive adaptive"; do
  read -r form sampling <<<"$c"
  name="$form-form-$sampling-sampling"
  "$bin/amrcast-render" "$out/bowshock" --form "$form" --sampling "$sampling" "${view[@]}" \
    -o "$out/$name.exr" --png "$out/$name.png" --timings "$out/$name.json"
  t=$(/usr/bin/python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print('%.3f s | %d' % (j['render_s'], j['samples']))" "$out/$name.json")
  p=$("$bin/amrcast-report" compare "$out/reference.exr" "$out/$name.exr" | awk '{print $2 " dB, SSIM " $5}')
  echo "| $form form, $sampling sampling | $t | $p |"
done
echo
echo "Images: $out/*.png"
