// `study associate` as a GWAS: P values equal plink2 --glm's (plink2, a Debian package the set-up
// installs, on its own --dummy data) to every digit it prints; a .bed and the VCF plink2 exports from it
// give identical files; a planted variant is a lead of its region only; filters, joins and the files
// follow the options; mpirun -n 2 writes byte for byte what one process writes; bad input is one line,
// exit 3, nothing written.
#include <gtest/gtest.h>

#include <csignal>

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/progress.h"
#include "analysis/core/random.h"
#include "analysis/io/csv.h"
#include "analysis/io/sumstats.h"
#include "studies/associate_study.h"
#include "test_support.h"
#include "viz/display.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;
using testing::ScratchDir;
using testing::write_text;

void shell(const std::string& command) {
  const int status = std::system((command + " > /dev/null 2>&1").c_str());
  ASSERT_EQ(status, 0) << command;
}

std::vector<std::vector<std::string>> tsv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream l(line);
    std::string cell;
    while (std::getline(l, cell, '\t')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

int column_of(const std::vector<std::string>& header, const std::string& name) {
  for (size_t c = 0; c < header.size(); ++c)
    if (header[c] == name) return static_cast<int>(c);
  ADD_FAILURE() << "no column " << name;
  return 0;
}

// |ours - printed| within one unit of the printed value's last digit (plink2 prints 6 significant digits).
void expect_equal_to_printed(double ours, const std::string& printed, const std::string& what) {
  const double theirs = std::stod(printed);
  const double unit = theirs == 0 ? 1e-300 : std::pow(10.0, std::floor(std::log10(std::fabs(theirs))) - 5);
  EXPECT_LE(std::fabs(ours - theirs), unit * (1 + 1e-9)) << what << ": ours " << ours << ", plink2 " << printed;
}

// plink2's dummy cohort (300 samples, 800 variants, 2 % missing calls, a quantitative phenotype), two
// covariates, and codes of one region ("face", kappa 1) holding the phenotype.
void write_dummy_cohort(const ScratchDir& dir) {
  shell("cd " + dir.path().string() + " && plink2 --dummy 300 800 0.02 0.0 acgt scalar-pheno --seed 5 --make-bed --out d");
  std::ifstream fam(dir / "d.fam");
  std::ofstream codes(dir / "codes.csv"), subjects(dir / "subjects.csv"), covar(dir / "covar.txt");
  codes << "subject,face_1\n";
  subjects << "subject,age,bmi\n";
  covar << "#FID\tIID\tage\tbmi\n";
  Rng rng(3);
  std::string fid, iid, father, mother, sex, phenotype;
  while (fam >> fid >> iid >> father >> mother >> sex >> phenotype) {
    char age[32], bmi[32];
    std::snprintf(age, sizeof age, "%.6f", 40 + 10 * rng.normal());
    std::snprintf(bmi, sizeof bmi, "%.6f", 25 + 3 * rng.normal());
    codes << iid << ',' << phenotype << '\n';
    subjects << iid << ',' << age << ',' << bmi << '\n';
    covar << fid << '\t' << iid << '\t' << age << '\t' << bmi << '\n';
  }
}

TEST(AssociateStudy, OneLatentGivesPlink2GlmPValues) {
  ScratchDir dir;
  write_dummy_cohort(dir);
  shell("cd " + dir.path().string() + " && plink2 --bfile d --covar covar.txt --glm hide-covar omit-ref cols=+a1freq --out o");  // omit-ref: A1 = ALT, as ours
  AssociateOptions o;
  o.codes = dir / "codes.csv";
  o.genotypes = dir / "d";
  o.subjects = dir / "subjects.csv";
  o.covariates = {"age", "bmi"};
  o.block = 97;
  o.out = dir / "out";
  const AssociateResult r = run_associate(o, Progress(false));
  const auto ours = tsv_rows(read_sumstats_text(r.folder / "sumstats" / "face.tsv"));
  const auto plink = tsv_rows(read_file_bytes(dir / "o.PHENO1.glm.linear"));
  ASSERT_EQ(ours[0][0], "#CHROM");
  std::map<std::string, size_t> row_of;
  for (size_t k = 1; k < ours.size(); ++k) row_of[ours[k][2]] = k;
  const auto& h = plink[0];
  const int id = column_of(h, "ID"), p = column_of(h, "P"), t = column_of(h, "T_STAT"), obs = column_of(h, "OBS_CT"),
            freq = column_of(h, "A1_FREQ"), a1 = column_of(h, "A1");
  const auto& oh = ours[0];
  const int our_p = column_of(oh, "P"), our_f = column_of(oh, "F_STAT"), our_obs = column_of(oh, "OBS_CT"), our_freq = column_of(oh, "A1_FREQ"),
            our_a1 = column_of(oh, "A1"), our_log = column_of(oh, "LOG10_P");
  int compared = 0;
  for (size_t k = 1; k < plink.size(); ++k) {
    if (plink[k][p] == "NA") continue;
    ASSERT_TRUE(row_of.count(plink[k][id])) << plink[k][id];
    const auto& mine = ours[row_of[plink[k][id]]];
    EXPECT_EQ(mine[our_a1], plink[k][a1]);
    EXPECT_EQ(mine[our_obs], plink[k][obs]) << plink[k][id];
    // The statistic: F = T_STAT^2 to T_STAT's printed digits. The P: plink2 2.00a3.5 prints its P with up to
    // about 1e-5 relative error against the exact Student-t tail of its own T_STAT (Boost's; e.g. 0.0661175
    // for 0.066118), so ours is held to that exact tail at plink2's T_STAT, within what T's rounding moves
    // it, and to plink2's printed P within 2e-5 relative.
    const double ours_p = std::pow(10.0, -std::stod(mine[our_log]));
    const double tt = std::stod(plink[k][t]);
    const double df = std::stod(mine[column_of(oh, "DF2")]);
    const boost::math::students_t student(df);
    const double t_unit = std::pow(10.0, std::floor(std::log10(std::fabs(tt))) - 5);
    const double p_of_their_t = 2 * boost::math::cdf(boost::math::complement(student, std::fabs(tt)));
    const double p_moved_by_rounding = 2 * boost::math::pdf(student, tt) * t_unit;
    EXPECT_NEAR(ours_p, p_of_their_t, 3 * p_moved_by_rounding + 1e-12) << plink[k][id];
    EXPECT_NEAR(ours_p, std::stod(plink[k][p]), 2e-5 * ours_p) << plink[k][id];
    EXPECT_NEAR(std::sqrt(std::stod(mine[our_f])), std::fabs(tt), 1.01 * t_unit) << plink[k][id];
    expect_equal_to_printed(std::stod(mine[our_freq]), plink[k][freq], plink[k][id] + " A1_FREQ");
    ++compared;
  }
  EXPECT_GT(compared, 700);
  EXPECT_EQ(r.summary.join.analysed, 300);
  EXPECT_EQ(r.summary.missing_calls, "complete-case");
}

// Codes of three regions (kappa 2, 3, 2) for plink2's dummy samples, the first region carrying snp7.
void write_region_codes(const ScratchDir& dir, bool planted) {
  std::ifstream fam(dir / "d.fam");
  std::vector<std::string> iids;
  std::string line;
  while (std::getline(fam, line)) {
    std::istringstream l(line);
    std::string fid, iid;
    l >> fid >> iid;
    iids.push_back(iid);
  }
  std::vector<float> snp7(iids.size(), 0);
  if (planted) {  // the dosage of variant 8 (snp7) from a one-variant export
    shell("cd " + dir.path().string() + " && plink2 --bfile d --snp snp7 --export A --out one");
    const auto rows = tsv_rows(read_file_bytes(dir / "one.raw"));
    for (size_t k = 1; k < rows.size(); ++k) snp7[k - 1] = rows[k].back() == "NA" ? 1.0f : std::stof(rows[k].back());
  }
  std::ofstream codes(dir / "regions.csv");
  codes << "subject,nose_1,nose_2,jaw_1,jaw_2,jaw_3,ears_1,ears_2\n";
  Rng rng(17);
  for (size_t i = 0; i < iids.size(); ++i) {
    codes << iids[i];
    for (int k = 0; k < 7; ++k) {
      double v = rng.normal();
      if (k == 1) v += 1.2 * (snp7[i] - 1);
      codes << ',' << v;
    }
    codes << '\n';
  }
}

TEST(AssociateStudy, PlinkAndItsVcfExportGiveIdenticalFilesAndThePlantedLead) {
  ScratchDir dir;
  write_dummy_cohort(dir);
  write_region_codes(dir, true);
  shell("cd " + dir.path().string() + " && plink2 --bfile d --export vcf id-paste=iid --out v");
  const std::string common = " --codes " + (dir / "regions.csv").string() + " --subjects " + (dir / "subjects.csv").string() +
                             " --covariates age --block 150 --threads 2";
  const auto bed = run_ledvae("study associate --genotypes " + (dir / "d").string() + common + " --out " + (dir / "bed").string());
  ASSERT_EQ(bed.exit_code, 0) << bed.output;
  const auto vcf = run_ledvae("study associate --genotypes " + (dir / "v.vcf").string() + common + " --out " + (dir / "vcf").string());
  ASSERT_EQ(vcf.exit_code, 0) << vcf.output;
  for (const char* f : {"sumstats/nose.tsv", "sumstats/jaw.tsv", "sumstats/ears.tsv", "sumstats/omnibus.tsv", "leads.tsv", "regions.csv"})
    EXPECT_EQ(read_file_bytes(dir / "bed" / f), read_file_bytes(dir / "vcf" / f)) << f;
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "bed" / "summary.json")).get<AssociateSummary>();
  EXPECT_EQ(summary.genotype_format, "plink-bed");
  EXPECT_EQ(summary.variants.read, 800);
  ASSERT_FALSE(summary.leads.empty());
  EXPECT_EQ(summary.leads.front().id, "snp7");
  EXPECT_TRUE(summary.leads.front().genome_wide);
  EXPECT_TRUE(summary.leads.front().test == "nose" || summary.leads.front().test == "omnibus") << summary.leads.front().test;
  for (const LeadVariant& l : summary.leads)
    if (l.genome_wide) EXPECT_TRUE(l.test == "nose" || l.test == "omnibus") << l.test << " " << l.id;
  ASSERT_EQ(summary.per_test.size(), 4u);
  EXPECT_EQ(summary.per_test[3].test, "omnibus");
  EXPECT_EQ(summary.per_test[3].df1, 7);
  EXPECT_NE(bed.output.find("lambda_GC"), std::string::npos) << bed.output;
  if (display_available()) {
    EXPECT_TRUE(fs::exists(dir / "bed" / "manhattan.png"));
    EXPECT_TRUE(fs::exists(dir / "bed" / "qq.png"));
  }
}

