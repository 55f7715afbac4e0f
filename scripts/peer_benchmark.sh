#!/usr/bin/env bash
# The LED-VAE training iteration against the authors' architecture in PyTorch, in one run on one libblas.so.3:
# `ledvae bench --network` (the reference preset's LED-VAE, batch 16) and ../shared/bench/reference_iteration.py
# (python3-torch, Debian's: the same LibTorch 1.13.1, so the same BLAS alternative), taken in turn ROUNDS times
# on the FLAME template (5,023 vertices), with the peak RSS of both. Prints every round, the medians, the ratio,
# ledvae's floor (its matrix products at the measured sgemm rate) and the BLAS each one loaded. Then the UHM head
# (71,926 vertices; the reference script's stand-in hierarchy cannot build it) by ledvae alone, and by
# $LEDVAE_BEFORE too when set (an earlier build, for a before/after of time and peak RSS). The reference runs twice a
# round: with its own BLAS threads and with OPENBLAS_NUM_THREADS=1; the ratio is against the faster.
#   scripts/peer_benchmark.sh [ROUNDS] [THREADS] [WORK_DIR]   (defaults 3, 2, /tmp/ledvae-peer; FLAME ~5 min, UHM ~5 min)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
rounds=${1:-3} threads=${2:-2} work=${3:-/tmp/ledvae-peer}
reference="$here/../shared/bench/reference_iteration.py"
[[ -f "$reference" ]] || { echo "needs $reference (../shared beside the checkout)" >&2; exit 1; }
/usr/bin/python3 -c "import torch" 2> /dev/null || { echo "needs python3-torch (apt-get install python3-torch)" >&2; exit 1; }
mkdir -p "$work" && cd "$work"
echo "libblas.so.3 -> $(readlink -f "$(ldconfig -p | awk '/libblas.so.3 / {print $NF; exit}')")"
/usr/bin/python3 - <<'PY'
import torch, re
cfg = torch.__config__.show()
print("PyTorch", torch.__version__, "BLAS:", ", ".join(l.strip() for l in cfg.splitlines() if "BLAS" in l) or "?")
PY

peak_mib() { awk '/Maximum resident/ {printf "%.0f", $NF / 1024}' "$1"; }
one_template() {  # name, template, palette, contours flag, iterations, rounds
  local name=$1 template=$2 palette=$3 contours=$4 iterations=$5 n=$6
  local ours=() theirs=() theirs1=()
  for ((r = 1; r <= n; r++)); do
    /usr/bin/time -v "$ledvae" --quiet bench --template "$template" --palette "$palette" $contours --subjects 40 --repeats 1 --network \
      --iterations "$iterations" --batch-size 16 --threads "$threads" --json "$name-ours-$r.json" > "$name-ours-$r.txt" 2> "$name-ours-$r.time"
    # The reference as its users run it (LibTorch's threads and OpenBLAS's own), and with OpenBLAS on one thread
    # (as ledvae runs it; the two sets of threads compete on a small machine): its faster median is the peer.
    /usr/bin/time -v /usr/bin/python3 "$reference" "$template" 16 "$iterations" > "$name-ref-$r.json" 2> "$name-ref-$r.time"
    OPENBLAS_NUM_THREADS=1 /usr/bin/python3 "$reference" "$template" 16 "$iterations" > "$name-ref1-$r.json"
    local o t t1
    o=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['training_iterations']['led-vae']['median_seconds'] * 1000)" "$name-ours-$r.json")
    t=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['median_ms'])" "$name-ref-$r.json")
    t1=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['median_ms'])" "$name-ref1-$r.json")
    ours+=("$o") theirs+=("$t") theirs1+=("$t1")
    printf "%s round %d: ledvae %.0f ms (peak RSS %s MiB), reference %.0f ms (peak RSS %s MiB), reference with OpenBLAS on 1 thread %.0f ms\n" \
      "$name" "$r" "$o" "$(peak_mib "$name-ours-$r.time")" "$t" "$(peak_mib "$name-ref-$r.time")" "$t1"
  done
  grep -E "BLAS|floor|peak RSS over" "$name-ours-$n.txt" | sed "s/^/$name ledvae:/"
  /usr/bin/python3 - "${ours[*]}" "${theirs[*]}" "${theirs1[*]}" "$name" <<'PY'
import statistics, sys
ours, theirs, theirs1 = ([float(v) for v in a.split()] for a in sys.argv[1:4])
o, t, t1 = statistics.median(ours), statistics.median(theirs), statistics.median(theirs1)
peer = min(t, t1)
print(f"{sys.argv[4]}: median ledvae {o:.0f} ms, reference {t:.0f} ms (OpenBLAS on 1 thread: {t1:.0f} ms) over {len(ours)} rounds: "
      f"the faster reference / ledvae = {peer / o:.2f}")
PY
}

T="$templates/head_flame5023.ply" P="$templates/head_flame5023.regions.csv"
one_template flame "$T" "$P" --include-contours 10 "$rounds"
U="$templates/head_uhm71926.ply" Q="$templates/head_uhm71926.regions.csv"
[[ -f "$U" ]] || exit 0
for binary in ${LEDVAE_BEFORE:-} "$ledvae"; do
  /usr/bin/time -v "$binary" --quiet bench --template "$U" --palette "$Q" --subjects 40 --repeats 1 --network --iterations 2 \
    --batch-size 16 --threads "$threads" > uhm.txt 2> uhm.time
  echo "uhm, $binary: $(grep -E "training iteration" uhm.txt | sed 's/.*median/median/'); process peak RSS $(peak_mib uhm.time) MiB"
  grep -E "floor|peak RSS over" uhm.txt || true
done
