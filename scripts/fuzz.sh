#!/usr/bin/env bash
# Fuzzes every reader of user files (tests/fuzz/*_fuzzer.cpp) with libFuzzer under AddressSanitizer and
# UndefinedBehaviorSanitizer, MINUTES each, starting from tests/fuzz/corpus/<target>/.
#   scripts/fuzz.sh [MINUTES] [TARGET...]        (default: 5 minutes, every target; 0: replay the corpus only)
#   LEDVAE_FUZZ_MERGE=1 scripts/fuzz.sh ...       also merge the inputs that add coverage into tests/fuzz/corpus
# Needs clang-14 and libFuzzer (Debian: clang-14 libfuzzer-14-dev; ./setup.sh fuzz installs them). Writes
# build-fuzz/ (instrumented analysis libraries and one executable per target), build-fuzz/findings/<target>/
# (crash-*, leak-*, oom-*, timeout-* inputs: each becomes a corpus file and a regression test) and prints,
# per target, the executions, the coverage (edges) and the findings.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
minutes=${1:-5}
shift || true
seconds=$(awk -v m="$minutes" 'BEGIN { s = int(m * 60); print (s > 0 ? s : 0) }')
if [ "$seconds" -gt 0 ]; then budget=(-max_total_time="$seconds"); else budget=(-runs=0); fi
build=${LEDVAE_FUZZ_BUILD:-$root/build-fuzz}
if [ $# -gt 0 ]; then targets=("$@"); else
  targets=(); for f in "$root"/tests/fuzz/*_fuzzer.cpp; do n=$(basename "$f" _fuzzer.cpp); targets+=("$n"); done
fi
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -DLEDVAE_FUZZERS=ON -DLEDVAE_BUILD_TESTS=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j"$(nproc)" -- --no-print-directory > "$build.build.log" 2>&1 || { tail -50 "$build.build.log"; exit 1; }
printf '%-10s %12s %10s %8s %9s\n' target executions exec/s edges findings
for t in "${targets[@]}"; do
  work="$build/corpus/$t" findings="$build/findings/$t"
  mkdir -p "$work" "$findings"
  cp -n "$root/tests/fuzz/corpus/$t"/* "$work/" 2>/dev/null || true
  # -rss_limit_mb also bounds single allocations: a reader that allocates what a header claims is a finding.
  ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions="$root/tests/fuzz/lsan.supp" UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$build/tests/fuzz/${t}_fuzzer" "$work" "${budget[@]}" -artifact_prefix="$findings/" \
    -max_len=65536 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -close_fd_mask=3 > "$build/$t.log" 2>&1 || true
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/$t.log" | tail -1 | grep -o '[0-9]*$' || echo 0)
  speed=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$build/$t.log" | tail -1 | grep -o '[0-9]*$' || echo 0)
  edges=$(grep -o 'cov: [0-9]*' "$build/$t.log" | tail -1 | grep -o '[0-9]*' || echo 0)
  found=$(find "$findings" -type f | wc -l)
  printf '%-10s %12s %10s %8s %9s\n' "$t" "$runs" "$speed" "$edges" "$found"
  if [ "${LEDVAE_FUZZ_MERGE:-0}" = 1 ]; then
    "$build/tests/fuzz/${t}_fuzzer" -merge=1 "$root/tests/fuzz/corpus/$t" "$work" > "$build/$t.merge.log" 2>&1 || true
  fi
done
echo "logs: $build/<target>.log; findings: $build/findings/"
