// `study normative`: the model file written and read back gives the same deviations, the CLI fits every
// region and all latents, a planted regional growth anomaly stands out in its region only, and bad
// requests are refused naming what is wrong.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/random.h"
#include "analysis/io/csv.h"
#include "studies/normative_study.h"
#include "test_support.h"
#include "viz/display.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;
using testing::ScratchDir;

// Three regions (nose 3 latents, jaw 2, ears 2) growing with age, sex shifting the jaw, the spread
// growing with age; ages 0..18.
void write_cohort(const ScratchDir& dir, int n, std::uint64_t seed) {
  Rng rng(seed);
  std::ofstream codes(dir / "codes.csv"), subjects(dir / "subjects.csv");
  codes << "subject,nose_1,nose_2,nose_3,jaw_1,jaw_2,ears_1,ears_2\n";
  subjects << "subject,age,sex\n";
  for (int i = 0; i < n; ++i) {
    const double age = 18 * rng.uniform();
    const bool male = rng.uniform() < 0.5;
    const double sd = 0.2 * (1 + age / 9);
    subjects << "s" << i << ',' << age << ',' << (male ? "M" : "F") << '\n';
    codes << "s" << i;
    const double mean[7] = {std::sqrt(age), 0.1 * age, 0, 0.3 * age + (male ? 0.5 : 0), std::log1p(age), 0.05 * age, -0.02 * age};
    for (double m : mean) codes << ',' << m + sd * rng.normal();
    codes << '\n';
  }
}

// `study normative` of the cohort in `dir` with sex as a covariate, into dir/normative.
StudyResult<NormativeSummary> fit_with_sex(const ScratchDir& dir) {
  NormativeOptions o;
  o.reference = dir / "codes.csv";
  o.reference_subjects = dir / "subjects.csv";
  o.covariates = {"sex"};
  o.out = dir / "normative";
  return run_normative(o);
}

TEST(NormativeStudy, TheModelFileReadBackGivesTheSameDeviations) {
  ScratchDir dir;
  write_cohort(dir, 800, 1);
  const StudyResult<NormativeSummary> r = fit_with_sex(dir);
  ASSERT_EQ(r.summary.blocks.size(), 4u);  // nose, jaw, ears, all
  EXPECT_EQ(r.summary.blocks[3].name, "all");
  EXPECT_EQ(r.summary.blocks[3].latents, 7);
  EXPECT_GT(r.summary.blocks[0].spread_ratio, 1.8);  // the spread triples over the ages
  const NormativeFile file = read_normative_file(dir / "normative" / "normative.json");
  EXPECT_EQ(file.design, std::vector<std::string>({"sex=M"}));
  EXPECT_EQ(file.levels.at("sex"), std::vector<std::string>({"F", "M"}));
  EXPECT_EQ(file.age, "age");
  ASSERT_EQ(file.regions.size(), 3u);
  EXPECT_EQ(file.regions[1].latents, std::vector<std::string>({"jaw_1", "jaw_2"}));
  const Eigen::RowVectorXd male = normative_design_row(file, {{"sex", "M"}});
  EXPECT_EQ(male(0), 1);
  // The same as the model fitted in memory, to the last digits JSON keeps.
  NormativeFitOptions fit;
  const CsvTable subjects = read_csv(dir / "subjects.csv");
  Eigen::VectorXd age(800);
  Eigen::MatrixXd sex(800, 1), jaw(800, 2);
  const CsvTable codes = read_csv(dir / "codes.csv");
  for (size_t i = 0; i < 800; ++i) {
    age(static_cast<Eigen::Index>(i)) = subjects.number(i, 1);
    sex(static_cast<Eigen::Index>(i), 0) = subjects.rows[i][2] == "M";
    jaw.row(static_cast<Eigen::Index>(i)) << codes.number(i, 4), codes.number(i, 5);
  }
  const NormativeModel direct = NormativeModel::fit(age, sex, jaw, fit);
  const NormativeDeviation a = direct.deviation(4.25, male, Eigen::Vector2d(1.8, 1.7));
  const NormativeDeviation b = file.regions[1].model.deviation(4.25, male, Eigen::Vector2d(1.8, 1.7));
  EXPECT_NEAR(a.p_value, b.p_value, 1e-12 * std::max(1.0, a.p_value));
  EXPECT_NEAR(a.t2, b.t2, 1e-10 * a.t2);
  // A boy of 4 years 3 months whose jaw is 4 of its age's sd above the norm in its first latent and the
  // rest at the norm: the jaw stands out, the nose does not.
  const double sd = 0.2 * (1 + 4.25 / 9);
  const NormativeDeviation planted = file.regions[1].model.deviation(4.25, male, Eigen::Vector2d(0.3 * 4.25 + 0.5 + 4 * sd, std::log1p(4.25)));
  EXPECT_LT(planted.p_value, 0.01) << planted.p_value;
  EXPECT_GT(planted.t(0), 3);
  const NormativeDeviation nose = file.regions[0].model.deviation(4.25, male, Eigen::Vector3d(std::sqrt(4.25), 0.425, 0));
  EXPECT_GT(nose.p_value, 0.3);
}

