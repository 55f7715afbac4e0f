#!/usr/bin/env bash
# Registration measured on faces the model was not trained on (issue 36), on the FLAME template:
#   scripts/correspondence_benchmark.sh FACEKIT_DIR [WORK_DIR]   (default /tmp/ledvae-correspondence; ~25 min on 2 cores)
# The model: the default (led-ae) trained for REGISTER_MINUTES (4) on the `synth` population of
# flame_benchmark_setup.sh (400 faces at 4000 mm per unit). The scans:
#   - same population: six of its test faces made camera-like (as register_benchmark.sh: ~25,000 vertices, 20
#     views, 0.2 mm noise, three 8 mm holes, 10 % cropped, turned 20/-15/10 degrees and moved);
#   - another population: six faces of the ICT Face Model Light carried onto the template (scripts/ict_population.sh,
#     real light-stage statistics, real size: about 1.4 times the synthetic heads), made camera-like the same way,
#     with their 51 iBUG landmark vertices (template landmarks) moved with them. Their truth is measured on the face
#     only: the template vertices the ICT model supports (support.csv) in the face regions, since the ICT model's
#     scalp, ears and neck are not a face's;
#   - the real captures of ../shared/data/scans (james: 68 annotated iBUG landmarks; MeshMonk's demo face: 5), in mm.
# Each foreign scan is registered with a similarity pose (the population has one size) in four ways: every
# region fitted; only the face regions fitted (--fit-regions); with the feature refinement (--features on); and
# with the robust prior fit (--robust-fit on).
# Then two models of real statistics:
#   - a face-only template in mm (FLAME's face regions, 1,995 vertices, open border: scripts/face_template.py) with
#     the ICT population carried onto it, a default model trained on it, and eight of its test faces made
#     camera-like (25,000 vertices, 0.1 mm noise, an 8 mm hole, 8 % cropped, turned up to 15 degrees, moved 22 mm);
#   - the ICT population on the FLAME template at its real size (4000 mm per unit), a default model trained on
#     it, and the two real captures registered into it with their own size (--scale keep).
# Reported: correspondence error (after a rigid fit, on the known vertices), landmark error after a rigid fit
# against the mean shape's (fitted to the landmarks with a size of its own), per iBUG group, surface distance,
# seconds. Figures: error_<case>.png (mean correspondence error over the template), overlay_<scan>.png (the
# registered mesh's edges over the scan).
set -euo pipefail
facekit="${1:?usage: scripts/correspondence_benchmark.sh FACEKIT_DIR [WORK_DIR]}"
work="${2:-/tmp/ledvae-correspondence}"
facekit=$(cd "$facekit" && pwd)
source "$(dirname "${BASH_SOURCE[0]}")/flame_benchmark_setup.sh" "$work" "$work"
minutes=${REGISTER_MINUTES:-4}
landmarks=$templates/head_flame5023.landmarks.csv
scans_dir=$root/../shared/data/scans
face=forehead,eyes,nose,cheekbones,mouth,cheeks,chin
display=()
[[ -n "${DISPLAY:-}" ]] || display=(xvfb-run -a -s "-screen 0 1280x1024x24")

[[ -d ict/samples ]] || bash "$root/scripts/ict_population.sh" "$facekit" ict 600 >/dev/null
if [[ ! -f model/network.pt ]]; then
  $ledvae prepare --template "$T" --palette "$P" --include-contours --data pop/meshes --out model --mm-per-unit 4000 \
    --template-landmarks "$landmarks" --force >/dev/null
  $ledvae train --model model --max-minutes "$minutes" --threads 2 >/dev/null 2>&1
fi

simulate() {  # truth scan seed [more options]
  $ledvae simulate-scan --mesh "$1" --out "$2" --vertices 25000 --views 20 --noise 0.00005 --holes 3 --hole-radius 0.002 --crop 0.1 \
    --rotate 20,-15,10 --translate 0.025,0.0125,-0.05 --seed "$3" "${@:4}" >/dev/null
}
exts=(ply obj stl)
if [[ ! -d scans_synth ]]; then
  mkdir -p scans_synth truth_synth
  i=0
  for s in $(grep ',test$' model/split.csv | head -6 | cut -d, -f1); do
    cp "pop/meshes/$s.ply" truth_synth/
    simulate "truth_synth/$s.ply" "scans_synth/$s.${exts[$((i % 3))]}" $((i + 1))
    i=$((i + 1))
  done
