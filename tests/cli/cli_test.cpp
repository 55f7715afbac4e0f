#include <gtest/gtest.h>

#include <fstream>

#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/io/npy.h"
#include <nlohmann/json.hpp>
#include "cli/registry.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::line_count;
using testing::run_ledvae;
using testing::ScratchDir;

bool has_leftovers(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".partial-") != std::string::npos) return true;
  return false;
}

TEST(Cli, HelpListsEveryCommandAndEveryCommandHasHelp) {
  const CommandResult help = run_ledvae("--help");
  EXPECT_EQ(help.exit_code, 0);
  const CommandResult study_help = run_ledvae("study --help");
  EXPECT_EQ(study_help.exit_code, 0);
  int kinds = 0;
  for (const CommandEntry& c : command_registry()) {
    const std::string name = c.group.empty() ? c.name : c.group + " " + c.name;
    EXPECT_NE((c.group.empty() ? help : study_help).output.find("  " + c.name), std::string::npos) << name;
    kinds += c.group == "study";
    const CommandResult sub = run_ledvae(name + " --help");
    EXPECT_EQ(sub.exit_code, 0) << name;
    EXPECT_NE(sub.output.find("usage: ledvae " + name), std::string::npos) << sub.output;
    if (c.run) {
      EXPECT_NE(sub.output.find("--help"), std::string::npos) << name;
    }
  }
  EXPECT_EQ(kinds, 13);  // eigenprojections, normality, signed-distance, locality, compare, associate, profile, normative, change,
                         // traversals, interpolate, swap, manipulate
  EXPECT_NE(run_ledvae("prepare --help").output.find("(=89/5/6)"), std::string::npos);  // defaults shown
}

TEST(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run_ledvae("").exit_code, 2);
  EXPECT_EQ(run_ledvae("frobnicate").exit_code, 2);
  EXPECT_EQ(run_ledvae("phantom").exit_code, 2);  // --out is required
  const CommandResult r = run_ledvae("phantom --out x --no-such-option");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("no-such-option"), std::string::npos) << r.output;
  EXPECT_EQ(run_ledvae("prepare --template t.ply --out m --split 50/50/50 --data d").exit_code, 2);
  EXPECT_EQ(run_ledvae("study").exit_code, 2);
  EXPECT_EQ(run_ledvae("study frobnicate").exit_code, 2);
  // The report: one of the analyst's (--results) and the patient's (--patient); the patient's options only with it.
  EXPECT_EQ(run_ledvae("report").exit_code, 2);
  EXPECT_EQ(run_ledvae("report --results a --patient b").exit_code, 2);
  const CommandResult pdf = run_ledvae("report --results a --pdf a.pdf");
  EXPECT_EQ(pdf.exit_code, 2);
  EXPECT_NE(pdf.output.find("--pdf is for the patient report"), std::string::npos) << pdf.output;
  // study change measures the noise: without a test-retest cohort it is a usage error.
  const CommandResult change = run_ledvae("study change --model m --before a.ply --after b.ply");
  EXPECT_EQ(change.exit_code, 2);
  EXPECT_NE(change.output.find("retest-first"), std::string::npos) << change.output;
  EXPECT_EQ(run_ledvae("study change --model m --before a.ply --after b.ply --retest-first a.csv --retest-second b.csv "
                       "--retest-first-regions r.csv").exit_code, 2);
  // Too few bootstrap draws for Holm's thresholds is a usage error before any model is read.
  const CommandResult few = run_ledvae("study change --model m --before a.ply --after b.ply --retest-first a.csv --retest-second b.csv --bootstrap 99");
  EXPECT_EQ(few.exit_code, 2);
  EXPECT_NE(few.output.find("at least 400"), std::string::npos) << few.output;
}

