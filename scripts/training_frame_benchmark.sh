#!/usr/bin/env bash
# Which frame should a model be trained in (issue 16: prepare --align-training none | procrustes)?
#   scripts/training_frame_benchmark.sh [WORK_DIR]     (default /tmp/ledvae-frame-bench; about 30 min on 2 cores)
# Real training meshes come out of a registration in their camera's pose, not in one common frame. The
# benchmark takes the FLAME population of flame_benchmark_setup.sh (400 faces, about 5 mm from the mean),
# moves every mesh by a random rigid motion (up to 10 degrees about each axis and 5 mm along each),
# prepares and trains a default model in both frames on the moved meshes and on the unmoved ones (as
# synthesised: already in one frame), and measures (1) the test reconstruction error (`evaluate`), and (2) how far the codes of a test face
# move when only its pose changes: the eigenprojection codes (`encode`, its default --align model) of
# the unmoved test faces against those of the moved ones, in the codes' test-split standard deviations.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/flame_benchmark_setup.sh" /tmp/ledvae-frame-bench "$@"
if [[ ! -d moved ]]; then
  mkdir -p moved.tmp
  i=0
  for mesh in pop/meshes/*.ply; do
    motion=$(awk -v seed=$((i + 1)) 'BEGIN { srand(seed); printf "%.4f,%.4f,%.4f %.6f,%.6f,%.6f", 20*rand()-10, 20*rand()-10, 20*rand()-10,
      0.0025*rand()-0.00125, 0.0025*rand()-0.00125, 0.0025*rand()-0.00125 }')
    $ledvae simulate-scan --mesh "$mesh" --out "moved.tmp/$(basename "$mesh")" --vertices 0 --no-shuffle --rotate "${motion% *}" \
      --translate "${motion#* }" >/dev/null
    i=$((i + 1))
  done
  mv moved.tmp moved
fi
# Both frames on the moved meshes and on the population as synthesised (already in one frame).
for meshes in moved:moved unmoved:pop/meshes; do
  data=${meshes#*:}
  for frame in none procrustes; do
    model=model_${frame}_${meshes%%:*}
    [[ -f $model/network.pt ]] && continue
    $ledvae prepare --template "$T" --palette "$P" --include-contours --data "$data" --out "$model" --mm-per-unit 4000 \
      --align-training "$frame" --force >/dev/null
    $ledvae train --model "$model" --max-minutes 4 --threads 2 >/dev/null
  done
done
mkdir -p test_unmoved test_moved
for s in $(grep ',test$' model_none_moved/split.csv | cut -d, -f1); do
  cp "pop/meshes/$s.ply" test_unmoved/; cp "moved/$s.ply" test_moved/
done
# Mean over subjects and codes of |code(moved) - code(unmoved)| / sd(code over the unmoved test faces).
shift_sd() {
  awk -F, 'FNR == 1 { next } NR == FNR { for (c = 2; c <= NF; ++c) if ($c + 0 == $c) { a[$1, c] = $c; s[c] += $c; ss[c] += $c * $c }
                                         n++; cols = NF; next }
           { for (c = 2; c <= cols; ++c) if ((c in s) && ($1, c) in a) { d[c] += ($c > a[$1, c] ? $c - a[$1, c] : a[$1, c] - $c); m++ } }
           END { total = 0; k = 0
                 for (c in d) { sd = sqrt(ss[c] / n - (s[c] / n) ^ 2); if (sd > 0) { total += d[c] / (n * sd); k++ } }
                 printf "%.4f", total / k }' "$1" "$2"
}
echo "| training meshes | training frame | test reconstruction error mm | code shift of a test face from its pose alone, sd |"
echo "|---|---|---|---|"
for model in model_none_moved model_procrustes_moved model_none_unmoved model_procrustes_unmoved; do
  # evaluate reports mm for a model that knows its unit (prepare --mm-per-unit 4000 above).
  $ledvae evaluate --model "$model" --split test --diversity-pairs 0 --specificity-samples 0 --json "eval_$model.json" >/dev/null
  error=$(grep -o '"reconstruction_error": *[0-9.e+-]*' "eval_$model.json" | awk -F: '{ printf "%.3f", $2 }')
  $ledvae encode --model "$model" --scans test_unmoved --out "codes_unmoved_$model.csv" --allow-outliers >/dev/null
  $ledvae encode --model "$model" --scans test_moved --out "codes_moved_$model.csv" --allow-outliers >/dev/null
  frame=${model#model_}
  echo "| ${frame#*_} | ${frame%%_*} | $error | $(shift_sd "codes_unmoved_$model.csv" "codes_moved_$model.csv") |"
done
