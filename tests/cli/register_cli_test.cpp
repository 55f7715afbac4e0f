#include <gtest/gtest.h>

#include <csignal>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "analysis/core/files.h"
#include "analysis/io/csv.h"
#include "analysis/geometry/alignment.h"
#include "analysis/io/landmarks.h"
#include "analysis/io/mesh_io.h"
#include "analysis/io/npy.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::run_ledvae;

// A prepared phantom model (no training: --fit nicp) and raw scans made from one of its subjects.
class RegisterCli : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(run_ledvae("phantom --vertices 1300 --out " + (dir / "ph").string()).exit_code, 0);
    const std::string tmpl = (dir / "ph" / "phantom.ply").string(), palette = (dir / "ph" / "palette.csv").string();
    ASSERT_EQ(run_ledvae("synth --template " + tmpl + " --palette " + palette + " --subjects 12 --seed 3 --factors-per-region 2 --out " +
                         (dir / "pop").string()).exit_code, 0);
    const CommandResult p = run_ledvae("prepare --template " + tmpl + " --palette " + palette + " --kappa 3 --eigen-k 3 --split 100/0/0 " +
                                       "--mm-per-unit 100 --data " + (dir / "pop" / "meshes").string() + " --out " + (dir / "model").string());
    ASSERT_EQ(p.exit_code, 0) << p.output;
    fs::create_directories(dir / "scans");
  }
  CommandResult simulate(const std::string& out, const std::string& extra) const {
    return run_ledvae("simulate-scan --mesh " + (dir / "pop" / "meshes" / "subject_00000.ply").string() + " --out " +
                      (dir / "scans" / out).string() + " --vertices 2500 --rotate 20,-10,5 --translate 0.3,0,0.1 " + extra);
  }
  // scans/s<i>.ply for subjects 0..count-1, 2,000 vertices each, seeded first_seed + i; and a broken scan (one vertex,
  // no faces) named `broken` when given.
  void simulate_subjects(int count, int first_seed, const std::string& broken = "") const {
    for (int i = 0; i < count; ++i)
      ASSERT_EQ(run_ledvae("simulate-scan --mesh " + (dir / "pop" / "meshes" / ("subject_0000" + std::to_string(i) + ".ply")).string() +
                           " --out " + (dir / "scans" / ("s" + std::to_string(i) + ".ply")).string() + " --vertices 2000 --seed " +
                           std::to_string(first_seed + i)).exit_code, 0);
    if (!broken.empty()) testing::write_text(dir / "scans" / broken, "ply\nformat ascii 1.0\nelement vertex 1\nend_header\n0 0 0\n");
  }
  CommandResult register_scans(const std::string& extra) const {
    return run_ledvae("register --model " + (dir / "model").string() + " --scans " + (dir / "scans").string() + " --out " +
                      (dir / "reg").string() + " --fit nicp --threads 2 " + extra);
  }
  testing::ScratchDir dir;
};

TEST_F(RegisterCli, ARawStlScanBecomesATemplateMeshAndTheSameScanGivesTheSameBytes) {
  ASSERT_EQ(simulate("good.stl", "--crop 0.05").exit_code, 0);
  const CommandResult r = register_scans("");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Mesh registered = read_mesh(dir / "reg" / "good.ply");
  EXPECT_EQ(registered.V.rows(), read_mesh(dir / "model" / "template.ply").V.rows());
  const CsvTable table = read_csv(dir / "reg" / "registration.csv");
  ASSERT_EQ(table.rows.size(), 1u);
  EXPECT_EQ(table.rows[0][table.column("subject")], "good");
  EXPECT_LT(std::stod(table.rows[0][table.column("distance_median_mm")]), 1.0);
  EXPECT_TRUE(fs::exists(dir / "reg" / "good_fit.ply"));
  const CsvTable subjects = read_csv(dir / "reg" / "subjects.csv");  // the registered meshes only, not the _fit copies
  ASSERT_EQ(subjects.rows.size(), 1u);
  EXPECT_EQ(subjects.rows[0][subjects.column("file")], "good.ply");
  const std::string first = read_file_bytes(dir / "reg" / "good.ply");
  ASSERT_EQ(register_scans("--force").exit_code, 0);
  EXPECT_EQ(read_file_bytes(dir / "reg" / "good.ply"), first);
}