// Malformed values of list, range and pair options are usage errors (2) naming the option, never an
// internal error (1) from a number conversion.
TEST(Cli, MalformedOptionValuesExitWithTwo) {
  for (const std::string args : {"bench --associate 10 --sampling 4,x", "bench --template t.ply --sampling 4,,4",
                                  "train --model m --channels 32,x", "train --model m --lr-decay 2:x", "train --model m --lr-decay x:0.5",
                                  "generate --model m --out o --traverse nose:x", "generate --model m --out o --traverse nose:1 --range 3:-3",
                                  "generate --model m --out o --traverse nose:1 --range 1", "encode --model m --out c.csv --align sideways x.ply",
                                  "info --device tpu", "train --model m --threads -1"}) {
    const CommandResult r = run_ledvae(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << args << "\n" << r.output;
    const std::string option = args.substr(args.rfind("--"), args.find(' ', args.rfind("--")) - args.rfind("--"));
    EXPECT_NE(r.output.find(option), std::string::npos) << args << ": the message should name " << option << "\n" << r.output;
  }
}

// A small phantom template with a synthetic population, shared by the bad-input tests.
class PrepareCli : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(run_ledvae("phantom --vertices 1300 --out " + (dir / "ph").string()).exit_code, 0);
    const CommandResult s = run_ledvae("synth --template " + tmpl() + " --palette " + palette() +
                                       " --subjects 12 --seed 3 --factors-per-region 2 --out " + (dir / "pop").string());
    ASSERT_EQ(s.exit_code, 0) << s.output;
  }
  std::string tmpl() const { return (dir / "ph" / "phantom.ply").string(); }
  std::string palette() const { return (dir / "ph" / "palette.csv").string(); }
  fs::path mesh(int i) const {
    char name[64];
    std::snprintf(name, sizeof name, "pop/meshes/subject_%05d.ply", i);
    return dir / name;
  }
  CommandResult prepare(const std::string& extra, const std::string& out = "model") const {
    return run_ledvae("prepare --template " + tmpl() + " --palette " + palette() + " --kappa 3 --eigen-k 3 --split 100/0/0 --out " +
                      (dir / out).string() + " " + extra);
  }
  // Exit 3, a one-line message naming `what`, and no output folder (nor a partial one).
  void expect_bad_input(const CommandResult& r, const std::string& what) const {
    EXPECT_EQ(r.exit_code, 3) << r.output;
    EXPECT_EQ(line_count(r.output), 1) << r.output;
    EXPECT_NE(r.output.find(what), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "model"));
    EXPECT_FALSE(has_leftovers(dir.path()));
  }
  ScratchDir dir;
};

// --shift region:k:delta: a malformed k or delta, or a huge region index, is a usage error naming the
// option (was: trailing characters accepted, or exit 1 from an out-of-range conversion).
TEST_F(PrepareCli, MalformedShiftsExitWithTwo) {
  for (const std::string shift : {"nose:1x:2", "nose:1:2y", "99999999999:1:1", "nose:0:1", "nose:1:nan"}) {
    const CommandResult r = run_ledvae("synth --template " + tmpl() + " --palette " + palette() + " --subjects 2 --shift " + shift +
                                       " --out " + (dir / "shifted").string());
    EXPECT_EQ(r.exit_code, 2) << shift << "\n" << r.output;
    EXPECT_NE(r.output.find("--shift '" + shift + "'"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "shifted"));
  }
}

TEST_F(PrepareCli, TruncatedPly) {
  std::string bytes = read_file_bytes(mesh(4));
  bytes.resize(bytes.size() / 2);
  testing::write_text(mesh(4), bytes);
  expect_bad_input(prepare("--data " + (dir / "pop" / "meshes").string()), "subject_00004.ply: file is truncated");
}

TEST_F(PrepareCli, NanCoordinates) {
  Mesh m = read_mesh(mesh(2));
  m.V(7, 1) = std::nan("");
  write_ply(mesh(2), m);
  expect_bad_input(prepare("--subjects " + (dir / "pop" / "subjects.csv").string()),
                   "subject_00002.ply: vertex 7 has a non-finite coordinate");
}

TEST_F(PrepareCli, AnotherVertexCount) {
  Mesh m = read_mesh(mesh(9));
  m.V.conservativeResize(m.V.rows() - 1, 3);
  m.F.resize(0, 3);
  write_ply(mesh(9), m);
  expect_bad_input(prepare("--data " + (dir / "pop" / "meshes").string()),
                   "subject_00009.ply: has 1351 vertices, the template has 1352");
}

TEST_F(PrepareCli, TemplateWithoutColoursOrLabels) {
  Mesh t = read_mesh(tmpl());
  t.C.resize(0, 4);
  write_ply(dir / "plain.ply", t);
  expect_bad_input(run_ledvae("prepare --template " + (dir / "plain.ply").string() + " --out " +
                              (dir / "model").string() + " --data " + (dir / "pop" / "meshes").string()),
                   "plain.ply: the template has no vertex colours and no label file was given");
}

TEST_F(PrepareCli, PaletteColourTheTemplateLacks) {
  testing::write_text(dir / "palette.csv", read_file_bytes(palette()) + "ghost,1,2,3\n");
  expect_bad_input(run_ledvae("prepare --template " + tmpl() + " --palette " + (dir / "palette.csv").string() +
                              " --out " + (dir / "model").string() + " --data " + (dir / "pop" / "meshes").string()),
                   "palette.csv: palette entry 'ghost' has colour 1,2,3, which no vertex of the template has");
}

TEST_F(PrepareCli, EmptyDataFolder) {
  fs::create_directories(dir / "empty");
  expect_bad_input(prepare("--data " + (dir / "empty").string()), "empty: data folder contains no mesh files");
}

