// `study compare` on hand-made code tables: run_compare finds a known difference and its files are
// reproducible; the command refuses bad input with exit 3 (bad options: 2) and no results folder.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <nlohmann/json.hpp>

#include "analysis/io/csv.h"
#include "analysis/core/files.h"
#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/progress.h"
#include "analysis/core/random.h"
#include "studies/compare_study.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;
using testing::ScratchDir;

// Three regions with three latents; cases (the first `cases` subjects) have +shift on jaw_1.
void write_cohort(const fs::path& dir, int cases, int controls, double shift, std::uint64_t seed) {
  std::ofstream codes(dir / "codes.csv"), subjects(dir / "subjects.csv");
  codes << "subject,file";
  for (const char* r : {"nose", "jaw", "ears"})
    for (int k = 1; k <= 3; ++k) codes << ',' << r << '_' << k;
  codes << '\n';
  subjects << "subject,group,age,sex\n";
  Rng rng(seed);
  for (int s = 0; s < cases + controls; ++s) {
    const bool is_case = s < cases;
    codes << "s" << s << ",s" << s << ".ply";
    for (int c = 0; c < 9; ++c) {
      char cell[32];
      std::snprintf(cell, sizeof cell, "%.9g", rng.normal() + (is_case && c == 3 ? shift : 0.0));
      codes << ',' << cell;
    }
    codes << '\n';
    subjects << "s" << s << ',' << (is_case ? "case" : "control") << ',' << 40 + s % 17 << ',' << (s % 3 ? "F" : "M") << '\n';
  }
}

std::string args(const ScratchDir& dir, const std::string& extra = "", const std::string& group = "group") {
  return "study compare --codes " + (dir / "codes.csv").string() + " --subjects " + (dir / "subjects.csv").string() +
         " --group " + group + " --permutations 999 --out " + (dir / "out").string() + " " + extra;
}

CompareOptions options(const ScratchDir& dir) {
  CompareOptions o;
  o.codes = dir / "codes.csv";
  o.subjects = dir / "subjects.csv";
  o.group = "group";
  o.permutations = 999;
  o.out = dir / "out";
  return o;
}

TEST(CompareStudy, FindsTheShiftedRegionAndIsReproducible) {
  ScratchDir dir;
  write_cohort(dir.path(), 40, 50, 1.0, 3);
  const CompareResult r = run_compare(options(dir));
  ASSERT_EQ(r.regions.size(), 3u);
  EXPECT_EQ(r.regions[1].region, "jaw");
  EXPECT_LT(r.regions[1].q, 0.01);
  EXPECT_LT(r.regions[1].permutation_p, 0.01);
  EXPECT_GT(r.regions[0].q, 0.05);
  EXPECT_GT(r.regions[2].q, 0.05);
  EXPECT_EQ(r.regions[1].test, "hotelling");
  EXPECT_EQ(r.summary.reference, "case");  // sorted levels: case < control
  EXPECT_EQ(r.folder, dir / "out");
  // the files hold the same numbers, and summary.json is the typed summary
  const CsvTable t = read_csv(dir / "out" / "results.csv");
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[1][0], "jaw");
  EXPECT_NEAR(t.number(1, t.column("q")), r.regions[1].q, 1e-9 * r.regions[1].q);
  EXPECT_NEAR(t.number(1, t.column("permutation_p")), r.regions[1].permutation_p, 1e-9 * r.regions[1].permutation_p);
  EXPECT_EQ(t.rows[1][t.column("test")], "hotelling");
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["reference"], "case");
  EXPECT_EQ(summary, nlohmann::json(r.summary));
  EXPECT_EQ(nlohmann::json(summary.get<CompareSummary>()), summary);  // from_json reads back every key
  EXPECT_FALSE(summary.contains("effect_maps"));
  EXPECT_FALSE(summary.contains("model"));
  const CsvTable latents = read_csv(dir / "out" / "latents.csv");
  EXPECT_EQ(latents.rows.size(), 9u);
  const std::string first = read_file_bytes(dir / "out" / "results.csv");
  CompareOptions one_thread = options(dir);
  one_thread.force = true;
  one_thread.threads = 1;
  EXPECT_EQ(run_compare(one_thread).regions.size(), 3u);
  EXPECT_EQ(read_file_bytes(dir / "out" / "results.csv"), first);  // same seed, any thread count
  // the command, without a display: the same numbers, no figure, and summary.json and the output say why
  const auto headless = run_ledvae(args(dir, "--force"), "env -u DISPLAY");
  ASSERT_EQ(headless.exit_code, 0) << headless.output;
  EXPECT_EQ(read_file_bytes(dir / "out" / "results.csv"), first);
  EXPECT_FALSE(fs::exists(dir / "out" / "minus_log10_q.png"));
  EXPECT_EQ(nlohmann::json::parse(read_file_bytes(dir / "out" / "summary.json"))["figures"], "skipped: no X display");
  EXPECT_NE(headless.output.find("figures skipped: no X display"), std::string::npos) << headless.output;
  EXPECT_NE(headless.output.find(", hotelling, 999 permutations\n"), std::string::npos) << headless.output;
  EXPECT_NE(headless.output.find("\njaw "), std::string::npos) << headless.output;
  EXPECT_NE(headless.output.find("results: " + (dir / "out").string() + "\n"), std::string::npos) << headless.output;
}

