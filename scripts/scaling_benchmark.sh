#!/usr/bin/env bash
# Issue 34's scaling figures on this machine:
#   1. data-parallel training: `ledvae bench --network` on the FLAME template (LED-VAE, reference preset, batch 16) as
#      one process and as two ranks on localhost, one thread each (the same run, the same BLAS), with the all-reduce
#      of the gradient and the model of the scaling to 8, 32 and 128 nodes that rank 0 prints;
#   2. cohort registration: N raw phantom scans (re-meshed, noise, two holes, own pose; 40 distinct, hard-linked)
#      registered by one process and by `mpirun -n 2`, one thread each, scans per minute and whether the outputs
#      are identical (every file byte for byte; registration.csv but its seconds column).
#   scripts/scaling_benchmark.sh [SCANS] [WORK_DIR]   (defaults 200, /tmp/ledvae-scaling; about 10 minutes)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
scans=${1:-200}
work=${2:-/tmp/ledvae-scaling}
mkdir -p "$work" && cd "$work"
T="$templates/head_flame5023.ply" P="$templates/head_flame5023.regions.csv"
[[ -f "$T" ]] || { echo "needs $T (../shared beside the checkout)" >&2; exit 1; }
blas=$(readlink -f "$(ldconfig -p | awk '/libblas.so.3 / {print $NF; exit}')")
echo "BLAS: $blas"

bench=(bench --template "$T" --palette "$P" --include-contours --eigen-k 45 --subjects 40 --repeats 1 --network --iterations 10
       --batch-size 16 --threads 1)
echo "== data-parallel training iteration (FLAME, LED-VAE, batch 16, 1 thread a rank)"
$ledvae --quiet "${bench[@]}" --json one.json | grep -A6 "training iteration"
port=$((29500 + RANDOM % 1000))
$ledvae --quiet "${bench[@]}" --world-size 2 --rank 1 --master "127.0.0.1:$port" --json rank1.json > /dev/null &
$ledvae --quiet "${bench[@]}" --world-size 2 --rank 0 --master "127.0.0.1:$port" --json two.json | grep -A6 "training iteration"
wait

echo "== cohort registration ($scans raw phantom scans, 1 thread a rank)"
phantom_cohort phantom
rm -rf scans && mkdir scans
raw=(phantom/raw/*.ply)
for ((i = 0; i < scans; i++)); do ln "${raw[i % ${#raw[@]}]}" "scans/scan_$(printf %06d "$i").ply"; done
rm -rf one two
timed() {  # label, then the command; prints scans per minute
  local label=$1; shift
  local start=$(date +%s.%N)
  "$@" > /dev/null 2>&1
  local seconds=$(echo "$(date +%s.%N) - $start" | bc)
  printf "%s: %.1f s, %.1f scans/min\n" "$label" "$seconds" "$(echo "$scans * 60 / $seconds" | bc -l)"
}
timed "1 process" $ledvae --quiet register --model phantom/model --scans scans --out one --threads 1
timed "mpirun -n 2" mpirun --allow-run-as-root --oversubscribe -n 2 $ledvae --quiet register --model phantom/model --scans scans --out two --threads 1
different=0
for f in one/*; do
  name=$(basename "$f")
  if [[ "$name" == registration.csv ]]; then
    cmp -s <(cut -d, -f1-10,12- "$f") <(cut -d, -f1-10,12- "two/$name") || { echo "differs: $name"; different=1; }
  else
    cmp -s "$f" "two/$name" || { echo "differs: $name"; different=1; }
  fi
done
echo "outputs identical: $([[ $different == 0 ]] && echo yes || echo no) ($(ls one | wc -l) files)"
