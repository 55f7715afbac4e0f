#!/usr/bin/env bash
# Issue 32's calibration of `study change` on registrations: how often two scans of an unchanged face are
# called changed (any region; nominal 5 % family-wise), and how often a face whose forehead grew between its
# scans is found changed there and elsewhere.
#   scripts/change_calibration.sh [RETEST_SUBJECTS] [PATIENTS] [WORK_DIR]   (defaults 60, 200, /tmp/ledvae-change)
# The phantom (1,352 vertices, 12 regions), a PCA model (kappa 3) of 80 of its synthetic subjects; every scan
# is a camera-like copy of a mesh in correspondence (`simulate-scan`: re-meshed to about 1,500 vertices,
# 0.2 mm noise along the normals, two holes, its own pose), registered by `study change --register` (and by
# `register` for the test-retest cohort, whose regions.csv says per region which pairs measure the noise).
# The patients are the subjects after the test-retest ones; half of them (the cases of `synth --shift
# forehead:1:2`) have their forehead's first factor 2 sd larger in the second scan. About 15 minutes on 2
# cores for the defaults.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
retest_n=${1:-60}
patients=${2:-200}
work=${3:-/tmp/ledvae-change}
mkdir -p "$work" && cd "$work"
total=$((80 + retest_n + patients))
q() { "$ledvae" --quiet "$@" > /dev/null; }
if [[ ! -d model/linear_model ]]; then
  q phantom --vertices 1300 --out ph
  q synth --template ph/phantom.ply --palette ph/palette.csv --subjects "$total" --seed 3 --factors-per-region 3 --out pop
  q synth --template ph/phantom.ply --palette ph/palette.csv --subjects "$total" --seed 3 --factors-per-region 3 --shift forehead:1:2 --out grown
  mkdir -p training
  for i in $(seq 0 79); do ln -sf "$work/pop/meshes/subject_$(printf %05d "$i").ply" training/; done
  q prepare --kappa 3 --eigen-k 3 --mm-per-unit 100 --template ph/phantom.ply --palette ph/palette.csv --data training --out model 2> /dev/null
  q train --arch pca --model model
fi
scan() {  # scan MESH OUT SEED
  q simulate-scan --mesh "$1" --out "$2" --vertices 1500 --noise 0.002 --holes 2 --hole-radius 0.05 \
    --rotate "$(($3 % 7)),$(($3 % 11 - 5)),0" --seed "$3"
}
mesh() { echo "$work/$1/meshes/subject_$(printf %05d "$2").ply"; }
if [[ ! -f second.csv ]]; then
  mkdir -p first second
  for i in $(seq 80 $((80 + retest_n - 1))); do
    scan "$(mesh pop "$i")" "first/s$i.ply" $((2 * i + 1))
    scan "$(mesh pop "$i")" "second/s$i.ply" $((2 * i + 2))
  done
  for f in first second; do
    q register --model model --scans "$f" --out "registered_$f" --force
    q encode --model model --subjects "registered_$f/subjects.csv" --out "$f.csv"
  done
fi
mkdir -p patients changes
: > outcomes.csv
for i in $(seq $((80 + retest_n)) $((total - 1))); do
  scan "$(mesh pop "$i")" "patients/p${i}_before.ply" $((3 * i + 1))
  if [[ $(grep -c "^subject_$(printf %05d "$i"),.*case" grown/subjects.csv) -gt 0 ]]; then kind=grown; source_pop=grown; else kind=same; source_pop=pop; fi
  scan "$(mesh "$source_pop" "$i")" "patients/p${i}_after.ply" $((3 * i + 2))
  q study change --model model --before "patients/p${i}_before.ply" --after "patients/p${i}_after.ply" --register \
    --retest-first first.csv --retest-second second.csv --retest-first-regions registered_first/regions.csv \
    --retest-second-regions registered_second/regions.csv --out "changes/p$i" --force 2> /dev/null
  python3 -c "import json,sys; s=json.load(open('changes/p$i/summary.json')); print('$kind,' + ';'.join(s['changed_holm_0.05']))" >> outcomes.csv
done
python3 - <<'PY'
import collections
rows = [l.rstrip("\n").split(",", 1) for l in open("outcomes.csv")]
for kind in ("same", "grown"):
    flagged = [set(filter(None, c.split(";"))) for k, c in rows if k == kind]
    n = len(flagged)
    if not n: continue
    any_rate = sum(1 for f in flagged if f) / n
    grown = sum(1 for f in flagged if "forehead" in f) / n
    other = sum(1 for f in flagged if f - {"forehead"}) / n
    per = collections.Counter(r for f in flagged for r in f)
    print(f"{kind}: {n} pairs; any region changed {100*any_rate:.1f} %, forehead {100*grown:.1f} %, another region {100*other:.1f} %; per region {dict(per)}")
PY
