#!/usr/bin/env bash
# Issue 35's long runs: encode and register of many scans in one process, with each run's peak resident
# memory (getrusage of the child) and time, to show that memory does not grow with the number of scans.
#   scripts/long_runs.sh [ENCODE_SCANS] [REGISTER_SCANS] [WORK_DIR] [REGISTER_THREADS]
#   (defaults 10000, 1000, /tmp/ledvae-long-runs, 1; a count of 0 skips that run). Each run's resident memory is
#   also sampled every 60 s into WORK_DIR/<label>.rss (seconds, MB).
# Encode: FLAME meshes (5,023 vertices; 30 synthetic heads hard-linked to the count) into a PCA model of
# the FLAME template, with 1/10 of the count as the comparison. Register: raw scans of the 1,352-vertex
# phantom (40 distinct simulated scans, re-meshed to about 1,850 vertices, noise and two holes,
# hard-linked) into its PCA model, and 1/10 of the count. About 20 minutes for 1,000 registrations on 2 cores.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
encode_n=${1:-10000}
register_n=${2:-1000}
work=${3:-/tmp/ledvae-long-runs}
register_threads=${4:-1}
mkdir -p "$work" && cd "$work"
T="$templates/head_flame5023.ply" P="$templates/head_flame5023.regions.csv"
[[ -f "$T" ]] || { echo "needs $T (../shared beside the checkout)" >&2; exit 1; }

# Runs ledvae with the arguments; prints "<label>: <seconds> s, peak RSS <MB> MB".
measured() {
  local label=$1; shift
  python3 - "$label" "$ledvae" "$@" <<'PY'
import resource, subprocess, sys, time
label, command = sys.argv[1], sys.argv[2:]
start = time.time()
child = subprocess.Popen([command[0], "--quiet"] + command[1:], stdout=subprocess.DEVNULL)
with open(label.replace(" ", "_") + ".rss", "w") as log:
    while child.poll() is None:
        try:
            rss = next(int(l.split()[1]) for l in open(f"/proc/{child.pid}/status") if l.startswith("VmRSS:"))
            log.write(f"{time.time() - start:.0f} {rss / 1024:.0f}\n"); log.flush()
        except (OSError, StopIteration):
            pass
        try:
            child.wait(timeout=60)
        except subprocess.TimeoutExpired:
            pass
if child.returncode != 0: sys.exit(f"{label}: exit {child.returncode}")
peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
print(f"{label}: {time.time() - start:.1f} s, peak RSS {peak:.0f} MB")
PY
}

# hard_links SOURCE_DIR COUNT DEST: COUNT names in DEST linking the files of SOURCE_DIR in turn.
hard_links() {
  local files=("$1"/*) count=$2 dest=$3
  rm -rf "$dest" && mkdir -p "$dest"
  for ((i = 0; i < count; i++)); do ln "${files[i % ${#files[@]}]}" "$dest/scan_$(printf %06d "$i").${files[0]##*.}"; done
}

if [[ ! -d flame/model/linear_model ]]; then
  $ledvae --quiet synth --template "$T" --palette "$P" --include-contours --subjects 30 --seed 2 --out flame/pop > /dev/null
  $ledvae --quiet prepare --template "$T" --palette "$P" --include-contours --data flame/pop/meshes --out flame/model > /dev/null 2>&1
  $ledvae --quiet train --arch pca --model flame/model > /dev/null
fi
for n in $((encode_n / 10)) "$encode_n"; do
  ((n > 0)) || continue
  hard_links flame/pop/meshes "$n" "encode_$n"
  measured "encode of $n FLAME meshes" encode --model flame/model --scans "encode_$n" --out "encode_$n.csv" --threads 1
done

phantom_cohort phantom
for n in $((register_n / 10)) "$register_n"; do
  ((n > 0)) || continue
  hard_links phantom/raw "$n" "register_$n"
  rm -rf "registered_$n"
  measured "register of $n raw phantom scans" register --model phantom/model --scans "register_$n" --out "registered_$n" --threads "$register_threads"
done