TEST_F(PrepareCli, NonTriangleFace) {
  std::string text = "ply\nformat ascii 1.0\nelement vertex 1352\nproperty float x\nproperty float y\nproperty float z\n"
                     "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (int v = 0; v < 1352; ++v) text += "0 0 0\n";
  text += "4 0 1 2 3\n";
  testing::write_text(mesh(0), text);
  expect_bad_input(prepare("--data " + (dir / "pop" / "meshes").string()),
                   "subject_00000.ply: face 0 has 4 vertices; only triangle meshes are supported");
}

TEST_F(PrepareCli, SameInputsGiveIdenticalFilesAndOtherParametersAreRefused) {
  const std::string data = "--data " + (dir / "pop" / "meshes").string();
  const CommandResult first = prepare(data);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  fs::copy(dir / "model", dir / "first", fs::copy_options::recursive);
  ASSERT_EQ(prepare(data).exit_code, 0);  // same template and parameters: replaced in place
  int compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "first")) {
    if (!e.is_regular_file()) continue;
    const fs::path other = dir / "model" / fs::relative(e.path(), dir / "first");
    EXPECT_EQ(read_file_bytes(e.path()), read_file_bytes(other)) << other;
    ++compared;
  }
  EXPECT_EQ(compared, 7 + 11 * 7 + 4 * 5);  // 11 regions at this resolution (7 arrays each with xyz), 4 hierarchy levels
  const CommandResult other = run_ledvae("prepare --template " + tmpl() + " --palette " + palette() +
                                         " --kappa 2 --eigen-k 10 --split 100/0/0 --out " + (dir / "model").string() + " " + data);
  EXPECT_EQ(other.exit_code, 3);
  EXPECT_NE(other.output.find("prepared with other parameters"), std::string::npos) << other.output;
  EXPECT_EQ(read_file_bytes(dir / "model" / "model.json"), read_file_bytes(dir / "first" / "model.json"));
  EXPECT_EQ(run_ledvae("prepare --template " + tmpl() + " --palette " + palette() + " --kappa 2 --eigen-k 10 --split 100/0/0 --out " +
                       (dir / "model").string() + " --force " + data).exit_code, 0);
  EXPECT_NE(read_file_bytes(dir / "first" / "split.csv").find("subject_00011,subject_00011.ply,train"), std::string::npos);
}

TEST(SynthCli, SameSeedSameBytesAndShiftsRecordGroups) {
  ScratchDir dir;
  ASSERT_EQ(run_ledvae("phantom --vertices 1300 --out " + (dir / "ph").string()).exit_code, 0);
  const std::string base = "synth --template " + (dir / "ph" / "phantom.ply").string() + " --palette " +
                           (dir / "ph" / "palette.csv").string() + " --subjects 6 --seed 4 --factors-per-region 3 --shift nose:2:1.0 --out ";
  ASSERT_EQ(run_ledvae(base + (dir / "a").string()).exit_code, 0);
  ASSERT_EQ(run_ledvae(base + (dir / "b").string()).exit_code, 0);
  for (const char* f : {"factors.csv", "subjects.csv", "meshes/subject_00003.ply"})
    EXPECT_EQ(read_file_bytes(dir / "a" / f), read_file_bytes(dir / "b" / f)) << f;
  const std::string subjects = read_file_bytes(dir / "a" / "subjects.csv");
  EXPECT_EQ(subjects.find("subject,file,group,age\n"), 0u);
  int cases = 0;
  for (size_t p = subjects.find(",case"); p != std::string::npos; p = subjects.find(",case", p + 1)) ++cases;
  EXPECT_EQ(cases, 3);
  EXPECT_EQ(run_ledvae(base + (dir / "a").string()).exit_code, 3);  // not empty, no --force
  EXPECT_EQ(run_ledvae("synth --template " + (dir / "ph" / "phantom.ply").string() + " --shift nowhere:1:1 --out " +
                       (dir / "c").string()).exit_code, 2);
}