TEST(AssociateStudy, FiltersJoinsAndCompressionAreCountedAndRecorded) {
  ScratchDir dir;
  write_dummy_cohort(dir);
  write_region_codes(dir, false);
  // Codes of two extra subjects without genotypes; one subject without covariates.
  {
    std::ofstream codes(dir / "regions.csv", std::ios::app);
    codes << "ghost1,0.1,0.2,0.3,0.4,0.5,0.6,0.7\nghost2,0.2,0.1,0.3,0.5,0.4,0.6,0.8\n";
    std::string text = read_file_bytes(dir / "subjects.csv");
    text = text.substr(0, text.rfind('\n', text.size() - 2) + 1);  // the last subject loses its row
    write_text(dir / "subjects.csv", text);
    write_text(dir / "keep.txt", "snp1\nsnp2\nsnp3\nsnp4\nsnp5\nsnp6\nsnp7\nsnp8\nsnp9\nsnp10\n");
  }
  AssociateOptions o;
  o.codes = dir / "regions.csv";
  o.genotypes = dir / "d.bed";
  o.subjects = dir / "subjects.csv";
  o.covariates = {"bmi"};
  o.extract = dir / "keep.txt";
  o.maf = 0.2;
  o.geno = 0.03;
  o.gzip = true;
  o.missing = MissingCalls::MeanImputation;
  o.out = dir / "out";
  const AssociateResult r = run_associate(o, Progress(false));
  const AssociateSummary& s = r.summary;
  EXPECT_EQ(s.join.code_subjects, 302);
  EXPECT_EQ(s.join.genotype_samples, 300);
  EXPECT_EQ(s.join.codes_without_genotypes, 2);
  EXPECT_EQ(s.join.without_covariates, 1);
  EXPECT_EQ(s.join.analysed, 299);
  EXPECT_EQ(s.join.matched_on, "IID");
  EXPECT_EQ(s.variants.read, 800);
  EXPECT_EQ(s.variants.filtered_extract, 790);
  EXPECT_EQ(s.variants.tested + s.variants.filtered_maf + s.variants.filtered_missing_rate + s.variants.monomorphic + s.variants.untestable, 10);
  EXPECT_GT(s.variants.filtered_maf + s.variants.filtered_missing_rate, 0);
  EXPECT_EQ(s.missing_calls, "mean-imputation");
  const std::string bytes = read_file_bytes(r.folder / "sumstats" / "jaw.tsv.gz");
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x1f);
  const auto rows = tsv_rows(read_sumstats_text(r.folder / "sumstats" / "jaw.tsv.gz"));
  EXPECT_EQ(static_cast<long long>(rows.size()) - 1, s.variants.tested);
  for (size_t k = 1; k < rows.size(); ++k) EXPECT_EQ(rows[k][7], "299");  // OBS_CT: every analysed subject under mean imputation
  const CsvTable regions = read_csv(r.folder / "regions.csv");
  EXPECT_EQ(regions.rows.size(), 4u);
}