// The growth charts' data: per region the normative mean and its 95 % band over the reference's ages at
// the given covariates; with a subject, its point, in the latent where it deviates most.
TEST(NormativeStudy, GrowthChartsShowTheBandAndTheSubjectsMostDeviatingLatent) {
  ScratchDir dir;
  write_cohort(dir, 500, 6);
  fit_with_sex(dir);
  const NormativeFile file = read_normative_file(dir / "normative" / "normative.json");
  const Eigen::RowVectorXd male = normative_design_row(file, {{"sex", "M"}});
  const std::vector<GrowthChartPanel> plain = growth_chart_panels(file, male);
  ASSERT_EQ(plain.size(), 3u);
  EXPECT_EQ(plain[1].region, "jaw");
  EXPECT_EQ(plain[1].latent, "jaw_1");
  EXPECT_FALSE(plain[1].subject);
  ASSERT_EQ(plain[1].age.size(), 61u);
  EXPECT_DOUBLE_EQ(plain[1].age.front(), file.age_min);
  EXPECT_DOUBLE_EQ(plain[1].age.back(), file.age_max);
  for (size_t i = 0; i < plain[1].age.size(); ++i) {
    const NormativeModel::Band band = file.regions[1].model.band(plain[1].age[i], male);
    EXPECT_DOUBLE_EQ(plain[1].mean[i], band.mean(0));
    EXPECT_NEAR(plain[1].upper[i] - plain[1].mean[i], 1.96 * band.sd(0), 0.01 * band.sd(0));  // t(~495) 97.5 % = 1.965
    EXPECT_NEAR(plain[1].mean[i] - plain[1].lower[i], plain[1].upper[i] - plain[1].mean[i], 1e-12);
  }
  // The jaw's second latent 5 sd above its norm at 9 years: that is the latent shown, with the subject's value.
  const double sd = 0.2 * (1 + 9.0 / 9);
  GrowthChartSubject child{9, {Eigen::Vector3d(3, 0.9, 0), Eigen::Vector2d(0.3 * 9 + 0.5, std::log1p(9.0) + 5 * sd), Eigen::Vector2d(0.45, -0.18)}};
  const std::vector<GrowthChartPanel> with = growth_chart_panels(file, male, child);
  EXPECT_EQ(with[1].latent, "jaw_2");
  ASSERT_TRUE(with[1].subject);
  EXPECT_DOUBLE_EQ(with[1].subject->first, 9);
  EXPECT_DOUBLE_EQ(with[1].subject->second, std::log1p(9.0) + 5 * sd);
  if (display_available()) {
    render_growth_charts(with, "age", dir / "growth.png");
    const testing::PngImage image = testing::read_png(dir / "growth.png");
    EXPECT_EQ(image.width, 4 * 360);
    EXPECT_EQ(image.height, 260);
  }
}