TEST(DemoCli, RunsOnThePhantomWithNoInput) {
  ScratchDir dir;
  const CommandResult r = run_ledvae("demo --subjects 60 --cohort 40 --epochs 1 --permutations 99 --out " + (dir / "demo").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("nose"), std::string::npos);
  EXPECT_NE(r.output.find("demo finished"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "demo" / "model" / "model.json"));
  EXPECT_TRUE(fs::exists(dir / "demo" / "results" / "compare" / "results.csv"));
  EXPECT_TRUE(fs::exists(dir / "demo" / "results" / "profile" / "summary.json"));
  EXPECT_TRUE(fs::exists(dir / "demo" / "results" / "eigenprojections" / "values.csv"));
  EXPECT_TRUE(fs::exists(dir / "demo" / "results" / "traversals" / "matrix.csv"));
  EXPECT_FALSE(fs::exists(dir / "demo" / "results" / "traversals" / "factor_moves.csv"));  // 49 training meshes cannot fit 61 factors
  EXPECT_TRUE(fs::exists(dir / "demo" / "results" / "locality" / "matrix_eigenprojection.csv"));
  EXPECT_TRUE(fs::exists(dir / "demo" / "results" / "locality" / "matrix_mu.csv"));
  EXPECT_NE(r.output.find("off-diagonal share of the code change: eigenprojection 0.0 %"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "demo" / "report.html"));
  const std::string report = read_file_bytes(dir / "demo" / "report.html");
  EXPECT_NE(report.find("matrix_eigenprojection.csv"), std::string::npos);
  EXPECT_NE(report.find("off-diagonal share of the code change when one region moves"), std::string::npos);
  EXPECT_EQ(run_ledvae("demo --subjects 60 --cohort 40 --epochs 1 --permutations 99 --out " + (dir / "demo").string()).exit_code, 0);  // re-runnable
  fs::create_directories(dir / "mine");
  testing::write_text(dir / "mine" / "notes.txt", "keep me");
  EXPECT_EQ(run_ledvae("demo --out " + (dir / "mine").string()).exit_code, 3);
  EXPECT_EQ(read_file_bytes(dir / "mine" / "notes.txt"), "keep me");
}

}  // namespace
}  // namespace ledvae

namespace ledvae {
namespace {

TEST(SampleCli, WritesSamplesWithTheMeanFaces) {
  ScratchDir dir;
  ASSERT_EQ(run_ledvae("phantom --vertices 400 --out " + (dir / "ph").string()).exit_code, 0);
  fs::create_directories(dir / "pca");
  const Mesh mean = read_mesh(dir / "ph" / "phantom.ply");
  write_ply(dir / "pca" / "mean.ply", mean);
  Eigen::MatrixXd components = Eigen::MatrixXd::Zero(1, 3 * mean.vertex_count());
  for (int v = 0; v < mean.vertex_count(); ++v) components(0, 3 * v + 1) = 1.0 / std::sqrt(mean.vertex_count());
  write_npy_matrix<double>(dir / "pca" / "components.npy", components);
  write_npy_matrix<double>(dir / "pca" / "variances.npy", Eigen::VectorXd::Constant(1, 0.04), true);
  const CommandResult r = run_ledvae("sample --pca-model " + (dir / "pca").string() + " --out " +
                                     (dir / "s").string() + " --subjects 3 --seed 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Mesh s = read_mesh(dir / "s" / "sample_00002.ply");
  EXPECT_EQ(s.F, mean.F);
  const Vertices d = s.V - mean.V;
  EXPECT_LT(d.col(0).cwiseAbs().maxCoeff(), 1e-6);   // only y moves, uniformly
  EXPECT_NEAR(d(0, 1), d(mean.vertex_count() - 1, 1), 1e-6);
  EXPECT_EQ(run_ledvae("sample --pca-model " + (dir / "nope").string() + " --out " + (dir / "t").string()).exit_code, 3);
}

TEST(SharedTemplatesCli, FlameWithContoursAllowsKOf45) {
  LEDVAE_REQUIRE_SHARED_TEMPLATE(flame, "head_flame5023.ply");
  ScratchDir dir;
  const std::string palette = (flame.parent_path() / "head_flame5023.regions.csv").string();
  ASSERT_EQ(run_ledvae("synth --template " + flame.string() + " --palette " + palette +
                       " --include-contours --subjects 24 --seed 1 --out " + (dir / "pop").string()).exit_code, 0);
  const CommandResult r = run_ledvae("prepare --template " + flame.string() + " --palette " + palette +
                                     " --include-contours --eigen-k 45 --split 80/10/10 --subjects " +
                                     (dir / "pop" / "subjects.csv").string() + " --out " + (dir / "m").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("clamped"), std::string::npos) << r.output;
  const auto manifest = nlohmann::json::parse(read_file_bytes(dir / "m" / "model.json"));
  ASSERT_EQ(manifest["regions"].size(), 12u);
  for (const auto& region : manifest["regions"]) EXPECT_EQ(region["eigen_k"], 45);
  EXPECT_EQ(manifest["regions"][9]["vertices"], 46);
  EXPECT_EQ(manifest["latent_size"], 60);
  // Feature-only regions of 10, 15 and 27 vertices cannot have K = 45: clamped, with a warning.
  const CommandResult f = run_ledvae("prepare --template " + flame.string() + " --eigen-k 45 --split 80/10/10 --subjects " +
                                     (dir / "pop" / "subjects.csv").string() + " --out " + (dir / "f").string());
  EXPECT_EQ(f.exit_code, 0) << f.output;
  EXPECT_NE(f.output.find("has 10 vertices: K clamped from 45 to 9"), std::string::npos) << f.output;
}

}  // namespace
}  // namespace ledvae