// Scans registered at once, one per thread, give the files one thread gives, in the same order, and a
// bad scan among them is still rejected alone.
TEST_F(RegisterCli, ScansRegisteredInParallelGiveTheBytesOfOneThread) {
  ASSERT_NO_FATAL_FAILURE(simulate_subjects(3, 1, "zz_broken.ply"));
  std::map<int, CommandResult> runs;
  for (const int threads : {1, 3})
    runs[threads] = run_ledvae("register --model " + (dir / "model").string() + " --scans " + (dir / "scans").string() + " --out " +
                               (dir / ("reg" + std::to_string(threads))).string() + " --fit nicp --skip-bad --threads " + std::to_string(threads));
  for (const auto& [threads, run] : runs) ASSERT_EQ(run.exit_code, 0) << threads << " threads\n" << run.output;
  for (const std::string file : {"s0.ply", "s1.ply", "s2.ply", "s0_fit.ply", "s2_fit.ply", "regions.csv", "subjects.csv", "rejected.csv"})
    EXPECT_EQ(read_file_bytes(dir / "reg1" / file), read_file_bytes(dir / "reg3" / file)) << file;
  const CsvTable one = read_csv(dir / "reg1" / "registration.csv"), three = read_csv(dir / "reg3" / "registration.csv");
  ASSERT_EQ(one.rows.size(), 3u);
  ASSERT_EQ(three.rows.size(), 3u);
  for (size_t r = 0; r < 3; ++r)
    for (const std::string column : {"subject", "distance_median_mm", "support_share", "rigid_residual_mm"})
      EXPECT_EQ(one.rows[r][one.column(column)], three.rows[r][three.column(column)]) << column;
  EXPECT_EQ(read_csv(dir / "reg3" / "rejected.csv").rows.size(), 1u);
}

// Under mpirun the ranks share the scans: the files of one process, byte for byte, and a bad scan on either
// rank is rejected alone (--skip-bad) without stopping the others.
TEST_F(RegisterCli, ScansSharedAmongMpiRanksGiveTheBytesOfOneProcess) {
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "needs mpirun (openmpi-bin)";
  // scans sorted by name, two a rank a round at --threads 2: s0 s1 (rank 0), s2 s2_broken (rank 1), s3 s4 (rank 0)
  ASSERT_NO_FATAL_FAILURE(simulate_subjects(5, 1, "s2_broken.ply"));
  const std::string args = "register --model " + (dir / "model").string() + " --scans " + (dir / "scans").string() + " --fit nicp --skip-bad --threads 2 --out ";
  const CommandResult one = run_ledvae(args + (dir / "one").string());
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const CommandResult two = run_ledvae(args + (dir / "two").string(), "mpirun --allow-run-as-root --oversubscribe -n 2");
  ASSERT_EQ(two.exit_code, 0) << two.output;
  size_t reports = 0;
  for (size_t at = two.output.find("registered 5 scans"); at != std::string::npos; at = two.output.find("registered 5 scans", at + 1)) ++reports;
  EXPECT_EQ(reports, 1u) << two.output;  // rank 0 reports, once
  for (const std::string file : {"s0.ply", "s2.ply", "s3.ply", "s4.ply", "s1_fit.ply", "s3_fit.ply", "regions.csv", "subjects.csv", "rejected.csv"})
    EXPECT_TRUE(read_file_bytes(dir / "one" / file) == read_file_bytes(dir / "two" / file)) << file;
  const CsvTable a = read_csv(dir / "one" / "registration.csv"), b = read_csv(dir / "two" / "registration.csv");
  ASSERT_EQ(a.rows.size(), 5u);
  ASSERT_EQ(b.rows.size(), 5u);
  for (size_t r = 0; r < 5; ++r)
    for (const std::string column : {"subject", "scan_vertices", "scale", "distance_median_mm", "distance_p95_mm", "support_share", "rigid_residual_mm", "warnings"})
      EXPECT_EQ(a.rows[r][a.column(column)], b.rows[r][b.column(column)]) << column;  // all but the seconds each scan took
  EXPECT_EQ(read_csv(dir / "two" / "rejected.csv").rows.size(), 1u);
}

