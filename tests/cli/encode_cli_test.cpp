// `ledvae encode` on the trained phantom model: the default codes and what the CSV says, alignment,
// screening, and bad scans and models refused naming the problem.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <Eigen/Geometry>
#include <cmath>
#include <csignal>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>

#include "analysis/geometry/alignment.h"
#include "analysis/io/codes.h"
#include "analysis/io/csv.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/eigenprojection_codes.h"
#include "analysis/shape/model_directory.h"
#include "encoder/model_config.h"
#include "encoder/network.h"
#include "encoder/tiny_model.h"
#include "phantom_model.h"
#include "encoder/trained_model.h"
#include "encoder/training_step.h"
#include "analysis/core/parallel.h"
#include "encoder/torch_io.h"
#include "encoder/trainer.h"
#include "test_support.h"
#include "workflows/evaluate.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;
using testing::TinyModel;

// encode's default codes are the exact local eigenprojections (the CSV says so), the same numbers as
// the closed form; --codes mu gives the network's posterior mean; --with-sigma needs mu.
TEST_F(TinyModel, EncodeWritesEigenprojectionsByDefaultAndSaysWhich) {
  const fs::path out = dir_->path() / "zhat.csv";
  ASSERT_EQ(run_ledvae("encode --model " + model().string() + " --out " + out.string() + " " + mesh(0).string() + " " +
                       mesh(1).string()).exit_code, 0);
  const PreparedModel prepared = read_prepared_model(model());
  const Codes codes = read_codes_csv(out, prepared.region_names, 3);
  EXPECT_EQ(codes.kind, CodeKind::Eigenprojection);
  const Eigen::MatrixXd zhat = eigenprojection_codes(prepared, {read_mesh(mesh(0)).V, read_mesh(mesh(1)).V});
  EXPECT_LT((codes.mu - zhat).cwiseAbs().maxCoeff(), 1e-8 * (1 + zhat.cwiseAbs().maxCoeff()));  // 9 significant digits
  // The first mesh's nose vertices moved: only the nose's codes change.
  Mesh moved = read_mesh(mesh(0));
  const size_t nose = static_cast<size_t>(std::find(prepared.region_names.begin(), prepared.region_names.end(), "nose") -
                                          prepared.region_names.begin());
  ASSERT_LT(nose, prepared.region_names.size());
  for (int v : prepared.local_bases[nose].vertices) moved.V.row(v) += prepared.std.row(v).norm() * prepared.normals.row(v);
  const Eigen::MatrixXd after = eigenprojection_codes(prepared, {moved.V});
  for (Eigen::Index j = 0; j < after.cols(); ++j) {
    if (j / 3 != static_cast<Eigen::Index>(nose)) {
      EXPECT_EQ(after(0, j), zhat(0, j)) << "latent " << j;
    }
  }
  EXPECT_GT((after.row(0) - zhat.row(0)).cwiseAbs().maxCoeff(), 1e-3);
  const auto r = run_ledvae("encode --with-sigma --model " + model().string() + " --out " + out.string() + " " + mesh(0).string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--with-sigma needs --codes mu"), std::string::npos) << r.output;
  ASSERT_EQ(run_ledvae("encode --codes mu --with-sigma --model " + model().string() + " --out " + out.string() + " " +
                       mesh(0).string()).exit_code, 0);
  EXPECT_EQ(read_codes_csv(out, prepared.region_names, 3).kind, CodeKind::Mu);
}

TEST_F(TinyModel, RigidAlignmentRecoversTheCodesOfMovedScans) {
  const auto loaded = TrainedModel::load(model());
  std::vector<Vertices> original, moved;
  for (int i = 0; i < 4; ++i) {
    const Vertices v = read_mesh(mesh(i)).V;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 6 * (i + 1) / 4.0, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
    const Eigen::RowVector3d t(0.3 * i, -0.2, 1.5);
    const Vertices m = (v * R.transpose()).rowwise() + t;
    const Alignment a = procrustes(v, loaded->mean_shape(), false);
    const Alignment b = procrustes(m, loaded->mean_shape(), false);
    original.push_back(apply_alignment(a, v));
    moved.push_back(apply_alignment(b, m));
  }
  const Eigen::MatrixXd za = loaded->encode(original), zb = loaded->encode(moved);
  const double scale = std::sqrt((za.rowwise() - za.colwise().mean()).squaredNorm() / za.size()) + 1e-12;
  EXPECT_LT((za - zb).cwiseAbs().maxCoeff(), 1e-4 * std::max(scale, 1.0));
}

// A scan in the wrong units (x1000) is refused before its code is trusted, naming the factor; with
// --allow-outliers it is encoded and marked, with --skip-bad listed in rejected.csv; training scans pass.
TEST_F(TinyModel, OutOfDistributionScansAreRefusedOrMarked) {
  const fs::path out = dir_->path() / "ood.csv", scaled = dir_->path() / "in_mm.ply";
  Mesh m = read_mesh(mesh(5));
  m.V *= 1000.0;
  write_ply(scaled, m);
  const std::string encode = "encode --model " + model().string() + " --out " + out.string() + " ";
  auto r = run_ledvae(encode + scaled.string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("in_mm.ply: refused as out of distribution"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("x1000 (millimetres against metres?)"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  r = run_ledvae(encode + "--allow-outliers " + scaled.string() + " " + mesh(6).string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable codes = read_csv(out);
  ASSERT_EQ(codes.rows.size(), 2u);
  EXPECT_EQ(codes.rows[0][codes.column("screening")].rfind("outlier (allowed): ", 0), 0u) << codes.rows[0][codes.column("screening")];
  EXPECT_EQ(codes.rows[1][codes.column("screening")], "ok");
  r = run_ledvae(encode + "--skip-bad " + scaled.string() + " " + mesh(6).string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(read_csv(out).rows.size(), 1u);
  EXPECT_NE(read_file_bytes(dir_->path() / "rejected.csv").find("x1000"), std::string::npos);
  // With a similarity alignment the unit factor is absorbed and the scan encodes like the original.
  r = run_ledvae(encode + "--align similarity " + scaled.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

// Without its coordinate cache (deleted to save space) a model still encodes, and still refuses the
// wrong units: only the distance to the training meshes goes unchecked.
TEST_F(TinyModel, ScreeningWithoutTheCoordinateCacheKeepsTheSizeCheck) {
  const fs::path lean = fresh_copy("lean"), scaled = dir_->path() / "lean_mm.ply";
  fs::remove(ModelDirectory(lean).coordinates_file());
  Mesh m = read_mesh(mesh(5));
  const std::string encode = "encode --model " + lean.string() + " --out " + (dir_->path() / "lean.csv").string() + " ";
  auto r = run_ledvae(encode + mesh(5).string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  m.V *= 1000.0;
  write_ply(scaled, m);
  r = run_ledvae(encode + scaled.string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("x1000"), std::string::npos) << r.output;
}

TEST_F(TinyModel, BadScansAndModelsAreRefusedNamingTheProblem) {
  const fs::path out = dir_->path() / "bad.csv";
  Mesh m = read_mesh(mesh(3));
  m.V(5, 0) = std::nan("");
  write_ply(dir_->path() / "nan.ply", m);
  auto r = run_ledvae("encode --model " + model().string() + " --out " + out.string() + " " +
                      (dir_->path() / "nan.ply").string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("nan.ply: vertex 5 has a non-finite coordinate"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  r = run_ledvae("encode --model " + model().string() + " --skip-bad --out " + out.string() + " " + mesh(3).string() +
                 " " + (dir_->path() / "nan.ply").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(read_file_bytes(dir_->path() / "rejected.csv").find("nan.ply"), std::string::npos);
  m.V.conservativeResize(100, 3);
  m.F.resize(0, 3);
  write_ply(dir_->path() / "small.ply", m);
  r = run_ledvae("encode --model " + model().string() + " --out " + out.string() + " " + (dir_->path() / "small.ply").string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("small.ply: has 100 vertices, the template has 1352"), std::string::npos) << r.output;
  // The scans' template is not the model's.
  r = run_ledvae("encode --model " + model().string() + " --template " + mesh(3).string() + " --out " + out.string() +
                 " " + mesh(3).string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("differs from the model's template"), std::string::npos) << r.output;
  // A copy of the model whose model.json describes another network than network.pt holds.
  const fs::path copy = dir_->path() / "copy";
  fs::copy(model(), copy, fs::copy_options::recursive);
  std::string manifest = read_file_bytes(copy / "model.json");
  const size_t at = manifest.find("\"channels\": [");
  ASSERT_NE(at, std::string::npos);
  manifest.replace(manifest.find("32", at), 2, "16");
  testing::write_text(copy / "model.json", manifest);
  r = run_ledvae("encode --codes mu --model " + copy.string() + " --out " + out.string() + " " + mesh(3).string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("network.pt: the weights do not match the network described by model.json"), std::string::npos)
      << r.output;
  // A changed template.ply.
  fs::remove_all(copy);
  fs::copy(model(), copy, fs::copy_options::recursive);
  testing::write_text(copy / "template.ply", read_file_bytes(copy / "template.ply") + " ");
  r = run_ledvae("encode --model " + copy.string() + " --out " + out.string() + " " + mesh(3).string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("differs from model.json's"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace ledvae

namespace ledvae {
using testing::TinyModel;

// --device cuda. Where LibTorch has no CUDA or no GPU is visible (Debian's package is CPU-only): train, encode and
// generate refuse it as a usage error naming --device and what to do, and touch nothing. Where a GPU is present: the
// CPU-trained model's mu on the GPU is the CPU's to float rounding, and an epoch of training runs there to a finite
// loss. (The GPU half was written without a GPU to run it on; its tolerances are float32 reductions' rounding.)
TEST_F(TinyModel, DeviceCudaRunsWhereAGpuIsAndIsRefusedClearlyWhereNot) {
  const fs::path copy = fresh_copy("cuda");
  const fs::path cpu_codes = dir_->path() / "cuda_cpu.csv", gpu_codes = dir_->path() / "cuda_gpu.csv";
  const std::string meshes = " " + mesh(0).string() + " " + mesh(1).string() + " " + mesh(2).string();
  const std::string encode = "encode --codes mu --model " + copy.string() + meshes + " --out ";
  if (!torch::cuda::is_available()) {
    const auto network_before = read_file_bytes(copy / "network.pt");
    for (const std::string& args : {"train --model " + copy.string() + " --epochs 1 --device cuda", encode + gpu_codes.string() + " --device cuda",
                                    "generate --model " + copy.string() + " --out " + (dir_->path() / "cuda_out").string() + " --random 2 --device cuda"}) {
      const auto r = run_ledvae(args);
      EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
      EXPECT_NE(r.output.find("--device cuda: this LibTorch build has no CUDA support or no GPU is visible"), std::string::npos) << r.output;
    }
    EXPECT_FALSE(fs::exists(gpu_codes));
    EXPECT_FALSE(fs::exists(dir_->path() / "cuda_out"));
    EXPECT_EQ(read_file_bytes(copy / "network.pt"), network_before);
    return;
  }
  ASSERT_EQ(run_ledvae(encode + cpu_codes.string()).exit_code, 0);
  const auto on_gpu = run_ledvae(encode + gpu_codes.string() + " --device cuda");
  ASSERT_EQ(on_gpu.exit_code, 0) << on_gpu.output;
  const PreparedModel prepared = read_prepared_model(copy);
  const Eigen::MatrixXd a = read_codes_csv(cpu_codes, prepared.region_names, 3).mu, b = read_codes_csv(gpu_codes, prepared.region_names, 3).mu;
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-4 * (1 + a.cwiseAbs().maxCoeff()));
  const auto trained = run_ledvae("train --model " + copy.string() + " --arch led-vae --epochs 1 --batch-size 4 --device cuda");
  ASSERT_EQ(trained.exit_code, 0) << trained.output;
  EXPECT_TRUE(std::isfinite(ModelDirectory(copy).read_manifest().at("training").at("val_reconstruction").get<double>()));
}

}  // namespace ledvae
