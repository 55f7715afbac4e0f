// prepare --align-training procrustes: the model's frame is the training meshes' Procrustes frame, and
// every scan is brought into it the same way, so a scan's pose never moves its codes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cctype>
#include <filesystem>

#include "analysis/core/random.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/coordinate_cache.h"
#include "test_support.h"
#include "workflows/shape_coder.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::run_ledvae;

PlyWriteOptions double_precision_ply() {
  PlyWriteOptions o;
  o.colours = false;
  o.double_precision = true;
  return o;
}

Mesh moved(const Mesh& m, Rng& rng, double degrees) {
  const Eigen::Vector3d axis = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(degrees * M_PI / 180 * (2 * rng.uniform() - 1), axis).toRotationMatrix();
  Mesh out = m;
  out.V = (m.V * R.transpose()).rowwise() + Eigen::RowVector3d(rng.normal(), rng.normal(), rng.normal()) * 0.2;
  return out;
}

Eigen::RowVectorXd codes_row(const fs::path& csv, size_t row) {
  const CsvTable t = read_csv(csv);
  std::vector<double> values;
  for (size_t c = 0; c < t.header.size(); ++c)
    if (t.header[c].find('_') != std::string::npos && std::isdigit(static_cast<unsigned char>(t.header[c].back())))
      values.push_back(t.number(row, static_cast<int>(c)));
  return Eigen::Map<const Eigen::RowVectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

TEST(TrainingFrame, AProcrustesModelGivesAMovedScanTheCodesOfItsTrainingSelf) {
  testing::ScratchDir dir;
  ASSERT_EQ(run_ledvae("phantom --vertices 1300 --out " + (dir / "ph").string()).exit_code, 0);
  const std::string tmpl = (dir / "ph" / "phantom.ply").string(), palette = (dir / "ph" / "palette.csv").string();
  ASSERT_EQ(run_ledvae("synth --template " + tmpl + " --palette " + palette + " --subjects 30 --seed 4 --factors-per-region 2 --out " +
                       (dir / "pop").string()).exit_code, 0);
  // The population as a scanner delivers it: every head in a pose of its own (up to 20 degrees).
  Rng rng(9);
  fs::create_directories(dir / "posed");
  for (const auto& e : fs::directory_iterator(dir / "pop" / "meshes"))
    write_ply(dir / "posed" / e.path().filename(), moved(read_mesh(e.path()), rng, 20), double_precision_ply());
  for (const std::string align : {"procrustes", "none"}) {
    const CommandResult p = run_ledvae("prepare --template " + tmpl + " --palette " + palette + " --kappa 3 --eigen-k 3 --split 100/0/0 " +
                                       "--align-training " + align + " --data " + (dir / "posed").string() + " --out " +
                                       (dir / align).string());
    ASSERT_EQ(p.exit_code, 0) << p.output;
  }
  const fs::path subject = dir / "posed" / "subject_00000.ply";
  write_ply(dir / "again.ply", moved(read_mesh(subject), rng, 90), double_precision_ply());
  for (const std::string align : {"procrustes", "none"}) {
    const fs::path model = dir / align;
    const std::string how = align == "procrustes" ? "" : " --align rigid";
    ASSERT_EQ(run_ledvae("encode --model " + model.string() + how + " --out " + (dir / (align + ".csv")).string() + " " + subject.string() +
                         " " + (dir / "again.ply").string()).exit_code, 0);
    const Eigen::RowVectorXd as_trained = ShapeCoder::load(model, CodeKind::Eigenprojection)->encode({CoordinateCache(model / "coordinates.npy").subject(0)});
    const Eigen::RowVectorXd encoded = codes_row(dir / (align + ".csv"), 0), moved_again = codes_row(dir / (align + ".csv"), 1);
    ASSERT_EQ(encoded.size(), as_trained.size());
    // Any rigid motion of a scan is undone by the alignment (both ways).
    EXPECT_LT((encoded - moved_again).cwiseAbs().maxCoeff(), 1e-4) << align;
    if (align == "procrustes") {
      // The same frame as training: a training scan gets the code it was trained with.
      EXPECT_LT((encoded - as_trained).cwiseAbs().maxCoeff(), 1e-4);
    } else {
      // Without it, aligning a scan to the mean is not the frame its training copy had.
      EXPECT_GT((encoded - as_trained).cwiseAbs().maxCoeff(), 1e-2);
    }
  }
}

}  // namespace
}  // namespace ledvae