fi
if [[ ! -d scans_ict ]]; then
  mkdir -p scans_ict truth_ict
  echo "subject,name,x,y,z" > ict_landmarks.csv
  i=0
  for s in $(ls ict/samples | sed -n 's/\.ply$//p' | tail -6); do
    cp "ict/samples/$s.ply" truth_ict/
    simulate "truth_ict/$s.ply" "scans_ict/$s.${exts[$((i % 3))]}" $((i + 1)) --template-landmarks "$landmarks" --landmarks-out "lm_$s.csv"
    tail -n +2 "lm_$s.csv" >> ict_landmarks.csv && rm "lm_$s.csv"
    i=$((i + 1))
  done
fi
# The ICT truth's known vertices: supported by the ICT model and in the face regions (template colours + palette).
python3 - "$T" "$P" ict/flame_pca/support.csv "$face" > ict_face.csv <<'EOF'
import struct, sys
template, palette, support, regions = sys.argv[1:5]
f = open(template, 'rb'); header = []
while True:
    line = f.readline().decode().strip(); header.append(line)
    if line == 'end_header': break
n = int([h for h in header if h.startswith('element vertex')][0].split()[2])
record = struct.Struct('<fffBBBB')  # the released template: float x, y, z and uchar red, green, blue, alpha
colours = [record.unpack(f.read(record.size))[3:6] for _ in range(n)]
names = {}
for line in open(palette).read().split()[1:]:
    name, r, g, b = line.split(','); names[(int(r), int(g), int(b))] = name
keep = set(regions.split(','))
supported = [True] * n
for line in open(support).read().split()[1:]:
    v, _, s = line.split(','); supported[int(v)] = s == '1'
print('vertex,supported')
for v in range(n): print('%d,%d' % (v, 1 if supported[v] and names.get(colours[v]) in keep else 0))
EOF
mkdir -p real/james real/meshmonk
cp "$scans_dir/james.obj" real/james/
cp "$scans_dir/meshmonk_demoface_10k.obj" real/meshmonk/meshmonk.obj
# MeshMonk's five points: inner eye corners, nose tip, mouth corners (subject's right first) = iBUG 40, 43, 31, 49, 55.
{ echo "name,x,y,z"; paste -d, <(printf 'ibug40\nibug43\nibug31\nibug49\nibug55\n') "$scans_dir/meshmonk_demoface_landmarks.csv"; } > meshmonk_landmarks.csv

groups() {  # landmark_errors.csv -> "all | brows | eyes | nose | mouth" as registered / mean shape
  awk -F, 'NR > 1 { r[$3] += $4; b[$3] += $5; n[$3]++; R += $4; B += $5; N++ }
    END { printf " %.2f / %.2f |", R / N, B / N
          split("brows eyes nose mouth", g, " ")
          for (k = 1; k <= 4; ++k) if (n[g[k]]) printf " %.2f / %.2f |", r[g[k]] / n[g[k]], b[g[k]] / n[g[k]]; else printf " – |" }' "$1"
}
columns() {  # registration.csv -> correspondence mean (worst) | surface median | seconds
  awk -F, 'NR == 1 { for (c = 1; c <= NF; ++c) col[$c] = c; next }
    { n++; med += $col["distance_median_mm"]; sec += $col["seconds"]
      if ("correspondence_error_mm" in col) { ce += $col["correspondence_error_mm"]; if ($col["correspondence_error_mm"] > w) w = $col["correspondence_error_mm"] } }
    END { if ("correspondence_error_mm" in col) printf " %.2f (%.2f) |", ce / n, w; else printf " – |"
          printf " %.3f | %.1f |\n", med / n, sec / n }' "$1"
}

register_real() {  # MODEL LABEL TAG [register options]: both real captures in mm, a row and an overlay figure each
  local model=$1 label=$2 tag=$3 scan lm out
  shift 3
  for scan in james meshmonk; do
    lm=meshmonk_landmarks.csv; [[ $scan == james ]] && lm=$scans_dir/james.ljson
    out=reg_${scan}_$tag
    $ledvae register --model "$model" --scans "real/$scan" --scan-mm-per-unit 1 --evaluate-landmarks "$lm" --posed-scans \
      --out "$out" --threads 2 "$@" --force >/dev/null 2>&1
    printf "| %s (real) | %s |" "$scan" "$label"; groups "$out/landmark_errors.csv"; columns "$out/registration.csv"
    "${display[@]}" $ledvae render --mesh "$out/${scan}_scan.ply" --overlay "$out/$scan.ply" --camera front \
      --out "overlay_${scan}_$tag.png" >/dev/null 2>&1 || true
  done
}

