#!/usr/bin/env bash
# A population from a public statistical shape model whose samples may be shared: the ICT Face Model Light
# (USC ICT, MIT licence; github.com/ICT-VGL/ICT-FaceKit, 100 identity PCA modes of light-stage scans) carried
# into the released FLAME-topology template (`ledvae transfer-pca`) and sampled with `ledvae sample`.
#   scripts/ict_population.sh FACEKIT_DIR OUT_DIR [SUBJECTS]
# Writes OUT_DIR/ict_pca (the source model folder, centimetres, with its 68 landmark vertices), OUT_DIR/flame_pca
# (the model on the FLAME template, 4000 mm per unit, with support.csv; carried with the 51 iBUG landmarks 18-68
# both models name, so the two correspond there) and OUT_DIR/samples (SUBJECTS meshes, default 600, seed 11).
set -euo pipefail
facekit="${1:?usage: scripts/ict_population.sh FACEKIT_DIR OUT_DIR [SUBJECTS]}"
out="${2:?usage: scripts/ict_population.sh FACEKIT_DIR OUT_DIR [SUBJECTS]}"
subjects="${3:-600}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
mkdir -p "$out"
[[ -f "$out/ict_pca/landmarks.csv" ]] || python3 "$here/scripts/ict_pca_model.py" "$facekit" "$out/ict_pca"
"$ledvae" transfer-pca --pca-model "$out/ict_pca" --template "$templates/head_flame5023.ply" --mm-per-unit 4000 \
  --source-mm-per-unit 10 --source-landmarks "$out/ict_pca/landmarks.csv" --template-landmarks "$templates/head_flame5023.landmarks.csv" \
  --out "$out/flame_pca" --force
"$ledvae" --quiet sample --pca-model "$out/flame_pca" --subjects "$subjects" --seed 11 --out "$out/samples" --force