TEST(AssociateStudy, MpirunWritesWhatOneProcessWrites) {
  ScratchDir dir;
  write_dummy_cohort(dir);
  write_region_codes(dir, true);
  const std::string args = "study associate --genotypes " + (dir / "d").string() + " --codes " + (dir / "regions.csv").string() +
                           " --subjects " + (dir / "subjects.csv").string() + " --covariates age,bmi --block 64 --threads 1 --gzip";
  const auto one = run_ledvae(args + " --out " + (dir / "one").string());
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const auto two = run_ledvae(args + " --out " + (dir / "two").string(), "mpirun --allow-run-as-root --oversubscribe -n 2");
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_NE(two.output.find("2 process(es)"), std::string::npos) << two.output;
  for (const char* f : {"sumstats/nose.tsv.gz", "sumstats/jaw.tsv.gz", "sumstats/ears.tsv.gz", "sumstats/omnibus.tsv.gz", "leads.tsv", "regions.csv"})
    EXPECT_EQ(read_file_bytes(dir / "one" / f), read_file_bytes(dir / "two" / f)) << f;
  auto a = nlohmann::json::parse(read_file_bytes(dir / "one" / "summary.json"));
  auto b = nlohmann::json::parse(read_file_bytes(dir / "two" / "summary.json"));
  EXPECT_EQ(a["processes"], 1);
  EXPECT_EQ(b["processes"], 2);
  for (const char* key : {"per_test", "leads", "top", "variants", "join", "significant_bonferroni"}) EXPECT_EQ(a[key], b[key]) << key;
}

