#!/usr/bin/env bash
# The test suite built with AddressSanitizer + UndefinedBehaviorSanitizer (GCC; the subset with clang-14).
#   scripts/sanitize.sh [CTEST ARGS...]            the whole suite, in build-asan/ (e.g. -R 'Ply|Npy' for a part)
#   scripts/sanitize.sh --subset [CTEST ARGS...]   the analysis layers' tests only (readers, geometry and
#                                                  registration, genetics, statistics, the fuzz corpus), in
#                                                  build-asan-subset/: what `./setup.sh test` (and so CI) runs after the
#                                                  Release suite, about ten minutes on 2 cores
# Any sanitizer report fails the test that triggered it (halt_on_error); every test's time limit is ten
# times the Release one. LibTorch and VTK are not instrumented. The whole suite runs with detect_leaks=0
# (LibTorch's and VTK's exit-time allocations are not ours); the subset, which has no LibTorch, also finds
# leaks (tests/fuzz/lsan.supp lists VTK's own). Every out-of-bounds access, use-after-free and undefined
# operation in our code is reported. The whole suite takes about ten times the Release suite (two hours on
# 2 cores; the demo report alone near 50 min), so CI runs the subset; see docs/hardening.md for the last
# complete run.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
subset=0
if [[ "${1:-}" == --subset ]]; then subset=1; shift; fi
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
link="-fsanitize=address,undefined"
if ((subset)); then
  build=${LEDVAE_ASAN_SUBSET_BUILD:-$root/build-asan-subset}
  # clang-14 at -O1 -g1: the instrumented analysis layers build in a few minutes (GCC's ASan build of the same
  # took over half an hour on 2 cores), with line numbers in every report.
  export CC=clang-14 CXX=clang++-14
  options=(-DLEDVAE_ANALYSIS_ONLY=ON -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG")
  leaks="detect_leaks=1"
  export LSAN_OPTIONS="suppressions=$root/tests/fuzz/lsan.supp:print_suppressions=0"
else
  build=${LEDVAE_ASAN_BUILD:-$root/build-asan}
  options=()
  leaks="detect_leaks=0"
fi
started=$(date +%s)
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLEDVAE_TEST_TIMEOUT_SCALE=10 -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="$link" -DCMAKE_SHARED_LINKER_FLAGS="$link" -DCMAKE_MODULE_LINKER_FLAGS="$link" "${options[@]}" \
  > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
echo "sanitized build ($( ((subset)) && echo "analysis subset" || echo "whole suite")) in $build"
cmake --build "$build" -j"$(nproc)" -- --no-print-directory > "$build.build.log" 2>&1 || { tail -80 "$build.build.log"; exit 1; }
echo "built in $(( $(date +%s) - started )) s"
export ASAN_OPTIONS=$leaks:halt_on_error=1:abort_on_error=1:detect_odr_violation=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
cd "$build"
status=0
if [[ -n "${DISPLAY:-}" ]] || ((subset)); then ctest --output-on-failure -j"$(nproc)" "$@" || status=$?; else
  xvfb-run -a -s "-screen 0 1280x1024x24" ctest --output-on-failure -j"$(nproc)" "$@" || status=$?; fi
echo "sanitized $( ((subset)) && echo subset || echo suite): $(( $(date +%s) - started )) s in all, exit $status"
exit $status
