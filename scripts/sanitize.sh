#!/usr/bin/env bash
# The whole test suite built with AddressSanitizer + UndefinedBehaviorSanitizer (GCC), in build-asan/.
#   scripts/sanitize.sh [CTEST ARGS...]      e.g. -R 'Ply|Npy' for a part
# Any sanitizer report fails the test that triggered it (halt_on_error); every test's time limit is ten
# times the Release one (the demo report once took 2,955 s of the former x6 limit). LibTorch and VTK are not
# instrumented; their own leaks at exit are not ours and are not reported (detect_leaks=0), every
# out-of-bounds access, use-after-free and undefined operation in our code is. Takes about ten times
# the Release suite (two hours on 2 cores; the demo report alone near 50 min), so it is not part of CI; see the README for the last clean run.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${LEDVAE_ASAN_BUILD:-$root/build-asan}
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLEDVAE_TEST_TIMEOUT_SCALE=10 -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_MODULE_LINKER_FLAGS="-fsanitize=address,undefined" > "$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j"$(nproc)"
export ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:abort_on_error=1:detect_odr_violation=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
cd "$build"
if [[ -n "${DISPLAY:-}" ]]; then ctest --output-on-failure "$@"; else
  xvfb-run -a -s "-screen 0 1280x1024x24" ctest --output-on-failure "$@"; fi
