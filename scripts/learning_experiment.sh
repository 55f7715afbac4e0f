#!/usr/bin/env bash
# The encoder issue's learning experiment: a synthetic population with known factors on the FLAME
# template, the LED-VAE and a plain VAE trained the same way, then reconstruction on the test split,
# how the codes carry the true factors (evaluate --factors) and the traversal study (--factors).
# About 20 minutes per model on one free core of this 2-core machine; not part of the test suite.
#   scripts/learning_experiment.sh OUT_DIR [EPOCHS]
set -euo pipefail
out="${1:?usage: scripts/learning_experiment.sh OUT_DIR [EPOCHS]}"
epochs="${2:-60}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
mkdir -p "$out" && cd "$out"
[[ -d pop ]] || "$ledvae" --quiet synth --template "$templates/head_flame5023.ply" --palette "$templates/head_flame5023.regions.csv" \
  --include-contours --subjects 1000 --seed 11 --factors-per-region 3 --out pop
common=(--epochs "$epochs" --batch-size 4 --lr 1e-3 --lr-decay 20:0.5 --alpha 0 --threads "${THREADS:-1}")
for arch in led-vae vae; do
  "$ledvae" --quiet prepare --template "$templates/head_flame5023.ply" --palette "$templates/head_flame5023.regions.csv" \
    --include-contours --eigen-k 45 --subjects pop/subjects.csv --out "$arch" --force
  if [[ $arch == led-vae ]]; then extra=(--eta1 0.5 --eta2 0.05); else extra=(); fi
  "$ledvae" --quiet train --model "$arch" --arch "$arch" "${common[@]}" "${extra[@]}"
  "$ledvae" evaluate --model "$arch" --factors pop/factors.csv --json "$arch-evaluate.json" | tee "$arch-evaluate.txt"
  "$ledvae" study traversals --model "$arch" --factors pop/factors.csv --out "$arch-traversals" --force --threads "${THREADS:-1}" \
    | tee "$arch-traversals.txt"
done
