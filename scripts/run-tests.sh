#!/usr/bin/env bash
# The whole test suite: set up and build (warnings are errors) and run every test with CTest,
# MPI cases under mpiexec included; then the same suite built with AddressSanitizer and
# UndefinedBehaviorSanitizer, MPI cases included (without leak checking for those, see below).
# (Warnings are errors in the first build; the sanitizer build is for what happens at run time.)
# AMRCAST_SKIP_SANITIZERS=1 skips the second pass for a quick local run. The sanitizer build has
# -g1 debug information (line tables, enough for the reports' stack traces): it compiles 12–19%
# faster than -g (levels_vdb.cc 88 → 77 s, raycaster_test.cc 19.8 → 16.0 s on a 2-core machine).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AMRCAST_BUILD:-$root/build}"
"$root/scripts/build.sh" -DAMRCAST_WERROR=ON
(cd "$build" && ctest --output-on-failure --parallel "$(nproc)" --timeout 600)
if [[ "${AMRCAST_SKIP_SANITIZERS:-0}" != 1 ]]; then
  echo "== ASan + UBSan =="
  AMRCAST_BUILD="${AMRCAST_ASAN_BUILD:-$root/build-asan}" "$root/scripts/build.sh" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1" \
    -DAMRCAST_SANITIZE=ON -DAMRCAST_BUILD_BENCH=OFF -DAMRCAST_WERROR=OFF
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  asan="${AMRCAST_ASAN_BUILD:-$root/build-asan}"
  mpi='^mpi_|^example_04-parallel'
  # Everything but MPI with LeakSanitizer on; then the MPI cases with it off: Open MPI dlcloses its
  # components at MPI_Finalize, so their allocations' stacks end in "<unknown module>" and no
  # suppression by library can name them (open-mpi/ompi#12584). Address and UB checks stay on.
  # LeakSanitizer's own stop-the-world tracer now and then crashes at a process's exit ("Tracer
  # caught signal 11 … LeakSanitizer has encountered a fatal error", google/sanitizers#1353):
  # not a leak and not a test's failure. Only then are the failed tests run once more.
  if ! (cd "$asan" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
    ctest --output-on-failure --parallel "$(nproc)" --timeout 1200 -E "$mpi"); then
    log="$asan/Testing/Temporary/LastTest.log"
    grep -q "LeakSanitizer has encountered a fatal error" "$log" || exit 1
    # By name: CTest's numbers of gtest-discovered tests change between invocations.
    failed=$(cut -d: -f2- "$asan/Testing/Temporary/LastTestsFailed.log" | paste -sd'|')
    echo "== LeakSanitizer's tracer crashed (google/sanitizers#1353): once more: $failed =="
    (cd "$asan" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
      ctest --output-on-failure --timeout 1200 -R "^($failed)\$")
  fi
  (cd "$asan" && ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 \
    ctest --output-on-failure --timeout 1200 -R "$mpi")
fi
