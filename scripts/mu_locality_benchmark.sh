#!/usr/bin/env bash
# Which encoder makes the LED-VAE's mu local (issue 30)? The LED-VAE (default preset) trained with each
# --encoder for the same wall-clock budget, side by side (one thread each), on
#   - the FLAME-template population of scripts/locality_benchmark.sh (regions correlated by 0.6, tangential
#     motion 1.9x the normal; 1,000 subjects, 1000 mm per unit), and
#   - with ICT=DIR (the samples/ folder of scripts/ict_population.sh: the ICT Face Model Light carried onto
#     the FLAME template, 4000 mm per unit), a population from real light-stage statistics;
# then on each model `study locality` (mu's off-diagonal share, corr(mu, zhat)), and on the FLAME
# population one cohort per region (200 subjects, cases +1 sd of the region's factor 1, so no vertex outside
# the region differs between the groups) and NULLS cohorts without a difference (delta 0), each encoded
# with every model's mu and with zhat and compared (`study compare`, BH q < 0.05; nulls: the share of
# region tests with p < 0.05). Prints the tables; not part of the test suite.
#   [ICT=DIR] [NULLS=20] scripts/mu_locality_benchmark.sh OUT_DIR [MINUTES] ["ENCODERS"]
set -euo pipefail
out="${1:?usage: scripts/mu_locality_benchmark.sh OUT_DIR [MINUTES] [ENCODERS]}"
minutes="${2:-12}"
read -r -a encoders <<< "${3:-spiral local region-spiral}"
nulls="${NULLS:-20}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
template=(--template "$templates/head_flame5023.ply" --palette "$templates/head_flame5023.regions.csv" --include-contours)
population=(--region-correlation 0.6 --tangential 1.9)
mkdir -p "$out" && cd "$out"

# Trains one LED-VAE per encoder on a prepared model (copied per encoder), side by side.
train_encoders() {
  local prepared="$1" prefix="$2"
  for e in "${encoders[@]}"; do
    local m="$prefix-$e"
    if [[ ! -f "$m/network.pt" ]]; then
      rm -rf "$m" && cp -r "$prepared" "$m"
      "$ledvae" --quiet train --model "$m" --arch led-vae --encoder "$e" --max-minutes "$minutes" --epochs 200 --threads 1 \
        > "$m.out" 2> "$m.log" &
    fi
  done
  wait
  for e in "${encoders[@]}"; do
    local m="$prefix-$e"
    [[ -d "$m-locality" ]] || "$ledvae" --quiet study locality --model "$m" --out "$m-locality" --force > /dev/null
    python3 - "$m" <<'PY'
import csv, json, sys
m = sys.argv[1]
t = json.load(open(f"{m}/model.json"))["training"]
saved = [r for r in csv.DictReader(open(f"{m}/train_log.csv")) if int(r["epoch"]) == t["weights_epoch"]][0]
s = json.load(open(f"{m}-locality/summary.json"))
mu = [c for c in s["codes"] if c["codes"] == "mu"][0]
short = t.get("val_mu_locality", {}).get("off_diagonal_share", float("nan"))
print(f'{m}: encoder {t["encoder"]}, {t["epochs_completed"]} epochs ({t["stopped_by"]}), val error / distance to mean '
      f'{float(saved["val_relative_error"]):.3f} (epoch {t["weights_epoch"]}); mu off-diagonal {100 * mu["off_diagonal_share"]:.1f} % '
      f'(train\'s short form {100 * short:.1f} %), largest leak {mu["largest_leak"]:.3f} sd '
      f'({mu["largest_leak_from"]} -> {mu["largest_leak_to"]}), smallest corr(mu, zhat) {s["smallest_agreement"]:.3f}')
PY
  done
}

[[ -d pop ]] || "$ledvae" --quiet synth "${template[@]}" --subjects 1000 --seed 21 "${population[@]}" --out pop
[[ -d prepared-flame ]] || "$ledvae" --quiet prepare "${template[@]}" --subjects pop/subjects.csv --mm-per-unit 1000 \
  --out prepared-flame --force > /dev/null