TEST(NormativeStudy, TheCommandFitsEveryRegionAndRefusesWhatItCannotFit) {
  ScratchDir dir;
  write_cohort(dir, 400, 2);
  const std::string args = "study normative --reference " + (dir / "codes.csv").string() + " --reference-subjects " + (dir / "subjects.csv").string();
  const auto ok = run_ledvae(args + " --covariates sex --out " + (dir / "n").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("normative model from 400 reference subjects"), std::string::npos) << ok.output;
  for (const char* f : {"normative.json", "fit.csv", "bands.csv", "summary.json"}) EXPECT_TRUE(fs::exists(dir / "n" / f)) << f;
  const CsvTable bands = read_csv(dir / "n" / "bands.csv");
  EXPECT_EQ(bands.rows.size(), 41u * 7u);  // 41 ages x 7 latents of the three regions
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "n" / "summary.json"));
  EXPECT_EQ(summary["study"], "normative");

  const auto no_age = run_ledvae(args + " --age months --out " + (dir / "m").string());
  EXPECT_EQ(no_age.exit_code, 3) << no_age.output;
  EXPECT_NE(no_age.output.find("months"), std::string::npos) << no_age.output;
  EXPECT_FALSE(fs::exists(dir / "m"));
  const auto bad_df = run_ledvae(args + " --max-age-df 0 --out " + (dir / "d").string());
  EXPECT_EQ(bad_df.exit_code, 2) << bad_df.output;
  write_cohort(dir, 4, 3);  // too few for three latents and a line in age
  const auto few = run_ledvae(args + " --out " + (dir / "f").string());
  EXPECT_EQ(few.exit_code, 3) << few.output;
  EXPECT_NE(few.output.find("reference subjects cannot carry"), std::string::npos) << few.output;
}

TEST(NormativeStudy, ALevelTheReferenceNeverHadIsRefused) {
  ScratchDir dir;
  write_cohort(dir, 300, 4);
  fit_with_sex(dir);
  const NormativeFile file = read_normative_file(dir / "normative" / "normative.json");
  const std::string message = testing::input_error_of([&] { normative_design_row(file, {{"sex", "X"}}); });
  EXPECT_NE(message.find("the reference has no subject with 'X' (its levels: F, M)"), std::string::npos) << message;
  EXPECT_NE(testing::input_error_of([&] { normative_design_row(file, {}); }).find("--covariate sex=VALUE"), std::string::npos);
  EXPECT_NE(testing::input_error_of([&] { normative_design_row(file, {{"sex", "F"}, {"bmi", "21"}}); })
                .find("the normative model has no covariate 'bmi' (its covariates: sex)"),
            std::string::npos);
  testing::write_text(dir / "broken.json", R"({"format": "ledvae normative model", "version": 1})");
  EXPECT_NE(testing::input_error_of([&] { read_normative_file(dir / "broken.json"); }).find("broken.json: not a readable normative model"),
            std::string::npos);
}

