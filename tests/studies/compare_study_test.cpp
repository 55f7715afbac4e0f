// `ledvae study compare` on hand-made code tables: a known difference is found, bad input is refused
// with exit 3 and no results folder, the files are reproducible.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <nlohmann/json.hpp>

#include "analysis/csv.h"
#include "analysis/files.h"
#include "analysis/random.h"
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

TEST(CompareStudy, FindsTheShiftedRegionAndIsReproducible) {
  ScratchDir dir;
  write_cohort(dir.path(), 40, 50, 1.0, 3);
  const auto r = run_ledvae(args(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable t = read_csv(dir / "out" / "results.csv");
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[1][0], "jaw");
  EXPECT_LT(t.number(1, t.column("q")), 0.01);
  EXPECT_LT(t.number(1, t.column("permutation_p")), 0.01);
  EXPECT_GT(t.number(0, t.column("q")), 0.05);
  EXPECT_GT(t.number(2, t.column("q")), 0.05);
  EXPECT_EQ(t.rows[1][t.column("test")], "hotelling");
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["reference"], "case");  // sorted levels: case < control
  const CsvTable latents = read_csv(dir / "out" / "latents.csv");
  EXPECT_EQ(latents.rows.size(), 9u);
  const std::string first = read_file_bytes(dir / "out" / "results.csv");
  ASSERT_EQ(run_ledvae(args(dir, "--force --threads 1")).exit_code, 0);
  EXPECT_EQ(read_file_bytes(dir / "out" / "results.csv"), first);  // same seed, any thread count
  // without a display: the same numbers, no figure, and summary.json and the output say why
  const auto headless = run_ledvae(args(dir, "--force"), "env -u DISPLAY");
  ASSERT_EQ(headless.exit_code, 0) << headless.output;
  EXPECT_EQ(read_file_bytes(dir / "out" / "results.csv"), first);
  EXPECT_FALSE(fs::exists(dir / "out" / "minus_log10_q.png"));
  EXPECT_EQ(nlohmann::json::parse(read_file_bytes(dir / "out" / "summary.json"))["figures"], "skipped: no X display");
  EXPECT_NE(headless.output.find("figures skipped: no X display"), std::string::npos) << headless.output;
}

TEST(CompareStudy, ManovaAndMancovaRoutes) {
  ScratchDir dir;
  write_cohort(dir.path(), 40, 50, 1.0, 5);
  const auto r = run_ledvae(args(dir, "--covariates age,sex --reference control"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable t = read_csv(dir / "out" / "results.csv");
  EXPECT_EQ(t.rows[1][t.column("test")], "mancova-pillai");
  EXPECT_LT(t.number(1, t.column("q")), 0.01);
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["covariates"], nlohmann::json({"age", "sex=M"}));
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

TEST(CompareStudy, ShrinkageRunsWhereThePooledCovarianceIsSingular) {
  ScratchDir dir;
  write_cohort(dir.path(), 40, 50, 1.0, 3);
  make_ears_collinear(dir.path());
  const auto r = run_ledvae(args(dir, "--shrinkage"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable res = read_csv(dir / "out" / "results.csv");
  EXPECT_GT(res.number(2, res.column("shrinkage")), 0.0);
  EXPECT_LT(res.number(1, res.column("permutation_p")), 0.01);
}

}  // namespace
}  // namespace ledvae