// encode --register under mpirun: the ranks register the scans (scan i by rank i mod 2), rank 0 encodes
// them: the codes and rejections of one process, byte for byte.
TEST_F(RegisterCli, EncodeRegisterUnderMpiGivesTheCodesOfOneProcess) {
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "needs mpirun (openmpi-bin)";
  ASSERT_NO_FATAL_FAILURE(simulate_subjects(3, 7, "s0_broken.ply"));  // sorted: s0 (rank 0), s0_broken (rank 1), s1, s2
  for (const char* run : {"one", "two"}) fs::create_directories(dir / run);
  const std::string args = "encode --model " + (dir / "model").string() + " --register --skip-bad --scans " + (dir / "scans").string() + " --out ";
  const CommandResult one = run_ledvae(args + (dir / "one" / "codes.csv").string());
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const CommandResult two = run_ledvae(args + (dir / "two" / "codes.csv").string(), "mpirun --allow-run-as-root --oversubscribe -n 2");
  ASSERT_EQ(two.exit_code, 0) << two.output;
  for (const std::string file : {"codes.csv", "rejected.csv"})
    EXPECT_TRUE(read_file_bytes(dir / "one" / file) == read_file_bytes(dir / "two" / file)) << file;
  EXPECT_EQ(read_csv(dir / "two" / "rejected.csv").rows.size(), 1u);
  EXPECT_EQ(read_csv(dir / "two" / "codes.csv").rows.size(), 3u);
}

TEST_F(RegisterCli, AScanInTheWrongUnitsOrWithoutFacesIsRefusedAndSkippedWithSkipBad) {
  ASSERT_EQ(simulate("good.ply", "").exit_code, 0);
  ASSERT_EQ(simulate("metres_as_mm.ply", "--scale 1000").exit_code, 0);
  Mesh cloud = read_mesh(dir / "scans" / "good.ply");
  cloud.F.resize(0, 3);
  write_ply(dir / "scans" / "cloud.ply", cloud);
  const CommandResult refused = register_scans("");
  EXPECT_EQ(refused.exit_code, 3) << refused.output;
  EXPECT_NE(refused.output.find("cloud.ply: no faces"), std::string::npos) << refused.output;
  EXPECT_FALSE(fs::exists(dir / "reg"));
  const CommandResult skipped = register_scans("--skip-bad");
  ASSERT_EQ(skipped.exit_code, 0) << skipped.output;
  const CsvTable rejected = read_csv(dir / "reg" / "rejected.csv");
  ASSERT_EQ(rejected.rows.size(), 2u);
  std::string reasons;
  for (const auto& row : rejected.rows) reasons += row[rejected.column("reason")] + "\n";
  EXPECT_NE(reasons.find("wrong units"), std::string::npos) << reasons;
  EXPECT_NE(reasons.find("no faces"), std::string::npos) << reasons;
  EXPECT_EQ(read_csv(dir / "reg" / "registration.csv").rows.size(), 1u);
}

TEST_F(RegisterCli, EncodeRegisterGoesFromARawScanToTheCodesOfItsRegisteredMesh) {
  ASSERT_EQ(simulate("raw.stl", "--crop 0.05").exit_code, 0);
  ASSERT_EQ(register_scans("").exit_code, 0);
  const std::string model = (dir / "model").string();
  const CommandResult chained = run_ledvae("encode --model " + model + " --register --threads 2 --out " + (dir / "chained.csv").string() +
                                           " " + (dir / "scans" / "raw.stl").string());
  ASSERT_EQ(chained.exit_code, 0) << chained.output;
  ASSERT_EQ(run_ledvae("encode --model " + model + " --out " + (dir / "two_steps.csv").string() + " " +
                       (dir / "reg" / "raw.ply").string()).exit_code, 0);
  const CsvTable a = read_csv(dir / "chained.csv"), b = read_csv(dir / "two_steps.csv");
  ASSERT_EQ(a.rows.size(), 1u);
  int compared = 0;
  for (size_t c = 0; c < a.header.size(); ++c) {
    const int k = b.find_column(a.header[c]);
    if (a.header[c].rfind("nose_", 0) != 0 || k < 0) continue;
    // The same registration; the two-step path reads it back from float32 PLY coordinates.
    EXPECT_NEAR(a.number(0, static_cast<int>(c)), b.number(0, k), 1e-3) << a.header[c];
    ++compared;
  }
  EXPECT_GT(compared, 0);
  // Without --register a raw scan is refused: its vertices are not the template's.
  EXPECT_EQ(run_ledvae("encode --model " + model + " --out " + (dir / "x.csv").string() + " " + (dir / "scans" / "raw.stl").string()).exit_code, 3);
}

