#!/usr/bin/env bash
# Direct manipulation on the phantom LED-VAE trained properly (issue 11's acceptance line): the
# StudyPipeline suite's phantom set-up (5,048 vertices, 12 regions, 400 training subjects, eigen-k 30,
# LED-VAE, batch 8, Adam 1e-3, alpha 1) trained for EPOCHS (the suite trains 10). The targets are
# those of the suite's test: three nose vertices moved to where the decoder puts them when the nose
# codes of the mean training code grow by 1; `study manipulate` (50 Adam iterations, lr 0.1, the nose
# codes only) reaches for them. Prints the distances to the targets before and after, and the mean
# displacement outside the nose against inside. Not part of the test suite.
#   scripts/manipulation_locality.sh OUT_DIR [EPOCHS]
set -euo pipefail
out="${1:?usage: scripts/manipulation_locality.sh OUT_DIR [EPOCHS]}"
epochs="${2:-60}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
mkdir -p "$out" && cd "$out"
[[ -d ph ]] || "$ledvae" --quiet phantom --out ph --vertices 5000
[[ -d train ]] || "$ledvae" --quiet synth --template ph/phantom.ply --palette ph/palette.csv --subjects 400 --seed 1 --out train
if [[ ! -f model/network.pt ]]; then
  "$ledvae" --quiet prepare --template ph/phantom.ply --palette ph/palette.csv --eigen-k 30 --subjects train/subjects.csv --out model --force
  "$ledvae" --quiet train --model model --arch led-vae --epochs "$epochs" --batch-size 8 --lr 1e-3 --alpha 1
fi
"$ledvae" --quiet encode --model model --codes mu --subjects train/subjects.csv --out train_mu.csv
# The mean code, and the goal: the mean with the nose codes + 1.
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { name[i] = $i; if ($i ~ /_[0-9]+$/) latent[i] = 1 }; next }
  { n++; for (i in latent) sum[i] += $i }
  END { line = "subject"; goal = "goal"; for (i = 1; i <= length(name); i++) if (i in latent) {
          line = line "," name[i]; v = sum[i] / n; goal = goal "," (name[i] ~ /^nose_/ ? v + 1 : v) }
        print line; print goal }' train_mu.csv > goal.csv
"$ledvae" --quiet generate --model model --codes goal.csv --out goal --force > /dev/null
python3 - <<'PY'
import struct, glob
def vertices(path, colours=False):
    data = open(path, 'rb').read()
    end = data.index(b'end_header\n') + len(b'end_header\n')
    header = data[:end].decode().split('\n')
    n = int([l for l in header if l.startswith('element vertex')][0].split()[2])
    props = []
    for l in header[header.index([l for l in header if l.startswith('element vertex')][0]) + 1:]:
        if not l.startswith('property'): break
        props.append(l.split()[1])
    size = {'float': 4, 'uchar': 1, 'double': 8}
    stride = sum(size[p] for p in props)
    out = []
    for i in range(n):
        row = data[end + i * stride:end + (i + 1) * stride]
        x, y, z = struct.unpack_from('<fff', row)
        rgb = tuple(row[12:15]) if colours else None
        out.append(((x, y, z), rgb))
    faces = []
    at = end + n * stride
    nf = int([l for l in header if l.startswith('element face')][0].split()[2]) if colours else 0
    for f in range(nf):
        k = data[at]
        faces.append(struct.unpack_from('<%di' % k, data, at + 1))
        at += 1 + 4 * k
    return (out, faces) if colours else out
template, faces = vertices('ph/phantom.ply', colours=True)
# The nose's feature vertices: nose-coloured, with no neighbour of another colour (contours belong to no
# region of a model prepared without --include-contours).
contour = set()
for f in faces:
    if len({template[v][1] for v in f}) > 1: contour.update(f)
nose = [i for i, (_, rgb) in enumerate(template) if rgb == (241, 107, 91) and i not in contour]
goal = vertices(glob.glob('goal/*.ply')[0])
with open('targets.csv', 'w') as f:
    f.write('vertex,x,y,z\n')
    for k in (len(nose) // 4, len(nose) // 2, 3 * len(nose) // 4):
        v = nose[k]
        f.write('%d,%.9g,%.9g,%.9g\n' % ((v,) + goal[v][0]))
PY
"$ledvae" --quiet study manipulate --model model --targets targets.csv --out manipulate --force
python3 -c "
import json; s = json.load(open('manipulate/summary.json'))
print('epochs $epochs: distance to the targets %.4g -> %.4g %s; mean displacement inside the nose %.4g, outside %.4g (%.1f %%), border %.4g' % (
  s['mean_distance_before'], s['mean_distance_after'], s['unit'], s['mean_displacement_inside'], s['mean_displacement_outside'],
  100 * s['outside_to_inside'], s['mean_displacement_border']))"
