#include <gtest/gtest.h>

#include <filesystem>

#include "analysis/core/files.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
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

TEST_F(RegisterCli, BadOptionValuesExitWithTwo) {
  ASSERT_EQ(simulate("good.ply", "").exit_code, 0);
  EXPECT_EQ(register_scans("--fit icp").exit_code, 2);
  EXPECT_EQ(register_scans("--scale maybe").exit_code, 2);
  EXPECT_EQ(register_scans("--stiffness 10,x").exit_code, 2);
  EXPECT_EQ(run_ledvae("register --model " + (dir / "model").string() + " --scans " + (dir / "scans").string() + " --out " +
                       (dir / "reg").string()).exit_code, 2);  // a prior fit needs a trained model
  EXPECT_EQ(simulate("bad.ply", "--rotate 1,2").exit_code, 2);
  EXPECT_EQ(simulate("bad.xyz", "").exit_code, 2);
}

}  // namespace
}  // namespace ledvae