// A raw scan in mm encoded straight into a model of 100 mm per unit: refused as wrong units without
// --scan-mm-per-unit; with it, the codes of the mesh that `register --scan-mm-per-unit 1` makes of it.
TEST_F(RegisterCli, EncodeRegisterTakesTheScansUnitAsRegisterDoes) {
  ASSERT_EQ(simulate("mm.ply", "").exit_code, 0);
  Mesh in_mm = read_mesh(dir / "scans" / "mm.ply");
  in_mm.V *= 100;
  fs::remove(dir / "scans" / "mm.ply");
  write_ply(dir / "scans" / "mm.ply", in_mm);
  const std::string encode = "encode --model " + (dir / "model").string() + " --threads 2 --out ";
  const std::string scan = (dir / "scans" / "mm.ply").string();
  const CommandResult refused = run_ledvae(encode + (dir / "refused.csv").string() + " --register " + scan);
  EXPECT_EQ(refused.exit_code, 3) << refused.output;
  EXPECT_NE(refused.output.find("--scan-mm-per-unit"), std::string::npos) << refused.output;
  const CommandResult chained = run_ledvae(encode + (dir / "chained.csv").string() + " --register --scan-mm-per-unit 1 " + scan);
  ASSERT_EQ(chained.exit_code, 0) << chained.output;
  const CommandResult registered = register_scans("--scan-mm-per-unit 1");
  ASSERT_EQ(registered.exit_code, 0) << registered.output;
  ASSERT_EQ(run_ledvae(encode + (dir / "two_steps.csv").string() + " " + (dir / "reg" / "mm.ply").string()).exit_code, 0);
  const CsvTable a = read_csv(dir / "chained.csv"), b = read_csv(dir / "two_steps.csv");
  ASSERT_EQ(a.rows.size(), 1u);
  int compared = 0;
  for (size_t c = 0; c < a.header.size(); ++c) {
    const std::string& name = a.header[c];
    const int k = b.find_column(name);
    const size_t underscore = name.rfind('_');
    if (k < 0 || underscore == std::string::npos || name.find_first_not_of("0123456789", underscore + 1) != std::string::npos) continue;
    // A region's code k (<region>_<k>): the same registration, read back from float32 PLY coordinates in two steps.
    EXPECT_NEAR(a.number(0, static_cast<int>(c)), b.number(0, k), 1e-3) << name;
    ++compared;
  }
  EXPECT_GT(compared, 10);
  EXPECT_EQ(run_ledvae(encode + (dir / "x.csv").string() + " --scan-mm-per-unit 1 " + (dir / "reg" / "mm.ply").string()).exit_code, 2);
}

// Six landmarks at the phantom template's extremes along each axis, as CSV name,vertex.
fs::path write_extreme_landmarks(const fs::path& template_file, const fs::path& out) {
  const Mesh t = read_mesh(template_file);
  std::string text = "name,vertex\n";
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Index low = 0, high = 0;
    t.V.col(axis).minCoeff(&low);
    t.V.col(axis).maxCoeff(&high);
    text += "low" + std::to_string(axis) + "," + std::to_string(low) + "\nhigh" + std::to_string(axis) + "," + std::to_string(high) + "\n";
  }
  write_file_atomically(out, [&](std::ostream& f) { f << text; });
  return out;
}

