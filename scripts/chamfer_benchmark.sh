#!/usr/bin/env bash
# The generation metrics' cost at the paper's scale (issue 11): two synthetic FLAME populations of N
# meshes (default 600, the size of a test split; correlated regions, 4000 mm per unit), scored against
# each other with `evaluate --samples --reference` (2,048 points per cloud, the three Chamfer matrices =
# N(N-1)/2 + N^2 + N(N-1)/2 pairs, then MMD-CD, COV, 1-NNA and JSD) on THREADS threads (default 2).
# Prints the wall time, the peak RSS and the metrics. Not part of the test suite.
#   scripts/chamfer_benchmark.sh OUT_DIR [N] [THREADS]
set -euo pipefail
out="${1:?usage: scripts/chamfer_benchmark.sh OUT_DIR [N] [THREADS]}"
n="${2:-600}"
threads="${3:-2}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
mkdir -p "$out" && cd "$out"
for seed in 1 2; do
  [[ -d "pop$seed-$n" ]] || "$ledvae" --quiet synth --template "$templates/head_flame5023.ply" --palette "$templates/head_flame5023.regions.csv" \
    --include-contours --subjects "$n" --seed "$seed" --region-correlation 0.5 --smooth 20 --out "pop$seed-$n" > /dev/null
done
/usr/bin/time -f "%e s wall, peak RSS %M KiB" -o time.txt "$ledvae" --quiet evaluate --samples "pop1-$n/meshes" --reference "pop2-$n/meshes" \
  --mm-per-unit 4000 --threads "$threads" --json "chamfer-$n.json" > "evaluate-$n.txt"
cat "evaluate-$n.txt"
echo "n = $n, $threads threads: $(cat time.txt) (pairs: $((n * (n - 1) + n * n)))"