TEST(AssociateStudy, SigtermStopsTheStudyWithExit143AndNoPartialSummaryStatistics) {
  ScratchDir dir;
  shell("cd " + dir.path().string() + " && plink2 --dummy 300 400000 0.02 0.0 acgt scalar-pheno --seed 5 --make-bed --out d");
  write_region_codes(dir, false);
  auto staged = [&] {
    for (const auto& e : fs::directory_iterator(dir.path()))
      if (e.path().filename().string().rfind(".out.partial-", 0) == 0) return true;
    return false;
  };
  const testing::SignalledRun run = testing::signal_ledvae_when(
      {"study", "associate", "--genotypes", (dir / "d").string(), "--codes", (dir / "regions.csv").string(), "--block", "256",
       "--threads", "1", "--out", (dir / "out").string()},
      staged, SIGTERM, 120);
  ASSERT_TRUE(run.ready) << run.output;
  EXPECT_EQ(run.exit_code, 128 + SIGTERM) << run.output;
  EXPECT_NE(run.output.find("interrupted by SIGTERM after "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("variants; no summary statistics were kept"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.find(".partial-") == std::string::npos && name.find(".lock") == std::string::npos) << name;
  }
}

// A rank of an mpirun job killed (kill -9, as the out-of-memory killer or a lost node would): mpirun ends
// the others with SIGTERM; process 0, which holds the staged summary statistics, stops waiting for the
// dead rank's block, removes them and says so. The job fails, nothing is left, and a rerun writes it all.
TEST(AssociateStudy, MpirunWithOneRankKilledStopsWithAClearErrorAndLeavesNoSummaryStatistics) {
  ScratchDir dir;
  shell("cd " + dir.path().string() + " && plink2 --dummy 300 1000000 0.02 0.0 acgt scalar-pheno --seed 5 --make-bed --out d");
  write_region_codes(dir, false);
  auto staged = [&] {
    for (const auto& e : fs::directory_iterator(dir.path()))
      if (e.path().filename().string().rfind(".out.partial-", 0) == 0) return true;
    return false;
  };
  const std::vector<std::string> command = {"mpirun", "--allow-run-as-root", "--oversubscribe", "-n", "2", LEDVAE_BINARY, "--quiet",
                                            "study", "associate", "--genotypes", (dir / "d").string(), "--codes", (dir / "regions.csv").string(),
                                            "--block", "256", "--threads", "1", "--out", (dir / "out").string()};
  const testing::SignalledRun run = testing::signal_when(
      command, staged, SIGKILL, [](pid_t mpirun) { return testing::child_with_environment(mpirun, "OMPI_COMM_WORLD_RANK=1"); }, 120);
  ASSERT_TRUE(run.ready) << run.output;
  EXPECT_NE(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("exited on signal 9"), std::string::npos) << run.output;  // mpirun names the rank that died
  EXPECT_NE(run.output.find("ledvae study associate: interrupted by SIGTERM "), std::string::npos) << run.output;  // mostly "while waiting for rank 1"
  EXPECT_NE(run.output.find("mpirun stops every rank with SIGTERM when one of them fails"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("variants; no summary statistics were kept"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("internal error"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.find(".partial-") == std::string::npos && name.find(".lock") == std::string::npos) << name;
  }
}

TEST(AssociateStudy, BadInputIsOneLineExitThreeAndNothingWritten) {
  ScratchDir dir;
  write_dummy_cohort(dir);
  const std::string codes = " --codes " + (dir / "codes.csv").string();
  const auto expect_refused = [&](const std::string& genotypes, const std::string& extra, const std::string& message) {
    const auto r = run_ledvae("study associate --genotypes " + genotypes + codes + extra + " --out " + (dir / "out").string());
    EXPECT_EQ(r.exit_code, 3) << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out"));
  };
  // A .bed one byte short of 3 + 800 x 75.
  std::string bed = read_file_bytes(dir / "d.bed");
  write_text(dir / "short.bed", bed.substr(0, bed.size() - 1));
  fs::copy_file(dir / "d.bim", dir / "short.bim");
  fs::copy_file(dir / "d.fam", dir / "short.fam");
  expect_refused((dir / "short").string(), "", "short.bed: 60002 bytes, but 800 variants");
  bed[2] = 0;
  write_text(dir / "im.bed", bed);
  fs::copy_file(dir / "d.bim", dir / "im.bim");
  fs::copy_file(dir / "d.fam", dir / "im.fam");
  expect_refused((dir / "im").string(), "", "individual-major");
  write_text(dir / "nogt.vcf", "##fileformat=VCFv4.2\n##contig=<ID=1>\n##FORMAT=<ID=AD,Number=R,Type=Integer,Description=\"d\">\n"
                               "#CHROM\tPOS\tID\tREF\tALT\tQUAL\tFILTER\tINFO\tFORMAT\tper0\n1\t1\trs1\tA\tG\t.\t.\t.\tAD\t1,2\n");
  expect_refused((dir / "nogt.vcf").string(), "", "neither FORMAT/DS nor FORMAT/GT");
  std::string fam = read_file_bytes(dir / "d.fam");
  for (size_t at = fam.find("per"); at != std::string::npos; at = fam.find("per", at + 1)) fam.replace(at, 3, "xyz");
  fs::copy_file(dir / "d.bed", dir / "other.bed");
  fs::copy_file(dir / "d.bim", dir / "other.bim");
  write_text(dir / "other.fam", fam);
  expect_refused((dir / "other").string(), "", "no subject of");
  std::string subjects = read_file_bytes(dir / "subjects.csv");
  const size_t line3 = subjects.find('\n', subjects.find('\n', subjects.find('\n') + 1) + 1) + 1;
  subjects.replace(subjects.find(',', line3) + 1, 1, "x");  // age of the third subject: "x..." is not a number
  write_text(dir / "bad_subjects.csv", subjects);
  expect_refused((dir / "d").string(), " --subjects " + (dir / "bad_subjects.csv").string() + " --covariates age", "line 4, column 'age'");
}

TEST(AssociateStudy, BadOptionsAreUsageErrors) {
  ScratchDir dir;
  AssociateOptions o;
  o.codes = dir / "codes.csv";
  o.genotypes = dir / "d";
  o.out = dir / "out";
  AssociateOptions no_subjects = o, no_block = o, bad_maf = o, thresholds = o;
  no_subjects.covariates = {"age"};
  no_block.block = 0;
  bad_maf.maf = 0.7;
  thresholds.suggestive = 1e-9;
  for (const AssociateOptions& bad : {no_subjects, no_block, bad_maf, thresholds}) EXPECT_THROW(run_associate(bad, Progress(false)), UsageError);
  EXPECT_FALSE(fs::exists(dir / "out"));
  const auto r = run_ledvae("study associate --codes c.csv --genotypes g --missing drop");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--missing must be complete-case or mean-imputation"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace ledvae
