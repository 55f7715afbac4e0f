#!/usr/bin/env bash
# The training-defaults benchmark and the signed-distance learning experiment (issue 15): a synth
# population of the FLAME template, prepared with one displacement field, trained with the default
# preset for a wall-clock budget, then evaluated on the test split (reconstruction ÷ mean distance to
# the mean shape, how the codes carry the true factors, and how 0.2 mm of vertex noise moves them).
# train_log.csv holds the validation curve
# (val_relative_error against the cumulative seconds). Not part of the test suite.
#   scripts/training_budget.sh OUT_DIR [MINUTES] [SIGNED_DISTANCE] [SYNTH OPTIONS...]
# TRAIN_OPTIONS adds train options (e.g. TRAIN_OPTIONS="--arch led-vae" for the paper's model; the default is led-ae).
#   e.g. scripts/training_budget.sh /tmp/budget 20 xyz
#        scripts/training_budget.sh /tmp/tangential 10 norm --tangential 1.9
set -euo pipefail
out="${1:?usage: scripts/training_budget.sh OUT_DIR [MINUTES] [SIGNED_DISTANCE] [SYNTH OPTIONS...]}"
minutes="${2:-20}"
variant="${3:-xyz}"
shift $(( $# < 3 ? $# : 3 ))
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
template=(--template "$templates/head_flame5023.ply" --palette "$templates/head_flame5023.regions.csv" --include-contours)
mkdir -p "$out" && cd "$out"
[[ -d pop ]] || "$ledvae" --quiet synth "${template[@]}" --subjects 1000 --seed 11 "$@" --out pop
model="model-$variant"
"$ledvae" --quiet prepare "${template[@]}" --subjects pop/subjects.csv --signed-distance "$variant" --mm-per-unit 1000 \
  --out "$model" --force
"$ledvae" --quiet train --model "$model" --max-minutes "$minutes" --epochs 200 --threads "${THREADS:-0}" ${TRAIN_OPTIONS:-} 2> "$model-train.log"
tail -n 3 "$model-train.log"
"$ledvae" evaluate --model "$model" --factors pop/factors.csv --retest-noise-mm 0.2 --json "$model-evaluate.json" | tee "$model-evaluate.txt"