TEST_F(RegisterCli, LandmarksFromPrepareOrTheCommandLinePoseAnUpsideDownScan) {
  const fs::path landmarks = write_extreme_landmarks(dir / "ph" / "phantom.ply", dir / "template_landmarks.csv");
  const std::string mesh = (dir / "pop" / "meshes" / "subject_00000.ply").string();
  ASSERT_EQ(run_ledvae("simulate-scan --mesh " + mesh + " --out " + (dir / "scans" / "upside.ply").string() +
                       " --vertices 2500 --rotate 180,0,30 --translate 2,0,1 --template-landmarks " + landmarks.string() +
                       " --landmarks-out " + (dir / "upside_landmarks.csv").string() + " --landmark-noise 0.005").exit_code, 0);
  fs::create_directories(dir / "truth");
  fs::copy_file(mesh, dir / "truth" / "upside.ply");
  const std::string truth = " --truth " + (dir / "truth").string();
  const CommandResult with = register_scans("--landmarks " + (dir / "upside_landmarks.csv").string() + " --template-landmarks " +
                                            landmarks.string() + truth);
  ASSERT_EQ(with.exit_code, 0) << with.output;
  const CsvTable table = read_csv(dir / "reg" / "registration.csv");
  const double with_error = table.number(0, table.column("correspondence_error_mm"));
  EXPECT_LT(with_error, 3.0);  // the phantom is 200 mm across; 1 % of it
  EXPECT_LT(table.number(0, table.column("landmark_distance_mm")), 8.0);  // a wrong pose: about 100
  EXPECT_EQ(table.rows[0][table.column("warnings")], "");

  // The same landmarks kept in the model by prepare: the same result without --template-landmarks.
  const std::string tmpl = (dir / "ph" / "phantom.ply").string(), palette = (dir / "ph" / "palette.csv").string();
  const CommandResult p = run_ledvae("prepare --template " + tmpl + " --palette " + palette + " --kappa 3 --eigen-k 3 --split 100/0/0 " +
                                     "--mm-per-unit 100 --data " + (dir / "pop" / "meshes").string() + " --out " + (dir / "model").string() +
                                     " --force --template-landmarks " + landmarks.string());
  ASSERT_EQ(p.exit_code, 0) << p.output;
  ASSERT_EQ(register_scans("--force --landmarks " + (dir / "upside_landmarks.csv").string() + truth).exit_code, 0);
  EXPECT_EQ(read_csv(dir / "reg" / "registration.csv").number(0, table.column("correspondence_error_mm")), with_error);

  // Refused: landmarks without a subject column for two scans (2), too few shared names (3), and a
  // template landmark that is not a vertex (3).
  ASSERT_EQ(simulate("second.ply", "").exit_code, 0);
  EXPECT_EQ(register_scans("--force --landmarks " + (dir / "upside_landmarks.csv").string()).exit_code, 0);  // has subjects
  write_file_atomically(dir / "one.csv", [](std::ostream& f) { f << "name,x,y,z\nlow0,0,0,0\nhigh0,1,0,0\nnot_on_template,0,1,0\n"; });
  EXPECT_EQ(register_scans("--force --landmarks " + (dir / "one.csv").string()).exit_code, 2);
  fs::remove(dir / "scans" / "second.ply");
  const CommandResult few = register_scans("--force --landmarks " + (dir / "one.csv").string());
  EXPECT_EQ(few.exit_code, 3) << few.output;
  EXPECT_NE(few.output.find("upside.ply"), std::string::npos) << few.output;
  write_file_atomically(dir / "bad_template.csv", [](std::ostream& f) { f << "name,vertex\nlow0,999999\n"; });
  EXPECT_EQ(run_ledvae("prepare --template " + tmpl + " --palette " + palette + " --kappa 3 --eigen-k 3 --split 100/0/0 --data " +
                       (dir / "pop" / "meshes").string() + " --out " + (dir / "model2").string() + " --template-landmarks " +
                       (dir / "bad_template.csv").string()).exit_code, 3);
  EXPECT_FALSE(fs::exists(dir / "model2"));
}

