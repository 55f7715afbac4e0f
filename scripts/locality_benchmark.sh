#!/usr/bin/env bash
# The locality benchmark (issue 14): a FLAME-template synth population whose regions are correlated
# (r = 0.6 between same-index factors of any two regions, tangential motion 1.9x the normal), prepared
# with the default field, trained for a wall-clock budget as the LED-VAE (default preset) and as led-ae
# side by side (one thread each), then
#   - study locality on each model (eigenprojection and mu codes; corr(mu, zhat) on the test split);
#   - one cohort per region (200 subjects, cases +1 sd of the region's factor 1, so no vertex outside the
#     region differs between the groups), encoded with the default codes and with each model's mu, and
#     `study compare` on each: the changed region's q and every other region with q < 0.05.
# Not part of the test suite.   scripts/locality_benchmark.sh OUT_DIR [MINUTES]
set -euo pipefail
out="${1:?usage: scripts/locality_benchmark.sh OUT_DIR [MINUTES]}"
minutes="${2:-20}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
template=(--template "$templates/head_flame5023.ply" --palette "$templates/head_flame5023.regions.csv" --include-contours)
population=(--region-correlation 0.6 --tangential 1.9)
mkdir -p "$out" && cd "$out"
[[ -d pop ]] || "$ledvae" --quiet synth "${template[@]}" --subjects 1000 --seed 21 "${population[@]}" --out pop
for arch in led-vae led-ae; do
  if [[ ! -f "model-$arch/network.pt" ]]; then
    "$ledvae" --quiet prepare "${template[@]}" --subjects pop/subjects.csv --mm-per-unit 1000 --out "model-$arch" --force > /dev/null
    "$ledvae" --quiet train --model "model-$arch" --arch "$arch" --max-minutes "$minutes" --epochs 200 --threads 1 \
      > "train-$arch.out" 2> "train-$arch.log" &
  fi
done
wait
for arch in led-vae led-ae; do
  tail -n 2 "train-$arch.log" 2>/dev/null || true
  "$ledvae" --quiet study locality --model "model-$arch" --out "locality-$arch" --force | tee "locality-$arch.txt"
done
regions=$(tail -n +2 "$templates/head_flame5023.regions.csv" | cut -d, -f1)
printf '%s\n' "codes,changed_region,q_changed,false_regions" > cohorts.csv
seed=500
for region in $regions; do
  c="cohort-$region"
  seed=$((seed + 1))
  [[ -d $c ]] || "$ledvae" --quiet synth "${template[@]}" --subjects 200 --seed "$seed" "${population[@]}" --shift "$region:1:1" --out "$c"
  for codes in eigenprojection mu-led-vae; do
    model=model-led-vae
    kind=${codes%%-*}
    "$ledvae" --quiet encode --model "$model" --codes "$kind" --subjects "$c/subjects.csv" --out "$c/$codes.csv" > /dev/null
    "$ledvae" --quiet study compare --codes "$c/$codes.csv" --subjects "$c/subjects.csv" --group group --reference control \
      --permutations 0 --out "$c/compare-$codes" --force > /dev/null
    python3 - "$c/compare-$codes/results.csv" "$region" "$codes" >> cohorts.csv <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
changed = [r for r in rows if r["region"] == sys.argv[2]][0]
others = [r["region"] for r in rows if r["region"] != sys.argv[2] and float(r["q"]) < 0.05]
print(f'{sys.argv[3]},{sys.argv[2]},{float(changed["q"]):.3g},{" ".join(others)}')
PY
  done
done
column -s, -t cohorts.csv
