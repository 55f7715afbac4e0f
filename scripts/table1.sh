#!/usr/bin/env bash
# The paper's Table 1 (Foti et al. 2023) on data we can share: every model of the family trained on one
# population with one budget, then the evaluation issue's metrics (reconstruction, diversity, JSD, MMD,
# COV, 1-NNA, VP, MIG / DCI against the known factors) and the training time and time per iteration,
# printed as Markdown and written as table1.csv and table1.md in OUT_DIR. Not part of the test suite.
#   scripts/table1.sh OUT_DIR [EPOCHS] [SUBJECTS]
#   POPULATION=DIR scripts/table1.sh OUT_DIR [EPOCHS]   (a folder of meshes in the FLAME template's
#   correspondence, e.g. `ledvae sample` of scripts/ict_population.sh; no known factors, so no MIG / DCI)
# Defaults: 20 epochs, 1,000 subjects of the FLAME synthetic population with known factors (3 per region,
# seed 11, 4000 mm per unit as evaluation_suite.sh), batch 4 (SD-VAE: 4 drawn, 16 swapped), every model
# at its own defaults of `ledvae train` otherwise (GANs: the default preset: G Adam / RMSprop 1e-4, D every
# iteration, WGANs with the gradient penalty 10 and no clipping, LED-WGAN eta 3, no instance noise).
# MODELS="vae led-vae ..." picks a subset (led-vae-spiral, led-vae-local: the LED-VAE with that --encoder instead
# of its default region-spiral one); THREADS (2) the threads of each command.
set -euo pipefail
out="${1:?usage: scripts/table1.sh OUT_DIR [EPOCHS] [SUBJECTS]}"
epochs="${2:-20}"
subjects="${3:-1000}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
threads="${THREADS:-2}"
models=(${MODELS:-vae lsgan wgan dip-vae-i sd-vae led-vae led-lsgan led-wgan pca pca-bundle})
mkdir -p "$out" && cd "$out"
flame=(--template "$templates/head_flame5023.ply" --palette "$templates/head_flame5023.regions.csv" --include-contours)
if [[ -n "${POPULATION:-}" ]]; then
  data=(--data "$POPULATION")
  factors=()
else
  [[ -d pop ]] || "$ledvae" --quiet synth "${flame[@]}" --subjects "$subjects" --seed 11 --factors-per-region 3 --region-correlation 0.3 --out pop
  data=(--subjects pop/subjects.csv)
  factors=(--factors pop/factors.csv)
fi
for arch in "${models[@]}"; do
  if [[ ! -f "$arch/model.json" ]] || ! grep -q '"training"' "$arch/model.json"; then
    "$ledvae" --quiet prepare "${flame[@]}" --eigen-k 45 "${data[@]}" --mm-per-unit 4000 --out "$arch" --force
    extra=()
    # led-vae: its default (region-spiral) encoder; led-vae-spiral and led-vae-local: the other encoders.
    case $arch in
      led-vae) extra=(--arch led-vae --eta1 0.5 --eta2 0.05) ;;
      led-vae-*) extra=(--arch led-vae --eta1 0.5 --eta2 0.05 --encoder "${arch#led-vae-}") ;;
      *) extra=(--arch "$arch") ;;
    esac
    echo "training $arch" >&2
    "$ledvae" --quiet train --model "$arch" --epochs "$epochs" --batch-size 4 --threads "$threads" "${extra[@]}"
  fi
  # A GAN has no encoder: its codes would be fitted (300 Adam steps a mesh, every mesh of the population for
  # MIG / DCI: longer than its training), and the paper scores no disentanglement of GANs; VP is theirs.
  scored=("${factors[@]}")
  [[ $arch == *gan ]] && scored=()
  [[ -f "$arch-evaluate.json" ]] || "$ledvae" --quiet evaluate --model "$arch" --generation --vp "${scored[@]}" \
    --threads "$threads" --json "$arch-evaluate.json" > "$arch-evaluate.txt"
done
# The PCA bundle's discontinuities at the region borders (the paper's Supp. A figure): four samples.
# With and without the region colours (README: docs/figures/pca_bundle_sample_*.png, the ICT population).
render=("$ledvae" --quiet render)
[[ -n "${DISPLAY:-}" ]] || render=(xvfb-run -a -s "-screen 0 1280x1024x24" "${render[@]}")
if [[ -d pca-bundle ]]; then
  "$ledvae" --quiet generate --model pca-bundle --random 4 --truncation 1 --colour --out pca-bundle-samples --force
  "$ledvae" --quiet generate --model pca-bundle --random 4 --truncation 1 --out pca-bundle-plain --force
  for mesh in pca-bundle-samples/*.ply pca-bundle-plain/*.ply; do
    "${render[@]}" --mesh "$mesh" --camera left --out "${mesh%.ply}.png"
  done
fi
python3 - "${models[@]}" <<'EOF'
import csv, json, sys
models = sys.argv[1:]
columns = ["model", "rec_mm", "diversity_mm", "jsd", "mmd_cd", "cov", "one_nna_delta_percent", "vp_percent",
           "mig", "dci_disentanglement", "region_dci_disentanglement", "training_minutes", "seconds_per_iteration"]
rows = []
for m in models:
    e = json.load(open(f"{m}-evaluate.json"))
    g, d = e.get("generation", {}), e.get("disentanglement", {})
    log = list(csv.DictReader(open(f"{m}/train_log.csv")))
    seconds = sum(float(r["seconds"]) for r in log)
    train = sum(1 for r in csv.DictReader(open(f"{m}/split.csv")) if r["split"] == "train")
    per_iteration = seconds / (len(log) * max(1, train // 4)) if not m.startswith("pca") else float("nan")
    # A GAN has no encoder: its reconstruction is of codes fitted by optimisation (the paper leaves it out).
    fitted = " (fitted)" if m.endswith("gan") else ""
    rows.append([m, "%.3f%s" % (e["reconstruction_error"], fitted), "%.3f" % e["diversity"], "%.4g" % g.get("jsd", float("nan")),
                 "%.4g" % g.get("mmd_cd", float("nan")), "%.3g" % g.get("coverage", float("nan")),
                 "%.1f" % g.get("one_nna_delta_percent", float("nan")), "%.1f" % (100 * e["vp"]["accuracy"]),
                 "%.3f" % d.get("mig", float("nan")), "%.3f" % d.get("dci_disentanglement", float("nan")),
                 "%.3f" % d.get("region_dci_disentanglement", float("nan")), "%.1f" % (seconds / 60), "%.3f" % per_iteration])
with open("table1.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(columns)
    w.writerows(rows)
# In the Markdown, a score that was not computed (no known factors, or a GAN's) is a dash.
shown = [[("–" if cell == "nan" else cell) for cell in r] for r in rows]
lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)] + ["| " + " | ".join(r) + " |" for r in shown]
open("table1.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
EOF