TEST_F(RegisterCli, SigintStopsTheRunWithExit130AndWritesNothing) {
  ASSERT_EQ(simulate("s00.stl", "").exit_code, 0);
  for (int k = 1; k < 12; ++k) fs::copy_file(dir / "scans" / "s00.stl", dir / "scans" / ("s" + std::to_string(100 + k).substr(1) + ".stl"));
  auto staged = [&] {
    for (const auto& e : fs::directory_iterator(dir.path()))
      if (e.path().filename().string().rfind(".reg.partial-", 0) == 0) return true;
    return false;
  };
  const testing::SignalledRun run = testing::signal_ledvae_when(
      {"register", "--model", (dir / "model").string(), "--scans", (dir / "scans").string(), "--out", (dir / "reg").string(), "--fit",
       "nicp", "--threads", "2"},
      staged, SIGINT, 60);
  ASSERT_TRUE(run.ready) << run.output;
  EXPECT_EQ(run.exit_code, 128 + SIGINT) << run.output;
  EXPECT_NE(run.output.find("interrupted by SIGINT at scan "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find(" of 12 (s"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("nothing was written to " + (dir / "reg").string()), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(dir / "reg"));
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.find(".partial-") == std::string::npos && name.find(".lock") == std::string::npos) << name;
  }
  // The next run starts clean.
  const CommandResult again = register_scans("");
  EXPECT_EQ(again.exit_code, 0) << again.output;
}

TEST_F(RegisterCli, BadOptionValuesExitWithTwo) {
  ASSERT_EQ(simulate("good.ply", "").exit_code, 0);
  EXPECT_EQ(register_scans("--fit icp").exit_code, 2);
  EXPECT_EQ(register_scans("--scale maybe").exit_code, 2);
  EXPECT_EQ(register_scans("--stiffness 10,x").exit_code, 2);
  EXPECT_EQ(run_ledvae("register --model " + (dir / "model").string() + " --scans " + (dir / "scans").string() + " --out " +
                       (dir / "reg").string()).exit_code, 2);  // a prior fit needs a trained model
  EXPECT_EQ(simulate("bad.ply", "--rotate 1,2").exit_code, 2);
  EXPECT_EQ(simulate("bad.xyz", "").exit_code, 2);
  EXPECT_EQ(register_scans("--features maybe").exit_code, 2);
  EXPECT_EQ(register_scans("--feature-search-mm 8,5 --feature-smoothness 1").exit_code, 2);
  EXPECT_EQ(register_scans("--scan-mm-per-unit 0").exit_code, 2);
  EXPECT_EQ(register_scans("--truth-vertices " + (dir / "mask.csv").string()).exit_code, 2);  // without --truth
  const CommandResult unknown = register_scans("--fit-regions nose,elbow");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.output.find("region 'elbow' is not one of the model's"), std::string::npos) << unknown.output;
}

