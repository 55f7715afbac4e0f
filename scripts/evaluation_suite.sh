#!/usr/bin/env bash
# The paper's evaluation (issue 11) on the learning experiment's population and settings: a synthetic
# population with known factors on the FLAME template (1,000 subjects, 3 factors per region, seed 11),
# prepared at 4000 mm per unit (a 152 mm adult head; see flame_benchmark_setup.sh on FLAME's units),
# LED-VAE (eta 0.5 / 0.05) and the plain VAE trained the same way (batch 4, Adam 1e-3 halved every 20
# epochs, alpha 0), then every metric of `evaluate` (reconstruction, diversity, specificity, generation
# in both protocols, VP, MIG/DCI) and the training time from train_log.csv. Prints a Markdown table.
# About 25 minutes per model and 10 per evaluation on one core of this 2-core machine; not in the suite.
#   scripts/evaluation_suite.sh OUT_DIR [EPOCHS]
set -euo pipefail
out="${1:?usage: scripts/evaluation_suite.sh OUT_DIR [EPOCHS]}"
epochs="${2:-60}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
threads="${THREADS:-2}"
mkdir -p "$out" && cd "$out"
[[ -d pop ]] || "$ledvae" --quiet synth --template "$templates/head_flame5023.ply" --palette "$templates/head_flame5023.regions.csv" \
  --include-contours --subjects 1000 --seed 11 --factors-per-region 3 --out pop
common=(--epochs "$epochs" --batch-size 4 --lr 1e-3 --lr-decay 20:0.5 --alpha 0 --threads "$threads")
json_number() { grep -o "\"$2\": *[-0-9.e+]*" "$1" | head -1 | awk -F: '{ printf "%.4g", $2 }'; }
rows=()
for arch in led-vae vae; do
  if [[ ! -f "$arch/model.json" ]] || ! grep -q '"training"' "$arch/model.json"; then
    "$ledvae" --quiet prepare --template "$templates/head_flame5023.ply" --palette "$templates/head_flame5023.regions.csv" \
      --include-contours --eigen-k 45 --subjects pop/subjects.csv --mm-per-unit 4000 --out "$arch" --force
    if [[ $arch == led-vae ]]; then extra=(--eta1 0.5 --eta2 0.05); else extra=(); fi
    "$ledvae" --quiet train --model "$arch" --arch "$arch" "${common[@]}" "${extra[@]}"
  fi
  train_minutes=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "seconds") c = i; next } { s += $c } END { printf "%.1f", s / 60 }' "$arch/train_log.csv")
  "$ledvae" evaluate --model "$arch" --generation --vp --factors pop/factors.csv --threads "$threads" --json "$arch-evaluate.json" \
    | tee "$arch-evaluate.txt"
  "$ledvae" evaluate --model "$arch" --generation --reference-protocol --diversity-pairs 0 --specificity-samples 0 \
    --threads "$threads" --json "$arch-reference-protocol.json" > "$arch-reference-protocol.txt"
  e="$arch-evaluate.json" r="$arch-reference-protocol.json"
  gen() { python3 -c "import json,sys; print('%.4g' % json.load(open('$1'))['generation']['$2'])"; }
  rows+=("| $arch | $(json_number "$e" reconstruction_error) / $(json_number "$e" reconstruction_median) / $(json_number "$e" reconstruction_max) \
| $(json_number "$e" diversity) | $(json_number "$e" specificity) | $(gen "$e" mmd_cd) / $(gen "$r" mmd_cd) | $(gen "$e" coverage) / $(gen "$r" coverage) \
| $(gen "$e" one_nna_delta_percent) / $(gen "$r" one_nna_delta_percent) | $(gen "$e" jsd) / $(gen "$r" jsd) \
| $(python3 -c "import json; print('%.1f' % (100 * json.load(open('$e'))['vp']['accuracy']))") \
| $(python3 -c "import json; d = json.load(open('$e'))['disentanglement']; print('%.3f / %.3f / %.3f' % (d['mig'], d['dci_disentanglement'], d['region_dci_disentanglement']))") \
| $train_minutes |")
done
echo
echo "| model | reconstruction mean / median / max (mm) | diversity (mm) | specificity (mm) | MMD-CD (mm²) / authors' (units²) | COV / authors' | 1-NNA Δ% / authors' | JSD / authors' | VP % | MIG / DCI-D / region DCI-D | training (min) |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
