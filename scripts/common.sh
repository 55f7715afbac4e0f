# Sourced by the scripts in scripts/: the repository root (here), the ledvae binary (ledvae; LEDVAE
# overrides) and the released templates beside the checkout (templates; LEDVAE_TEMPLATES overrides).
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ledvae="${LEDVAE:-$here/build/cli/ledvae}"
templates="${LEDVAE_TEMPLATES:-$here/../shared/data/templates}"

# phantom_cohort DIR: in DIR, the 1,352-vertex phantom (ph/), 60 synthetic subjects (pop/), their PCA model (model/)
# and 40 camera-like raw scans of the first 40 (raw/: re-meshed to about 1,500 vertices, noise, two holes, each its own
# pose); kept when DIR/model/linear_model exists.
phantom_cohort() {
  local d=$1
  [[ -d "$d/model/linear_model" ]] && return 0
  $ledvae --quiet phantom --vertices 1300 --out "$d/ph" > /dev/null
  $ledvae --quiet synth --template "$d/ph/phantom.ply" --palette "$d/ph/palette.csv" --subjects 60 --seed 3 --factors-per-region 2 \
    --out "$d/pop" > /dev/null
  $ledvae --quiet prepare --kappa 2 --template "$d/ph/phantom.ply" --palette "$d/ph/palette.csv" --data "$d/pop/meshes" \
    --out "$d/model" > /dev/null 2>&1
  $ledvae --quiet train --arch pca --model "$d/model" > /dev/null
  mkdir -p "$d/raw"
  for i in $(seq 0 39); do
    $ledvae --quiet simulate-scan --mesh "$d/pop/meshes/subject_$(printf %05d "$i").ply" --out "$d/raw/s$i.ply" --vertices 1500 \
      --noise 0.001 --rotate "$((i % 7)),$((i % 11)),0" --holes 2 --hole-radius 0.05 --seed "$i" > /dev/null
  done
}