// register's regions.csv for the cohort: the jaw unreliable for the first `unreliable_jaws` subjects.
void write_region_reliability(const fs::path& file, int subjects, int unreliable_jaws) {
  std::ofstream f(file);
  f << "subject,region,vertices,support_share,distance_median_mm,reliable\n";
  for (int s = 0; s < subjects; ++s)
    for (const char* r : {"nose", "jaw", "ears"})
      f << "s" << s << ',' << r << ",100,0.9,0.2," << (std::string(r) == "jaw" && s < unreliable_jaws ? 0 : 1) << '\n';
}

TEST(CompareStudy, ARegionWhoseRegistrationIsUnreliableIsMarkedNotCalledSignificant) {
  ScratchDir dir;
  write_cohort(dir.path(), 40, 50, 1.0, 3);
  CompareOptions o = options(dir);
  o.registration_regions = dir / "regions.csv";
  write_region_reliability(o.registration_regions, 90, 9);  // 10 %: not more than the default share
  CompareResult r = run_compare(o);
  EXPECT_EQ(r.regions[1].unreliable_registrations, 9);
  EXPECT_FALSE(r.regions[1].registration_unreliable);
  EXPECT_EQ(r.summary.significant_at_q_0_05, std::vector<std::string>{"jaw"});
  EXPECT_EQ(read_csv(dir / "out" / "results.csv").rows[1][read_csv(dir / "out" / "results.csv").column("unreliable_registrations")], "9");
  write_region_reliability(o.registration_regions, 90, 10);  // 11 %
  o.force = true;
  r = run_compare(o);
  EXPECT_TRUE(r.regions[1].registration_unreliable);
  EXPECT_LT(r.regions[1].q, 0.01);  // the test itself is unchanged
  EXPECT_TRUE(r.summary.significant_at_q_0_05.empty());
  EXPECT_EQ(r.summary.unreliable_registration, std::vector<std::string>{"jaw"});
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["regions"][1]["unreliable_registrations"], 10);
  EXPECT_EQ(nlohmann::json(summary.get<CompareSummary>()), summary);
  const auto cli = run_ledvae(args(dir, "--force --registration-regions " + o.registration_regions.string()));
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_NE(cli.output.find("registration unreliable for 10 subjects (not called significant)"), std::string::npos) << cli.output;
  // A subject the registration does not know, and a bad share, are refused.
  write_region_reliability(o.registration_regions, 80, 0);
  EXPECT_THROW(run_compare(o), InputError);
  o.max_unreliable_share = 1.5;
  EXPECT_THROW(run_compare(o), UsageError);
}

TEST(CompareStudy, ManovaAndMancovaRoutes) {
  ScratchDir dir;
  write_cohort(dir.path(), 40, 50, 1.0, 5);
  CompareOptions o = options(dir);
  o.covariates = {"age", "sex"};
  o.reference = "control";
  const CompareResult r = run_compare(o);
  ASSERT_EQ(r.regions.size(), 3u);
  EXPECT_EQ(r.regions[1].test, "mancova-pillai");
  EXPECT_LT(r.regions[1].q, 0.01);
  EXPECT_EQ(r.summary.covariates, (std::vector<std::string>{"age", "sex=M"}));
  EXPECT_EQ(r.summary.reference, "control");
  const CsvTable t = read_csv(dir / "out" / "results.csv");
  EXPECT_EQ(t.rows[1][t.column("test")], "mancova-pillai");
  EXPECT_LT(t.number(1, t.column("q")), 0.01);
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["covariates"], nlohmann::json({"age", "sex=M"}));
  // the command prints the covariates as given
  const auto printed = run_ledvae(args(dir, "--force --covariates age,sex --reference control"));
  ASSERT_EQ(printed.exit_code, 0) << printed.output;
  EXPECT_NE(printed.output.find("(reference control), mancova-pillai, covariates age,sex, 999 permutations"), std::string::npos)
      << printed.output;
}