echo "| scans | fit | landmark error mm, registered / mean shape: all | brows | eyes | nose | mouth | correspondence mm (worst) | surface median mm | s per scan |"
echo "|---|---|---|---|---|---|---|---|---|---|"
$ledvae register --model model --scans scans_synth --truth truth_synth --out reg_synth --threads 2 --force >/dev/null 2>&1
printf "| synth (same population) | default | – | – | – | – | – |"; columns reg_synth/registration.csv
"${display[@]}" $ledvae render --mesh "$T" --field reg_synth/correspondence_error.csv:mean_error_mm --colour-map sequential --max 6 \
  --title "error (mm)" --camera front --out error_synth.png >/dev/null 2>&1 || true
fits=("all regions|" "face regions|--fit-regions $face" "face regions + features|--fit-regions $face --features on"
      "face regions + robust|--fit-regions $face --robust-fit on")
for k in 0 1 2 3; do
  label=${fits[$k]%%|*}; read -r -a options <<< "${fits[$k]#*|}"
  out=reg_ict_$k
  $ledvae register --model model --scans scans_ict --scale fit --truth truth_ict --truth-vertices ict_face.csv \
    --evaluate-landmarks ict_landmarks.csv --out "$out" --threads 2 "${options[@]}" --force >/dev/null 2>&1
  printf "| ICT (another population) | %s |" "$label"; groups "$out/landmark_errors.csv"; columns "$out/registration.csv"
  "${display[@]}" $ledvae render --mesh "$T" --field "$out/correspondence_error.csv:mean_error_mm" --colour-map sequential --max 6 \
    --title "error (mm)" --camera front --out "error_ict_$k.png" >/dev/null 2>&1 || true
  register_real model "$label" "$k" --scale fit "${options[@]}"
done

# A real face model's population on a face-only template in millimetres, registered by a model trained on it.
mkdir -p face
[[ -f face/face.ply ]] || python3 "$root/scripts/face_template.py" "$T" face/face.ply 6000 >/dev/null
[[ -d face/pca ]] || $ledvae transfer-pca --pca-model ict/ict_pca --template face/face.ply --mm-per-unit 1 --source-mm-per-unit 10 \
  --source-landmarks ict/ict_pca/landmarks.csv --template-landmarks face/face.landmarks.csv --out face/pca --force >/dev/null
[[ -d face/samples ]] || $ledvae sample --pca-model face/pca --subjects 600 --seed 11 --out face/samples --force >/dev/null
if [[ ! -f face/model/network.pt ]]; then
  $ledvae prepare --template face/face.ply --palette face/face.regions.csv --data face/samples --out face/model --mm-per-unit 1 --force >/dev/null 2>&1
  $ledvae train --model face/model --max-minutes "$minutes" --threads 2 >/dev/null 2>&1
fi
if [[ ! -d face/scans ]]; then
  mkdir -p face/scans face/truth
  i=0
  for s in $(grep ',test$' face/model/split.csv | head -8 | cut -d, -f1); do
    cp "face/samples/$s.ply" face/truth/
    turn=$(( (i % 4) * 5 ))
    $ledvae simulate-scan --mesh "face/truth/$s.ply" --out "face/scans/$s.${exts[$((i % 3))]}" --vertices 25000 --noise 0.1 --holes 1 \
      --hole-radius 8 --crop 0.08 --rotate $((15 - turn)),$((turn - 10)),5 --translate 20,-10,5 --seed $((i + 1)) >/dev/null
    i=$((i + 1))
  done
fi
$ledvae register --model face/model --scans face/scans --truth face/truth --out reg_face --threads 2 --force >/dev/null 2>&1
printf "| ICT on a face-only mm template (same population) | default | – | – | – | – | – |"; columns reg_face/registration.csv
"${display[@]}" $ledvae render --mesh face/face.ply --field reg_face/correspondence_error.csv:mean_error_mm --colour-map sequential --max 3 \
  --title "error (mm)" --camera front --out error_face.png >/dev/null 2>&1 || true

# The real captures registered into a model of real statistics at real size.
if [[ ! -f ict_model/network.pt ]]; then
  $ledvae prepare --template "$T" --palette "$P" --include-contours --data ict/samples --out ict_model --mm-per-unit 4000 \
    --template-landmarks "$landmarks" --force >/dev/null 2>&1
  $ledvae train --model ict_model --max-minutes "$minutes" --threads 2 >/dev/null 2>&1
fi
fits=("ICT model, face regions|--fit-regions $face" "ICT model, face regions + robust|--fit-regions $face --robust-fit on")
for k in 0 1; do
  label=${fits[$k]%%|*}; read -r -a options <<< "${fits[$k]#*|}"
  register_real ict_model "$label" "ict_model_$k" "${options[@]}"
done
