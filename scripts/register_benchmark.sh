#!/usr/bin/env bash
# Registration of simulated raw scans against their known truth (issue 16), on the FLAME template:
#   scripts/register_benchmark.sh [WORK_DIR]      (default /tmp/ledvae-register-bench; about 20 min on 2 cores)
# The FLAME population of flame_benchmark_setup.sh, a default (led-ae) model trained for at most 4
# minutes, then test faces turned into camera-like scans by `simulate-scan`: re-meshed to about 25,000
# vertices, only what 20 cameras around the head see (no backs of eyeballs, no inside of the mouth),
# 0.2 mm normal noise, three 8 mm holes, the neck cropped by 10 %, moved and shuffled, written as PLY,
# OBJ and STL. Each is registered with the four fits (prior+normal, prior+nicp, prior, nicp) and
# measured against its truth (`register --truth`: correspondence error after a rigid Procrustes fit,
# code error in sd, surface distance, support, seconds). Then the robustness series: one face rotated
# by 0/15/30/45 degrees about each axis, and one with 10 % of its surface removed.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/flame_benchmark_setup.sh" /tmp/ledvae-register-bench "$@"
[[ -f model/network.pt ]] || { $ledvae prepare --template "$T" --palette "$P" --include-contours --data pop/meshes --out model \
  --mm-per-unit 4000 --force >/dev/null && $ledvae train --model model --max-minutes 4 --threads 2 >/dev/null; }
rm -rf scans truth robust robust_truth && mkdir -p scans truth robust robust_truth
exts=(ply obj stl)
i=0
for s in $(grep ',test$' model/split.csv | head -6 | cut -d, -f1); do
  cp "pop/meshes/$s.ply" truth/
  $ledvae simulate-scan --mesh "truth/$s.ply" --out "scans/$s.${exts[$((i % 3))]}" --vertices 25000 --views 20 --noise 0.00005 --holes 3 \
    --hole-radius 0.002 --crop 0.1 --rotate 20,-15,10 --translate 0.025,0.0125,-0.05 --seed $((i + 1)) >/dev/null
  i=$((i + 1))
done
for fit in prior+normal prior+nicp prior nicp; do
  $ledvae register --model model --scans scans --out "registered_$fit" --fit "$fit" --truth truth --threads 2 --force >/dev/null 2>&1
done
first=$(ls truth | head -1); first=${first%.ply}
for axis in 0 1 2; do
  for degrees in 0 15 30 45; do
    rotation=(0 0 0); rotation[$axis]=$degrees
    name=${first}_axis${axis}_${degrees}
    cp "truth/$first.ply" "robust_truth/$name.ply"
    $ledvae simulate-scan --mesh "truth/$first.ply" --out "robust/$name.ply" --vertices 25000 --views 20 --noise 0.00005 --crop 0.1 \
      --rotate "$(IFS=,; echo "${rotation[*]}")" --seed 11 >/dev/null
  done
done
cp "truth/$first.ply" "robust_truth/${first}_removed10.ply"
$ledvae simulate-scan --mesh "truth/$first.ply" --out "robust/${first}_removed10.ply" --vertices 25000 --views 20 --noise 0.00005 --remove 0.1 --seed 12 >/dev/null
$ledvae register --model model --scans robust --out registered_robust --truth robust_truth --threads 2 --force >/dev/null 2>&1

summary() {  # mean of the columns that matter, per registration.csv
  awk -F, -v name="$1" 'NR == 1 { for (c = 1; c <= NF; ++c) col[$c] = c; next }
    { n++; ce += $col["correspondence_error_mm"]; cs += $col["correspondence_error_supported_mm"]; code += $col["code_error_sd"]; med += $col["distance_median_mm"];
      sup += $col["support_share"]; sec += $col["seconds"]; if ($col["correspondence_error_mm"] > worst) worst = $col["correspondence_error_mm"] }
    END { printf "| %s | %d | %.2f (max %.2f) | %.2f | %.3f | %.3f | %.2f | %.1f |\n", name, n, ce / n, worst, cs / n, code / n, med / n, sup / n, sec / n }' "$2"
}
echo "| fit | scans | correspondence error mm (all vertices) | on the supported vertices | code error sd | surface distance median mm | support | s per scan |"
echo "|---|---|---|---|---|---|---|---|"
for fit in prior+normal prior+nicp prior nicp; do summary "$fit" "registered_$fit/registration.csv"; done
summary "prior+normal, rotations and 10 % removed" registered_robust/registration.csv
echo
echo "Robustness (prior+normal): per scan"
cut -d, -f1,5,8,11,12,13,14 registered_robust/registration.csv | column -s, -t
# The rotated copies against the unrotated one: mean vertex distance between their registered meshes.
