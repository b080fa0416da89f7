#!/usr/bin/env bash
# The whole test suite: set up and build (warnings are errors), then run every test with CTest.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AMRCAST_BUILD:-$root/build}"
"$root/scripts/build.sh" -DAMRCAST_WERROR=ON
cd "$build"
ctest --output-on-failure --parallel "$(nproc)" --timeout 600