TEST(CompareStudy, BadOptionsAreUsageErrorsAndWriteNothing) {
  ScratchDir dir;
  write_cohort(dir.path(), 40, 50, 1.0, 3);
  CompareOptions negative = options(dir), shrunk_mancova = options(dir), unknown_reference = options(dir);
  negative.permutations = -1;
  shrunk_mancova.shrinkage = true;
  shrunk_mancova.covariates = {"age"};
  unknown_reference.reference = "nobody";
  CompareOptions scale_without_model = options(dir);
  scale_without_model.mm_per_unit = 10.0;  // the library refuses it as the command did
  EXPECT_THROW(run_compare(scale_without_model), UsageError);
  EXPECT_THROW(run_compare(negative), UsageError);
  EXPECT_THROW(run_compare(shrunk_mancova), UsageError);
  EXPECT_THROW(run_compare(unknown_reference), UsageError);
  EXPECT_FALSE(fs::exists(dir / "out"));
  const auto r = run_ledvae(args(dir, "--reference nobody"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--reference 'nobody' is not a level of group"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// Every key of summary.json, the optional ones (effect maps, a null permutation p) included, reads back.
TEST(CompareStudy, SummaryRoundTripsThroughJson) {
  CompareSummary s;
  s.header = {StudyKind::Compare, "ledvae 1.0", "ledvae study compare --codes c.csv", Figures{{"minus_log10_q.png"}, ""}};
  s.codes = "c.csv";
  s.subjects = "s.csv";
  s.group = "group";
  s.reference = "control";
  s.levels = {{"case", 40}, {"control", 50}};
  s.covariates = {"age", "sex=M"};
  s.test = "hotelling";
  s.permutations = 0;
  s.seed = 7;
  s.adjustment = "holm";
  s.regions = {{"nose", 0.5, 0.75, std::nullopt}, {"jaw", 1e-5, 3e-5, 0.001}};
  s.significant_at_q_0_05 = {"jaw"};
  s.model = "/models/m";
  s.effect_maps["case"] = {{"effect_case.ply", "effect_case.csv"}, {{"nose", 0.25}, {"jaw", 1.5}}, 1.75, {"effect_case.png", "effect_case_regions.png"}};
  const nlohmann::json j = s;
  EXPECT_TRUE(j["regions"][0]["permutation_p"].is_null());
  EXPECT_EQ(j["significant_at_q_0.05"], nlohmann::json({"jaw"}));
  EXPECT_EQ(j["effect_maps"]["case"]["peak_in_region_displacement"]["jaw"], 1.5);
  const CompareSummary back = j.get<CompareSummary>();
  EXPECT_EQ(nlohmann::json(back), j);
  EXPECT_FALSE(back.regions[0].permutation_p.has_value());
  EXPECT_EQ(back.regions[1].permutation_p, std::optional<double>(0.001));
  EXPECT_EQ(back.effect_maps.at("case").figures.size(), 2u);
  EXPECT_EQ(back.header.figures.files, std::vector<std::string>{"minus_log10_q.png"});
}

// ears_3 = ears_1 + ears_2 for every subject: the ears block's covariance is singular.
void make_ears_collinear(const fs::path& d) {
  const CsvTable t = read_csv(d / "codes.csv");
  std::ofstream f(d / "codes.csv");
  for (size_t c = 0; c < t.header.size(); ++c) f << (c ? "," : "") << t.header[c];
  f << "\n";
  for (size_t r = 0; r < t.rows.size(); ++r) {
    for (size_t c = 0; c + 1 < t.header.size(); ++c) f << t.rows[r][c] << ',';
    f << t.number(r, 8) + t.number(r, 9) << "\n";
  }
}

struct BadCase {
  const char* name;
  std::function<void(const fs::path&)> damage;
  std::string group;
  std::string message;
};

TEST(CompareStudy, BadInputIsRefusedWithExit3AndNothingWritten) {
  const std::vector<BadCase> cases = {
      {"subject only in codes", [](const fs::path& d) { std::ofstream(d / "codes.csv", std::ios::app) << "ghost,g.ply,1,2,3,4,5,6,7,8,9\n"; }, "group",
       "1 subject(s) of"},
      {"subject only in subjects", [](const fs::path& d) { std::ofstream(d / "subjects.csv", std::ios::app) << "extra1,case,40,F\nextra2,case,41,M\n"; }, "group",
       "2 subject(s) of"},
      {"non-numeric cell", [](const fs::path& d) {
         std::string s = read_file_bytes(d / "codes.csv");
         const size_t line3 = s.find('\n', s.find('\n') + 1) + 1;
         const size_t cell = s.find(',', s.find(',', line3) + 1) + 1;
         s.replace(cell, s.find(',', cell) - cell, "oops");
         std::ofstream(d / "codes.csv") << s;
       }, "group", "line 3, column 'nose_1'"},
      {"unknown group column", [](const fs::path&) {}, "diagnosis", "diagnosis"},
      {"group too small", [](const fs::path& d) { write_cohort(d, 3, 50, 1.0, 9); }, "group", "needs at least 4 per group"},
      {"constant column", [](const fs::path& d) {
         std::string s = read_file_bytes(d / "codes.csv"), out;
         std::istringstream in(s);
         std::string line;
         bool header = true;
         while (std::getline(in, line)) {
           if (!header) {
             const size_t last = line.rfind(',');
             line = line.substr(0, last) + ",0.5";
           }
           header = false;
           out += line + "\n";
         }
         std::ofstream(d / "codes.csv") << out;
       }, "group", "ears_3': constant"},
      {"singular covariance", make_ears_collinear, "group", "shrinkage"},
  };
  for (const BadCase& c : cases) {
    ScratchDir dir;
    write_cohort(dir.path(), 40, 50, 1.0, 3);
    c.damage(dir.path());
    const auto r = run_ledvae(args(dir, "", c.group));
    EXPECT_EQ(r.exit_code, 3) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir / "out")) << c.name;
    for (const auto& entry : fs::directory_iterator(dir.path()))
      EXPECT_EQ(entry.path().filename().string().find("out"), std::string::npos) << c.name << " left " << entry.path();
  }
}

// A second process writing the same results folder is refused; a study killed with -9 mid-run leaves
// nothing that stops the same command, which then writes the complete folder and no stale files.
TEST(CompareStudy, ConcurrentWritersAreRefusedAndAKilledRunRecovers) {
  ScratchDir dir;
  write_cohort(dir.path(), 40, 50, 1.0, 3);
  {
    const DestinationLock other(dir / "out");
    const auto r = run_ledvae(args(dir));
    EXPECT_EQ(r.exit_code, 3) << r.output;
    EXPECT_NE(r.output.find("another ledvae process (pid"), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  const std::vector<std::string> slow = {"study", "compare", "--codes", (dir / "codes.csv").string(), "--subjects",
                                         (dir / "subjects.csv").string(), "--group", "group", "--permutations", "50000000",
                                         "--out", (dir / "out").string()};
  auto staged = [&] {
    for (const auto& e : fs::directory_iterator(dir.path()))
      if (e.path().filename().string().rfind(".out.partial-", 0) == 0) return true;
    return false;
  };
  ASSERT_TRUE(testing::kill_ledvae_when(slow, staged, 30));
  EXPECT_FALSE(fs::exists(dir / "out"));
  const auto r = run_ledvae(args(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "out" / "summary.json"));
  EXPECT_EQ(read_csv(dir / "out" / "results.csv").rows.size(), 3u);
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.find(".partial-") == std::string::npos && name.find(".lock") == std::string::npos) << name;
  }
}

TEST(CompareStudy, ShrinkageRunsWhereThePooledCovarianceIsSingular) {
  ScratchDir dir;
  write_cohort(dir.path(), 40, 50, 1.0, 3);
  make_ears_collinear(dir.path());
  CompareOptions o = options(dir);
  o.shrinkage = true;
  const CompareResult r = run_compare(o);
  ASSERT_EQ(r.regions.size(), 3u);
  EXPECT_GT(r.regions[2].shrinkage, 0.0);
  EXPECT_LT(r.regions[1].permutation_p, 0.01);
  EXPECT_EQ(r.regions[1].test, "hotelling-shrinkage");
  // The p (and so q) column is the permutation p: T^2 of a shrunk covariance has no F distribution.
  for (const CompareRegion& region : r.regions) EXPECT_EQ(region.p, region.permutation_p) << region.region;
  EXPECT_EQ(r.summary.p_values, "permutation");
  o.permutations = 0;
  o.force = true;
  EXPECT_THROW(run_compare(o), UsageError);
  const CsvTable res = read_csv(dir / "out" / "results.csv");
  EXPECT_GT(res.number(2, res.column("shrinkage")), 0.0);
  EXPECT_LT(res.number(1, res.column("permutation_p")), 0.01);
}

}  // namespace
}  // namespace ledvae