// `study profile --normative`: a subject's regions against their norms at its age (the model's own
// deviation of the same code, to the digits the table keeps), the refusals of a missing age, an age outside
// the reference and a missing covariate; the normative file must describe the profiled model's regions.
TEST(NormativeStudy, ProfileAgainstTheNormativeModelAtTheSubjectsAge) {
  ScratchDir dir;
  ASSERT_EQ(run_ledvae("phantom --vertices 3000 --out " + (dir / "ph").string()).exit_code, 0);
  const std::string tmpl = " --template " + (dir / "ph" / "phantom.ply").string() + " --palette " + (dir / "ph" / "palette.csv").string();
  ASSERT_EQ(run_ledvae("synth" + tmpl + " --subjects 160 --seed 5 --factors-per-region 2 --out " + (dir / "pop").string()).exit_code, 0);
  ASSERT_EQ(run_ledvae("prepare --kappa 3" + tmpl + " --data " + (dir / "pop" / "meshes").string() + " --out " + (dir / "model").string()).exit_code, 0);
  ASSERT_EQ(run_ledvae("train --arch pca --model " + (dir / "model").string()).exit_code, 0);
  const auto encoded = run_ledvae("encode --model " + (dir / "model").string() + " --scans " + (dir / "pop" / "meshes").string() + " --out " +
                                  (dir / "codes.csv").string());
  ASSERT_EQ(encoded.exit_code, 0) << encoded.output;
  const CsvTable codes = read_csv(dir / "codes.csv");
  Rng rng(8);
  {
    std::ofstream subjects(dir / "subjects.csv");
    subjects << "subject,age,sex\n";
    for (const auto& row : codes.rows) subjects << row[0] << ',' << 18 * rng.uniform() << ',' << (rng.uniform() < 0.5 ? "F" : "M") << '\n';
  }
  const std::string subject = codes.rows[7][0];
  // The profiled subject is in the reference here; the comparison below is of the same code either way.
  ASSERT_EQ(run_ledvae("study normative --reference " + (dir / "codes.csv").string() + " --reference-subjects " + (dir / "subjects.csv").string() +
                       " --covariates sex --out " + (dir / "normative").string()).exit_code, 0);
  const std::string profile = "study profile --model " + (dir / "model").string() + " --normative " + (dir / "normative" / "normative.json").string() +
                              " --scan " + (dir / "pop" / "meshes" / (subject + ".ply")).string();
  const auto r = run_ledvae(profile + " --age 6.5 --covariate sex=F --out " + (dir / "profile").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("at age 6.5 against the normative model of 160 reference subjects"), std::string::npos) << r.output;
  const NormativeFile file = read_normative_file(dir / "normative" / "normative.json");
  const CsvTable results = read_csv(dir / "profile" / "results.csv");
  ASSERT_EQ(results.rows.size(), file.regions.size());
  const Eigen::RowVectorXd female = normative_design_row(file, {{"sex", "F"}});
  for (size_t k = 0; k < file.regions.size(); ++k) {
    Eigen::VectorXd code(3);
    for (int j = 0; j < 3; ++j) code(j) = codes.number(7, codes.column(file.regions[k].latents[static_cast<size_t>(j)]));
    const NormativeDeviation d = file.regions[k].model.deviation(6.5, female, code);
    EXPECT_EQ(results.rows[k][0], file.regions[k].name);
    EXPECT_NEAR(results.number(k, results.column("percentile")), d.f_percentile, 1e-4 * std::max(1.0, d.f_percentile)) << file.regions[k].name;
  }
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "profile" / "summary.json"));
  if (display_available()) {
    EXPECT_TRUE(fs::exists(dir / "profile" / "growth_charts.png"));
  }
  EXPECT_EQ(summary["age"], 6.5);
  EXPECT_NE(summary["normative"].get<std::string>().find("normative.json"), std::string::npos);
  EXPECT_EQ(summary["omnibus"]["latents"], 36);
  for (const auto& [args, message] : {std::pair<std::string, std::string>{" --covariate sex=F", "--normative needs the subject's --age"},
                                      {" --age 30 --covariate sex=F", "lies outside the reference's range"},
                                      {" --age 5", "needs the subject's 'sex' (--covariate sex=VALUE)"},
                                      {" --age 5 --covariate sex=X", "the reference has no subject with 'X'"}}) {
    const auto refused = run_ledvae(profile + args + " --out " + (dir / "refused").string());
    EXPECT_NE(refused.exit_code, 0) << args;
    EXPECT_NE(refused.output.find(message), std::string::npos) << args << "\n" << refused.output;
    EXPECT_FALSE(fs::exists(dir / "refused")) << args;
  }
}

}  // namespace
}  // namespace ledvae
