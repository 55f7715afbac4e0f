#!/usr/bin/env bash
# The GWAS benchmark (issue 12), on plink2 --dummy genotypes (2 % missing calls) and random codes:
#   1. 2,000 subjects x 100,000 variants: plink2 --glm with the 60 latents as phenotypes and two
#      covariates, against `study associate` with the same 60 latents as 12 regions x kappa 5 (plus the
#      omnibus), both on 2 threads, each run 3 times (median wall time);
#   2. 1,000,000 variants: ours alone, variants per second and the peak RSS (as at 100,000);
#   3. mpirun -n 2 (one thread per rank) against one rank with one thread.
# Prints a table for the README. Not part of the test suite.   scripts/gwas_benchmark.sh OUT_DIR
set -euo pipefail
out="${1:?usage: scripts/gwas_benchmark.sh OUT_DIR}"
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
mkdir -p "$out" && cd "$out"
[[ -f g100k.bed ]] || plink2 --dummy 2000 100000 0.02 0.0 acgt --seed 1 --make-bed --out g100k > /dev/null
[[ -f g1m.bed ]] || plink2 --dummy 2000 1000000 0.02 0.0 acgt --seed 2 --make-bed --out g1m > /dev/null
if [[ ! -f codes.csv ]]; then
  awk -v seed=7 'BEGIN { srand(seed); pi = atan2(0, -1)
    header = "subject"; for (r = 1; r <= 12; r++) for (k = 1; k <= 5; k++) header = header ",region" r "_" k; print header > "codes.csv"
    print "subject,c1,c2" > "subjects.csv"
    pheno = "#FID\tIID"; for (j = 1; j <= 60; j++) pheno = pheno "\tL" j; print pheno > "pheno.txt"
    print "#FID\tIID\tc1\tc2" > "covar.txt" }
    { line = $2; p = $1 "\t" $2
      for (j = 1; j <= 60; j++) { z = sqrt(-2 * log(1 - rand())) * cos(2 * pi * rand()); line = line "," z; p = p "\t" z }
      print line > "codes.csv"; print p > "pheno.txt"
      c1 = rand(); c2 = rand(); print $2 "," c1 "," c2 > "subjects.csv"; print $1 "\t" $2 "\t" c1 "\t" c2 > "covar.txt" }' g100k.fam
fi
median() { sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
timed() {  # wall seconds and peak RSS (MB) of a command
  /usr/bin/time -f "%e %M" -o time.txt "$@" > /dev/null 2> run.log || { cat run.log; exit 1; }
  awk '{ printf "%s %.0f\n", $1, $2 / 1024 }' time.txt
}
common=(--codes codes.csv --subjects subjects.csv --covariates c1,c2 --force)
plink_times=() ours_times=()
for run in 1 2 3; do
  plink_times+=("$(timed plink2 --bfile g100k --pheno pheno.txt --covar covar.txt --glm hide-covar --threads 2 --out p100k | cut -d' ' -f1)")
  read -r t rss100k < <(timed "$ledvae" --quiet study associate --genotypes g100k "${common[@]}" --threads 2 --out a100k)
  ours_times+=("$t")
done
plink=$(printf '%s\n' "${plink_times[@]}" | median)
ours=$(printf '%s\n' "${ours_times[@]}" | median)
read -r t1m rss1m < <(timed "$ledvae" --quiet study associate --genotypes g1m "${common[@]}" --threads 2 --out a1m)
read -r one _ < <(timed "$ledvae" --quiet study associate --genotypes g100k "${common[@]}" --threads 1 --out r1)
read -r two _ < <(timed mpirun --allow-run-as-root --oversubscribe -n 2 "$ledvae" --quiet study associate --genotypes g100k "${common[@]}" --threads 1 --out r2)
cmp -s r1/sumstats/omnibus.tsv r2/sumstats/omnibus.tsv && same=identical || same=DIFFERENT
echo "| what | seconds | variants/s | peak RSS MB |"
echo "|---|---|---|---|"
echo "| plink2 --glm, 60 phenotypes, 100,000 variants, 2 threads (median of 3) | $plink | $(awk -v t="$plink" 'BEGIN { printf "%.0f", 100000 / t }') | |"
echo "| study associate, 12 regions x 5 + omnibus, 100,000 variants, 2 threads (median of 3) | $ours | $(awk -v t="$ours" 'BEGIN { printf "%.0f", 100000 / t }') | $rss100k |"
echo "| study associate, 1,000,000 variants, 2 threads | $t1m | $(awk -v t="$t1m" 'BEGIN { printf "%.0f", 1000000 / t }') | $rss1m |"
echo "| study associate, 100,000 variants, 1 process x 1 thread | $one | | |"
echo "| mpirun -n 2, 1 thread each (files $same to one process's) | $two | speed-up $(awk -v a="$one" -v b="$two" 'BEGIN { printf "%.2f", a / b }') | |"
