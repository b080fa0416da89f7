#!/usr/bin/env bash
# Writes docs/gallery.md: the pictures a user would put in a talk, each with the exact command
# that made it, from the default bow shock (amrcast-synth bowshock, converted with a derived
# speed). Usage: scripts/gallery.sh [--size N] [--out DIR]
#   --size N   image height in pixels (default 480; CI's smoke run uses 96)
#   --out DIR  where gallery.md and gallery/*.png go (default docs)
# Environment: AMRCAST_BUILD (default build/), AMRCAST_OUT (scratch, default out/).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
size=480
docs=docs
while [[ $# -gt 0 ]]; do
  case "$1" in
    --size) size="$2"; shift 2 ;;
    --out) docs="$2"; shift 2 ;;
    -h|--help) sed -n 2,7p "$0"; exit 0 ;;
    *) echo "gallery: unknown argument $1 (see --help)" >&2; exit 1 ;;
  esac
done
bin="${AMRCAST_BUILD:-$root/build}/bin"
work="${AMRCAST_OUT:-out}/gallery"
mkdir -p "$work" "$docs/gallery"
say() { echo "gallery: $*" >&2; }

say "synthesize and convert the bow shock"
"$bin/amrcast-synth" bowshock -q --force -o "$work/bowshock_hdf5_plt_cnt_0000"
"$bin/amrcast-convert" -q --force "$work/bowshock_hdf5_plt_cnt_0000" -o "$work/bowshock" \
  --derive 'speed=sqrt(velx^2+vely^2+velz^2)'

md="$docs/gallery.md.tmp"
cat >"$md" <<MD
# Gallery

Pictures of the default bow shock (\`amrcast-synth bowshock\`, 361 blocks in 7 levels) as a user
would make them for a talk, each with the exact command that made it. This page and its images
are written by \`scripts/gallery.sh\` (here at ${size} pixels high); CI's smoke run regenerates it
small. The dataset was converted with a derived speed:

\`\`\`sh
amrcast-synth bowshock -o bowshock_hdf5_plt_cnt_0000
amrcast-convert bowshock_hdf5_plt_cnt_0000 -o bowshock --derive 'speed=sqrt(velx^2+vely^2+velz^2)'
\`\`\`

MD

# picture NAME "TITLE" "WHAT IT SHOWS" amrcast-render options...
picture() {
  local name="$1" title="$2" text="$3"
  shift 3
  say "$name"
  "$bin/amrcast-render" "$work/bowshock" "$@" --size "${size}x${size}" --force \
    -o "$docs/gallery/$name.png"
  {
    echo "## $title"
    echo
    echo "$text"
    echo
    echo '```sh'
    echo "amrcast-render bowshock $* --size ${size}x${size} -o $name.png"
    echo '```'
    echo
    echo "![$title](gallery/$name.png)"
    echo
  } >>"$md"
}

view=(--eye 2.2,2.0,4.2 --look-at -0.1,0,0)
picture density-viridis "Density, viridis" \
  "Density on a perceptually uniform map, opacity rising with density, and its colour bar." \
  "${view[@]}" --cmap viridis --opacity ramp:0.03 --colorbar
picture density-magma-white "Density, magma on white" \
  "The same on a white background, as for a printed page: colours are sRGB display values." \
  "${view[@]}" --cmap magma --opacity ramp:0.03 --colorbar --background 1,1,1
picture pressure-log "Pressure on a log scale" \
  "Pressure spans three decades; a log scale places the map on them, and the bar's ticks too." \
  "${view[@]}" --var pres --cmap inferno --scale log --opacity ramp:0.04 --colorbar
picture density-surfaces "Sharp peaks: density surfaces" \
  "Two narrow opacity peaks make surfaces at density 1.5 and 3.2 (the shock and the stagnation region). Sharp peaks need fine samples: uniform sampling at the finest cell keeps the coarse blocks' point-sampling rings faint (pre-integration, issue #14, is to remove them)." \
  "${view[@]}" --cmap plasma --opacity peaks:1.5,3.2@0.05 --sampling uniform --shade --colorbar
picture overlay-finest "Blocks of the finest levels" \
  "The block overlay restricted to refine levels 5 to 7, over density: where the mesh resolves the shock." \
  "${view[@]}" --cmap cividis --opacity ramp:0.02 --overlay blocks:5-7 --overlay-color 1,0.3,0.2,0.9 --colorbar
picture slice-density "A slice with its blocks" \
  "A map of density on the plane z = 0, the blocks the plane cuts outlined: only those were loaded." \
  --slice z=0 --cmap viridis --overlay blocks --overlay-color 1,1,1,0.5 --colorbar
picture speed-derived "A derived variable" \
  "The speed, derived at conversion from the three velocity components, on the diverging map; opacity picks out the slowed flow behind the shock." \
  "${view[@]}" --var speed --cmap coolwarm --opacity peaks:0.35@0.3 --sampling uniform --colorbar

mv "$md" "$docs/gallery.md"
say "wrote $docs/gallery.md"
