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
# forehead:1:2`) have their forehead's first factor 2 sd larger in the second scan. Prints the rates by the
# study's p and by its normal test alone. About 20 minutes on 2 cores for the defaults.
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
  echo "$kind,p$i" >> outcomes.csv
done
# Per kind of pair: how often some region is called changed (Holm 5 %, a region either registration cannot
# vouch for never), by the study's p and, beside it, by the normal test alone (its p_normal column).
python3 - <<'PY'
import collections, csv
def holm(ps):
    order = sorted(range(len(ps)), key=lambda i: ps[i]); adjusted = [0.0] * len(ps); running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(ps) - rank) * ps[i])); adjusted[i] = running
    return adjusted
pairs = [l.strip().split(",") for l in open("outcomes.csv")]
for column in ("p", "p_normal"):
    for kind in ("same", "grown"):
        flagged = []
        for k, folder in pairs:
            if k != kind: continue
            rows = [r for r in csv.DictReader(open(f"changes/{folder}/results.csv")) if not r["note"]]
            adjusted = holm([float(r[column]) for r in rows])
            flagged.append({r["region"] for r, a in zip(rows, adjusted) if a < 0.05 and r["registration"] != "unreliable"})
        n = len(flagged)
        if not n: continue
        rate = lambda hit: f"{100 * sum(1 for f in flagged if hit(f)) / n:.1f} %"
        per = dict(collections.Counter(r for f in flagged for r in f))
        print(f"{column:8s} {kind}: {n} pairs; any region changed {rate(bool)}, forehead {rate(lambda f: 'forehead' in f)}, "
              f"another region {rate(lambda f: bool(f - {'forehead'}))}; per region {per}")
PY