// Landmarks to measure with (never used by the fit), scans in mm, a truth known on part of the template.
TEST_F(RegisterCli, EvaluationLandmarksAScanInMillimetresAndATruthOnPartOfTheTemplate) {
  const int vertices = static_cast<int>(read_mesh(dir / "model" / "template.ply").V.rows());
  TemplateLandmarks on_template;
  for (int k = 0; k < 6; ++k) {
    on_template.names.push_back("p" + std::to_string(k));
    on_template.vertices.push_back(k * (vertices / 6));
  }
  write_template_landmarks(dir / "template_landmarks.csv", on_template);
  const CommandResult made = simulate("good.ply", "--template-landmarks " + (dir / "template_landmarks.csv").string() +
                                                      " --landmarks-out " + (dir / "landmarks.csv").string());
  ASSERT_EQ(made.exit_code, 0) << made.output;
  std::string mask = "vertex,supported\n";
  for (int v = 0; v < vertices; ++v) mask += std::to_string(v) + "," + (v < vertices / 2 ? "1" : "0") + "\n";
  testing::write_text(dir / "mask.csv", mask);
  fs::create_directories(dir / "truth");
  fs::copy_file(dir / "pop" / "meshes" / "subject_00000.ply", dir / "truth" / "good.ply");
  const std::string measured = "--truth " + (dir / "truth").string() + " --truth-vertices " + (dir / "mask.csv").string() +
                               " --template-landmarks " + (dir / "template_landmarks.csv").string() + " --evaluate-landmarks ";
  const CommandResult r = register_scans(measured + (dir / "landmarks.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable errors = read_csv(dir / "reg" / "landmark_errors.csv");
  ASSERT_EQ(errors.rows.size(), 6u);
  EXPECT_EQ(errors.rows[0][errors.column("group")], "other");
  // The mean shape's column is the model's mean shape's landmark vertices rigidly fitted to the scan's
  // landmarks, in mm (100 per unit): the same fit done here.
  const Vertices mean = read_npy_matrix(dir / "model" / "mean.npy");
  ASSERT_EQ(mean.rows(), vertices);
  const ScanLandmarks on_scan = read_scan_landmarks(dir / "landmarks.csv").at("good");
  const LandmarkPairs pairs = pair_landmarks(on_template, on_scan);
  Vertices on_mean(6, 3);
  for (int k = 0; k < 6; ++k) on_mean.row(k) = mean.row(pairs.template_vertices[static_cast<size_t>(k)]);
  const Vertices fitted = apply_alignment(procrustes(on_mean, pairs.scan_points, false), on_mean);
  for (size_t k = 0; k < 6; ++k) {
    const auto row = std::find_if(errors.rows.begin(), errors.rows.end(), [&](const auto& e) { return e[1] == pairs.names[k]; });
    ASSERT_NE(row, errors.rows.end());
    EXPECT_NEAR(std::stod((*row)[static_cast<size_t>(errors.column("mean_shape_mm"))]),
                100 * (fitted.row(static_cast<Eigen::Index>(k)) - pairs.scan_points.row(static_cast<Eigen::Index>(k))).norm(), 1e-3);
  }
  const CsvTable table = read_csv(dir / "reg" / "registration.csv");
  const double in_units = std::stod(table.rows[0][table.column("landmark_error_mm")]);
  EXPECT_GT(in_units, 0);
  const CsvTable map = read_csv(dir / "reg" / "correspondence_error.csv");  // one row per template vertex
  ASSERT_EQ(static_cast<int>(map.rows.size()), vertices);
  double known = 0;  // the scan's mean correspondence error is over the vertices the mask keeps
  for (int v = 0; v < vertices / 2; ++v) known += std::stod(map.rows[static_cast<size_t>(v)][map.column("mean_error_mm")]);
  EXPECT_NEAR(std::stod(table.rows[0][table.column("correspondence_error_mm")]), known / (vertices / 2), 2e-3);

  // The same scan and landmarks in mm, registered with --scan-mm-per-unit 1: the same result.
  Mesh in_mm = read_mesh(dir / "scans" / "good.ply");
  in_mm.V *= 100;
  fs::remove(dir / "scans" / "good.ply");
  write_ply(dir / "scans" / "good.ply", in_mm);
  ScanLandmarks landmarks_mm = on_scan;
  landmarks_mm.points *= 100;
  write_scan_landmarks(dir / "landmarks_mm.csv", "good", landmarks_mm);
  EXPECT_EQ(register_scans("--force " + measured + (dir / "landmarks_mm.csv").string()).exit_code, 3);  // 100 times too large
  const CommandResult mm = register_scans("--force --scan-mm-per-unit 1 " + measured + (dir / "landmarks_mm.csv").string());
  ASSERT_EQ(mm.exit_code, 0) << mm.output;
  const CsvTable table_mm = read_csv(dir / "reg" / "registration.csv");
  EXPECT_NEAR(std::stod(table_mm.rows[0][table_mm.column("landmark_error_mm")]), in_units, 0.02 * in_units);  // rounding only
}

// The real captures of ../shared/data/scans (a face with hair and neck, 68 iBUG landmarks in menpo's LJSON;
// a head-and-shoulders photo with 5) registered in mm into a PCA model of a synthetic FLAME population at
// 4000 mm per unit, the pose with a scale of its own (the population is a fixed size, smaller than these
// faces). Fitting the face regions only keeps the hair and the collar from pulling the pose: measured
// 7.95 -> 4.9 mm mean landmark error on james (hair over the forehead and the neck).
TEST(RegisterRealScans, FittingTheFaceRegionsBringsTheLandmarksCloserThanFittingTheWholeHead) {
  LEDVAE_REQUIRE_SHARED_TEMPLATE(flame, "head_flame5023.ply");
  const fs::path data = flame.parent_path().parent_path() / "scans";
  if (!fs::exists(data / "james.obj")) GTEST_SKIP() << "shared scans absent (" << data.string() << ")";
  const fs::path templates = flame.parent_path();
  const testing::ScratchDir dir;
  const std::string palette = (templates / "head_flame5023.regions.csv").string();
  ASSERT_EQ(run_ledvae("synth --template " + flame.string() + " --palette " + palette + " --include-contours --subjects 60 --seed 7 "
                       "--amplitude 0.032 --region-correlation 0.5 --smooth 20 --region-amplitude eyes=0.05 --out " + (dir / "pop").string())
                .exit_code, 0);
  const CommandResult prepared = run_ledvae("prepare --template " + flame.string() + " --palette " + palette + " --include-contours --data " +
                                            (dir / "pop" / "meshes").string() + " --mm-per-unit 4000 --template-landmarks " +
                                            (templates / "head_flame5023.landmarks.csv").string() + " --out " + (dir / "model").string());
  ASSERT_EQ(prepared.exit_code, 0) << prepared.output;
  ASSERT_EQ(run_ledvae("train --model " + (dir / "model").string() + " --arch pca --threads 2").exit_code, 0);
  fs::create_directories(dir / "james");
  fs::create_directories(dir / "meshmonk");
  fs::copy_file(data / "james.obj", dir / "james" / "james.obj");
  fs::copy_file(data / "meshmonk_demoface_10k.obj", dir / "meshmonk" / "meshmonk.obj");
  // MeshMonk's five points: the inner eye corners, the nose tip and the mouth corners, subject's right first.
  std::string meshmonk = "name,x,y,z\n";
  const std::vector<std::string> names = {"ibug40", "ibug43", "ibug31", "ibug49", "ibug55"};
  std::ifstream points(data / "meshmonk_demoface_landmarks.csv");
  std::string line;
  for (size_t k = 0; k < names.size() && std::getline(points, line); ++k) meshmonk += names[k] + "," + line + "\n";
  testing::write_text(dir / "meshmonk.csv", meshmonk);
  auto landmark_error = [&](const std::string& scan, const std::string& landmarks, const std::string& extra, double* surface = nullptr) {
    const CommandResult r = run_ledvae("register --model " + (dir / "model").string() + " --scans " + (dir / scan).string() + " --out " +
                                       (dir / ("reg_" + scan)).string() + " --scan-mm-per-unit 1 --scale fit --evaluate-landmarks " +
                                       landmarks + " --threads 2 --force " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const CsvTable t = read_csv(dir / ("reg_" + scan) / "registration.csv");
    if (surface) *surface = std::stod(t.rows.at(0)[t.column("distance_median_mm")]);
    return std::stod(t.rows.at(0)[t.column("landmark_error_mm")]);
  };
  const std::string face = "--fit-regions forehead,eyes,nose,cheekbones,mouth,cheeks,chin";
  const std::string james_landmarks = (data / "james.ljson").string(), meshmonk_landmarks = (dir / "meshmonk.csv").string();
  double surface = 0;
  const double james_head = landmark_error("james", james_landmarks, ""), james_face = landmark_error("james", james_landmarks, face, &surface);
  EXPECT_LT(james_face, 0.75 * james_head) << "whole head " << james_head;
  EXPECT_LT(james_face, 6.0);
  EXPECT_LT(surface, 0.6);
  // The LJSON's labels put its points in iBUG order: every group of the 68 is there.
  const CsvTable groups = read_csv(dir / "reg_james" / "landmark_errors.csv");
  std::set<std::string> seen;
  for (const auto& row : groups.rows) seen.insert(row[static_cast<size_t>(groups.column("group"))]);
  EXPECT_EQ(seen, (std::set<std::string>{"brows", "eyes", "nose", "mouth"}));  // the template names iBUG 18-68
  const double meshmonk_head = landmark_error("meshmonk", meshmonk_landmarks, "");
  const double meshmonk_face = landmark_error("meshmonk", meshmonk_landmarks, face, &surface);
  // Without hair over its face the MeshMonk capture gains little from it (measured 2.7 -> 3.1 mm with this
  // small PCA model, 2.6 -> 2.4 mm with the benchmark's led-ae): only a bound.
  EXPECT_LT(meshmonk_face, 1.3 * meshmonk_head) << "whole head " << meshmonk_head;
  EXPECT_LT(meshmonk_face, 3.6);
  EXPECT_LT(surface, 0.6);
}

}  // namespace
}  // namespace ledvae
