# Sourced by the benchmarks on the FLAME template (register_benchmark.sh, training_frame_benchmark.sh):
#   source flame_benchmark_setup.sh DEFAULT_WORK_DIR [WORK_DIR]
# sets ledvae (the binary, $LEDVAE or build/cli/ledvae, --quiet), T and P (the FLAME template and its
# palette from ../shared or $LEDVAE_TEMPLATES), enters the work folder, and writes pop/ once: 400 faces,
# mean distance to the mean shape about 5 mm at 4000 mm per unit (--amplitude 0.032), regions correlated
# as in real faces (0.5), fields smoothed (--smooth 20: FLAME's tiny faces fold less) and eyeballs that
# vary by about 1 mm in radius (--region-amplitude eyes=0.05; at the face's amplitude FLAME's eyeballs
# range from 2 to 18 mm in radius, which no eye does).
# Units: the released FLAME-topology template is 0.038 x 0.055 x 0.042 units, so neither 1000 mm per
# unit (a 38 mm head) nor the reference's 121.987 (a 4.6 mm head) is physical. 4000 mm per unit makes
# the head 152 mm wide like an adult's, so that millimetres mean what they mean on a real head.
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ledvae="${LEDVAE:-$root/build/cli/ledvae} --quiet"
work=${2:-$1}
templates=${LEDVAE_TEMPLATES:-$root/../shared/data/templates}
mkdir -p "$work" && cd "$work"
T=$templates/head_flame5023.ply
P=$templates/head_flame5023.regions.csv
[[ -d pop ]] || $ledvae synth --template "$T" --palette "$P" --include-contours --out pop --subjects 400 --seed 7 --amplitude 0.032 \
  --region-correlation 0.5 --smooth 20 --region-amplitude eyes=0.05 >/dev/null