train_encoders prepared-flame flame

# Cohorts: one per region with a +1 sd change of its factor 1, and null cohorts.
compare_cohort() {  # cohort folder, codes name, model (empty: zhat)
  local c="$1" codes="$2" model="$3" kind=mu
  [[ -n $model ]] || { model="flame-${encoders[0]}"; kind=eigenprojection; }
  [[ -f "$c/compare-$codes/results.csv" ]] && return
  "$ledvae" --quiet encode --model "$model" --codes "$kind" --subjects "$c/subjects.csv" --out "$c/$codes.csv" > /dev/null
  "$ledvae" --quiet study compare --codes "$c/$codes.csv" --subjects "$c/subjects.csv" --group group --reference control \
    --permutations 0 --out "$c/compare-$codes" --force > /dev/null
}
regions=$(tail -n +2 "$templates/head_flame5023.regions.csv" | cut -d, -f1)
printf '%s\n' "codes,cohort,changed_region,q_changed,false_regions,region_tests,p_below_0.05" > cohorts.csv
seed=500
for region in $regions null:$(seq -s ' null:' 1 "$nulls"); do
  seed=$((seed + 1))
  c="cohort-${region/:/-}"
  if [[ $region == null:* ]]; then shift_region=$(echo "$regions" | head -n 1); delta=0; changed=none
  else shift_region=$region; delta=1; changed=$region; fi
  [[ -d $c ]] || "$ledvae" --quiet synth "${template[@]}" --subjects 200 --seed "$seed" "${population[@]}" \
    --shift "$shift_region:1:$delta" --out "$c"
  for codes in zhat "${encoders[@]/#/mu-}"; do
    model=""
    [[ $codes == mu-* ]] && model="flame-${codes#mu-}"
    compare_cohort "$c" "$codes" "$model"
    python3 - "$c/compare-$codes/results.csv" "$changed" "$codes" "$c" >> cohorts.csv <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
changed = [r for r in rows if r["region"] == sys.argv[2]]
q = f'{float(changed[0]["q"]):.3g}' if changed else ""
others = [r["region"] for r in rows if r["region"] != sys.argv[2] and float(r["q"]) < 0.05]
nominal = sum(float(r["p"]) < 0.05 for r in rows if r["region"] != sys.argv[2])
print(f'{sys.argv[3]},{sys.argv[4]},{sys.argv[2]},{q},{" ".join(others)},{sum(r["region"] != sys.argv[2] for r in rows)},{nominal}')
PY
  done
done
python3 - <<'PY'
import csv
from collections import defaultdict
rows = list(csv.DictReader(open("cohorts.csv")))
by = defaultdict(list)
for r in rows: by[r["codes"]].append(r)
print("| codes | changed region found (q < 0.05) | largest q of the changed region | cohorts with more than one other region flagged | other regions flagged | null region tests with p < 0.05 |")
print("|---|---|---|---|---|---|")
for codes, rs in by.items():
    shifted = [r for r in rs if r["changed_region"] != "none"]
    null = [r for r in rs if r["changed_region"] == "none"]
    found = sum(float(r["q_changed"]) < 0.05 for r in shifted)
    worst = max(float(r["q_changed"]) for r in shifted) if shifted else float("nan")
    flagged = [len(r["false_regions"].split()) for r in shifted]
    tests = sum(int(r["region_tests"]) for r in null)
    below = sum(int(r["p_below_0.05"]) for r in null)
    print(f'| {codes} | {found} of {len(shifted)} | {worst:.2g} | {sum(f > 1 for f in flagged)} | {sum(flagged)} | '
          f'{below} of {tests} ({100 * below / max(1, tests):.1f} %) |')
PY

if [[ -n "${ICT:-}" ]]; then
  [[ -d prepared-ict ]] || "$ledvae" --quiet prepare "${template[@]}" --data "$ICT" --mm-per-unit 4000 --out prepared-ict --force > /dev/null
  train_encoders prepared-ict ict
fi
