#!/usr/bin/env bash
# Installs the packages (if missing), configures and builds amrcast into ${AMRCAST_BUILD:-build}.
# Extra arguments go to CMake's configure step.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AMRCAST_BUILD:-$root/build}"
"$root/scripts/install-deps.sh"
# ccache keyed on paths relative to the checkout, so that another clone of the same tree (CI's
# fresh clone on this machine, a second worktree) reuses the objects already compiled.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
elif [[ $# -gt 0 ]]; then
  cmake "$build" "$@" >/dev/null
fi
cmake --build "$build" --parallel "$(nproc)"
