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
}  // namespace
}  // namespace ledvae
extern char** environ;
namespace ledvae {
namespace {

// One small prepared and trained model for the whole suite: phantom (1,352 vertices), 40 subjects,
// two hierarchy levels, kappa 3.
class TinyModel : public ::testing::Test {
 protected:
  // Built once per process in SetUp (not SetUpTestSuite, whose failures ctest reports as skips).
  void SetUp() override {
    if (!dir_) build();
    ASSERT_TRUE(ready_) << "the suite's model could not be built (see the first failure)";
  }
  static void build() {
    dir_ = new testing::ScratchDir();
    testing::prepare_phantom_model(dir_->path(), testing::phantom_population(40, 2));
    TrainOptions t;
    t.arch = Arch::LedVae;  // the tests of the encoder, sigma and the code agreement need one
    t.epochs = 2;
    t.batch_size = 4;
    t.checkpoint_every = 1;
    train_model(model(), t);
    ready_ = true;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  // A copy of the trained model under `name`, without its checkpoint.
  static fs::path fresh_copy(const std::string& name) {
    const fs::path p = dir_->path() / name;
    fs::remove_all(p);
    fs::copy(model(), p, fs::copy_options::recursive);
    fs::remove_all(p / "checkpoint");
    return p;
  }
  static fs::path model() { return dir_->path() / "model"; }
  static fs::path mesh(int i) {
    char name[64];
    std::snprintf(name, sizeof name, "pop/meshes/subject_%05d.ply", i);
    return dir_->path() / name;
  }
  static testing::ScratchDir* dir_;
  static bool ready_;
};
testing::ScratchDir* TinyModel::dir_ = nullptr;
bool TinyModel::ready_ = false;

bool all_zero_or_undefined(const std::vector<torch::Tensor>& params) {
  for (const auto& p : params)
    if (p.grad().defined() && p.grad().abs().max().item<float>() != 0.0f) return false;
  return true;
}

TEST_F(TinyModel, GradientRoutingOfTheTwoEigenprojectionTerms) {
  const PreparedModel m = read_prepared_model(model());
  const ModelConfig config = model_config_from_manifest(m, model());
  LedVaeNetwork net(m, config.shape);
  const LossTerms terms(m, torch::kCPU);
  const torch::Tensor x = torch::randn({4, m.hierarchy.meshes[0].vertex_count(), 3});
  const torch::Tensor noise = torch::randn({4, config.shape.latent});
  {
    const StepLosses l = compute_losses(net, terms, x, noise, config.weights);
    for (auto& p : net->parameters()) p.mutable_grad() = torch::Tensor();
    torch::autograd::backward({config.weights.eta2 * l.le_generator}, {}, true, false, net->generator_parameters());
    EXPECT_TRUE(all_zero_or_undefined(net->encoder_parameters()));
    EXPECT_FALSE(all_zero_or_undefined(net->generator_parameters()));
  }
  {
    const StepLosses l = compute_losses(net, terms, x, noise, config.weights);
    for (auto& p : net->parameters()) p.mutable_grad() = torch::Tensor();
    (config.weights.eta1 * l.le_encoder).backward();
    EXPECT_TRUE(all_zero_or_undefined(net->generator_parameters()));
    EXPECT_FALSE(all_zero_or_undefined(net->encoder_parameters()));
  }
  {
    // The full routed backward: the encoder gradient equals that of the total alone.
    const StepLosses a = compute_losses(net, terms, x, noise, config.weights);
    for (auto& p : net->parameters()) p.mutable_grad() = torch::Tensor();
    backward_with_routing(net, a, config.weights);
    std::vector<torch::Tensor> routed;
    for (auto& p : net->encoder_parameters()) routed.push_back(p.grad().clone());
    const StepLosses b = compute_losses(net, terms, x, noise, config.weights);
    for (auto& p : net->parameters()) p.mutable_grad() = torch::Tensor();
    b.total.backward();
    const auto enc = net->encoder_parameters();
    for (size_t i = 0; i < enc.size(); ++i) EXPECT_TRUE(torch::equal(routed[i], enc[i].grad())) << i;
  }
}

TEST(ScaledGather, MatchesIndexSelectAndItsGradient) {
  const std::vector<int64_t> index = {3, 0, 0, 2, 1, 3, 3, 2};
  const std::vector<float> weights = {0.5f, 1, -2, 0.25f, 1, 1, 3, 0};
  const GatherTable t = make_gather_table(index, weights);
  const torch::Tensor x = torch::randn({2, 4, 5}, torch::requires_grad());
  const torch::Tensor w = torch::tensor(weights).view({1, -1, 1});
  const torch::Tensor ours = scaled_gather(x, t);
  const torch::Tensor reference = x.index_select(1, torch::tensor(index)) * w;
  EXPECT_TRUE(torch::allclose(ours, reference));
  const torch::Tensor g = torch::randn({2, 8, 5});
  const torch::Tensor ours_grad = torch::autograd::grad({ours}, {x}, {g})[0];
  const torch::Tensor reference_grad = torch::autograd::grad({reference}, {x}, {g})[0];
  EXPECT_TRUE(torch::allclose(ours_grad, reference_grad, 1e-5, 1e-6));
}

TEST_F(TinyModel, UpPoolingIsTheBarycentricMatrix) {
  const PreparedModel m = read_prepared_model(model());
  Pool up = up_pool(m.hierarchy.levels[0].up);
  const int coarse = m.hierarchy.meshes[1].vertex_count(), fine = m.hierarchy.meshes[0].vertex_count();
  const torch::Tensor x = torch::randn({1, coarse, 2});
  const torch::Tensor y = up->forward(x);
  const Eigen::MatrixXd dense = Eigen::MatrixXd(m.hierarchy.levels[0].up);
  const Eigen::MatrixXf xf = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor>>(x.data_ptr<float>(), coarse, 2);
  const Eigen::MatrixXf expected = dense.cast<float>() * xf;
  const torch::Tensor yc = y.contiguous();
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor>> got(yc.data_ptr<float>(), fine, 2);
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-5);
}

TEST_F(TinyModel, SaveLoadEncodeIsExactAndRepeatable) {
  const auto model_dir = model();
  const std::string files = mesh(0).string() + " " + mesh(1).string() + " " + mesh(2).string();
  const fs::path a = dir_->path() / "a.csv", b = dir_->path() / "b.csv";
  ASSERT_EQ(run_ledvae("encode --codes mu --model " + model_dir.string() + " --out " + a.string() + " " + files).exit_code, 0);
  ASSERT_EQ(run_ledvae("encode --codes mu --model " + model_dir.string() + " --out " + b.string() + " " + files).exit_code, 0);
  EXPECT_EQ(read_file_bytes(a), read_file_bytes(b));
  const auto loaded = TrainedModel::load(model_dir);
  std::vector<Vertices> meshes = {read_mesh(mesh(0)).V, read_mesh(mesh(1)).V, read_mesh(mesh(2)).V};
  const Eigen::MatrixXd mu = loaded->encode(meshes);
  const Codes codes = read_codes_csv(a, loaded->region_names(), loaded->kappa());
  ASSERT_EQ(codes.mu.rows(), 3);
  EXPECT_EQ(codes.subjects[1], "subject_00001");
  EXPECT_EQ(mu.cast<float>(), codes.mu.cast<float>());  // 9 significant digits carry a float exactly
  // Generation round trip: generate from the codes and check the meshes are finite and in place.
  const std::vector<Vertices> generated = loaded->generate(mu);
  ASSERT_EQ(generated.size(), 3u);
  EXPECT_TRUE(generated[0].allFinite());
}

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
  for (Eigen::Index j = 0; j < after.cols(); ++j)
    if (j / 3 != static_cast<Eigen::Index>(nose)) EXPECT_EQ(after(0, j), zhat(0, j)) << "latent " << j;
  EXPECT_GT((after.row(0) - zhat.row(0)).cwiseAbs().maxCoeff(), 1e-3);
  const auto r = run_ledvae("encode --with-sigma --model " + model().string() + " --out " + out.string() + " " + mesh(0).string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--with-sigma needs --codes mu"), std::string::npos) << r.output;
  ASSERT_EQ(run_ledvae("encode --codes mu --with-sigma --model " + model().string() + " --out " + out.string() + " " +
                       mesh(0).string()).exit_code, 0);
  EXPECT_EQ(read_codes_csv(out, prepared.region_names, 3).kind, CodeKind::Mu);
}

// --arch led-ae: the code is the eigenprojection (no encoder gradient: the encoder keeps its initial
// weights exactly), the generator learns; the trained model encodes into zhat exactly, without sigma.
TEST_F(TinyModel, LedAeTrainsOnlyTheGeneratorAndEncodesIntoTheEigenprojections) {
  const fs::path ae = fresh_copy("led_ae");
  TrainOptions t;
  t.arch = Arch::LedAe;
  t.epochs = 2;
  t.checkpoint_every = 1;
  const TrainReport report = train_model(ae, t);
  EXPECT_TRUE(report.val_code_agreement.empty());
  const PreparedModel prepared = read_prepared_model(ae);
  const ModelConfig config = model_config_from_manifest(prepared, ae);
  EXPECT_EQ(config.code_source, CodeSource::Eigenprojection);
  EXPECT_EQ(config.weights.eta1, 0.0);
  EXPECT_EQ(config.weights.beta, 0.0);
  torch::manual_seed(t.seed);
  LedVaeNetwork initial(prepared, config.shape), trained(prepared, config.shape);
  load_weights(*trained, ae / "network.pt");
  const auto a = initial->encoder_parameters(), b = trained->encoder_parameters();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i], b[i])) << "encoder parameter " << i;
  const auto ga = initial->generator_parameters(), gb = trained->generator_parameters();
  bool generator_moved = false;
  for (size_t i = 0; i < ga.size(); ++i) generator_moved |= !torch::equal(ga[i], gb[i]);
  EXPECT_TRUE(generator_moved);
  const auto loaded = TrainedModel::load(ae);
  EXPECT_EQ(loaded->arch(), "led-ae");
  EXPECT_FALSE(loaded->has_sigma());
  const std::vector<Vertices> meshes = {read_mesh(mesh(0)).V, read_mesh(mesh(7)).V};
  EXPECT_EQ(loaded->encode(meshes), eigenprojection_codes(prepared, meshes));
  Eigen::MatrixXd sigma;
  EXPECT_THROW(loaded->encode(meshes, &sigma), UsageError);
  EXPECT_THROW(parse_arch("led-ea"), UsageError);
  TrainOptions with_eta1 = t;
  with_eta1.eta1 = 1.0;
  EXPECT_THROW(resolve_model_config(prepared, with_eta1), UsageError);
}

// The default model: led-ae with a linear-spiral generator, whose linear path starts at the least-squares
// read-out of the training meshes from their eigenprojections and whose spiral path starts at zero. With
// a vanishing learning rate, its generator is that read-out (ridge 1e-6 of the mean eigenvalue of Z'Z,
// trainer.cpp), computed here independently in double.
TEST_F(TinyModel, DefaultLedAeStartsAtTheLeastSquaresReadOutOfTheEigenprojections) {
  const fs::path ae = fresh_copy("led_ae_readout");
  TrainOptions t;  // the defaults, but for the step
  ASSERT_EQ(t.arch, Arch::LedAe);
  ASSERT_TRUE(t.linear_generator);
  t.epochs = 1;
  t.lr = 1e-12;
  t.warmup_epochs = 0;
  train_model(ae, t);
  const PreparedModel prepared = read_prepared_model(ae);
  const ModelDirectory dir(ae);
  const CoordinateCache cache(dir.coordinates_file());
  const auto meshes_of = [&](const SplitSubjects& split) {
    std::vector<Vertices> out;
    for (long long row : split.cache_rows) out.push_back(cache.subject(row));
    return out;
  };
  const std::vector<Vertices> train = meshes_of(dir.split("train")), val = meshes_of(dir.split("val"));
  const Eigen::MatrixXd z_train = eigenprojection_codes(prepared, train), z_val = eigenprojection_codes(prepared, val);
  const Eigen::Index n = static_cast<Eigen::Index>(prepared.mean.rows());
  Eigen::MatrixXd x_train(static_cast<Eigen::Index>(train.size()), 3 * n);
  for (size_t i = 0; i < train.size(); ++i)
    for (Eigen::Index v = 0; v < n; ++v)
      for (int c = 0; c < 3; ++c)
        x_train(static_cast<Eigen::Index>(i), 3 * v + c) = (train[i](v, c) - prepared.mean(v, c)) / prepared.std(v, c);
  Eigen::MatrixXd zz = z_train.transpose() * z_train;
  zz.diagonal().array() += 1e-6 * zz.trace() / static_cast<double>(zz.rows()) + 1e-12;
  const Eigen::MatrixXd readout = zz.ldlt().solve(z_train.transpose() * x_train);  // latent x 3N
  const std::vector<Vertices> generated = TrainedModel::load(ae)->generate(z_val);
  double worst = 0, scale = 0;
  for (size_t i = 0; i < val.size(); ++i) {
    const Eigen::RowVectorXd predicted = z_val.row(static_cast<Eigen::Index>(i)) * readout;
    for (Eigen::Index v = 0; v < n; ++v)
      for (int c = 0; c < 3; ++c) {
        const double expected = prepared.mean(v, c) + prepared.std(v, c) * predicted(3 * v + c);
        worst = std::max(worst, std::abs(generated[i](v, c) - expected));
        scale = std::max(scale, std::abs(expected - prepared.mean(v, c)));
      }
  }
  EXPECT_LT(worst, 1e-3 * scale) << "largest difference " << worst << " of displacements up to " << scale;
}

// A trained LED-VAE reports how its mu follows zhat on the validation split, in the report and model.json.
TEST_F(TinyModel, TrainingRecordsTheCodeAgreementOnTheValidationSplit) {
  const nlohmann::json manifest = ModelDirectory(model()).read_manifest();
  ASSERT_TRUE(manifest.at("training").contains("val_code_agreement")) << manifest.dump(2);
  const nlohmann::json& agreement = manifest["training"]["val_code_agreement"];
  EXPECT_EQ(agreement.size(), read_prepared_model(model()).region_names.size());
  for (const auto& [region, values] : agreement.items()) {
    const double c = values.at("correlation").get<double>();
    EXPECT_TRUE(c >= -1 && c <= 1) << region << " " << c;
    EXPECT_GE(values.at("mean_abs_difference").get<double>(), 0.0);
  }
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

TEST_F(TinyModel, ResumeContinuesToTheSameStateAndRefusesChangedHyperparameters) {
  const fs::path straight = fresh_copy("straight"), resumed = fresh_copy("resumed");
  ASSERT_EQ(run_ledvae("train --model " + straight.string() + " --epochs 3 --batch-size 4 --checkpoint-every 1").exit_code, 0);
  ASSERT_EQ(run_ledvae("train --model " + resumed.string() + " --epochs 1 --batch-size 4 --checkpoint-every 1").exit_code, 0);
  const auto refused = run_ledvae("train --model " + resumed.string() + " --epochs 3 --batch-size 4 --lr 0.01 --resume");
  EXPECT_EQ(refused.exit_code, 3);
  EXPECT_NE(refused.output.find("changed hyper-parameter: lr was 0.001, now 0.01"), std::string::npos) << refused.output;
  // Hyper-parameters not given (here --batch-size) are the checkpoint's, not the defaults.
  const auto r = run_ledvae("train --model " + resumed.string() + " --epochs 3 --checkpoint-every 1 --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto a = TrainedModel::load(straight), b = TrainedModel::load(resumed);
  const std::vector<Vertices> meshes = {read_mesh(mesh(5)).V, read_mesh(mesh(6)).V};
  // Same seed, same thread count: the same arithmetic in the same order.
  EXPECT_LT((a->encode(meshes) - b->encode(meshes)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(read_file_bytes(straight / "train_log.csv").size() > 0, true);
}

TEST_F(TinyModel, StepDecayOfTheLearningRateIsLoggedAndResumed) {
  const fs::path m = fresh_copy("decay");
  ASSERT_EQ(run_ledvae("train --model " + m.string() + " --epochs 2 --batch-size 4 --lr 0.001 --lr-decay 1:0.5 --checkpoint-every 1").exit_code, 0);
  const auto r = run_ledvae("train --model " + m.string() + " --epochs 3 --resume");  // the decay comes from the checkpoint
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable log = read_csv(m / "train_log.csv");
  ASSERT_EQ(log.rows.size(), 3u);
  EXPECT_DOUBLE_EQ(log.number(0, log.column("lr")), 0.001);
  EXPECT_DOUBLE_EQ(log.number(1, log.column("lr")), 0.0005);
  EXPECT_DOUBLE_EQ(log.number(2, log.column("lr")), 0.00025);
  EXPECT_EQ(run_ledvae("train --model " + m.string() + " --epochs 4 --lr-decay 2:0.5 --resume").exit_code, 3);
}

// An absurd learning rate makes the loss non-finite within a few iterations: the run stops with exit 4 and
// a message naming the epoch and iteration, and neither the weights nor the log take the diverged state.
TEST_F(TinyModel, DivergenceStopsTrainingWithoutSavingTheDivergedState) {
  const fs::path m = fresh_copy("diverge");
  const std::string weights_before = read_file_bytes(m / "network.pt");
  const auto r = run_ledvae("train --model " + m.string() + " --epochs 3 --batch-size 4 --lr 1e9 --checkpoint-every 1");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("training diverged at epoch 1, iteration"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("smaller --lr"), std::string::npos) << r.output;
  EXPECT_EQ(read_file_bytes(m / "network.pt"), weights_before);
  EXPECT_FALSE(fs::exists(m / "checkpoint"));
}

TEST_F(TinyModel, LossesUseTheReferenceReductions) {
  const PreparedModel m = read_prepared_model(model());
  const LossTerms reference(m, torch::kCPU), paper(m, torch::kCPU, LossForm::Paper);
  const int n = m.hierarchy.meshes[0].vertex_count();
  const torch::Tensor a = torch::randn({2, n, 3}), b = torch::randn({2, n, 3});
  const double squared = (a - b).pow(2).sum().item<double>();
  EXPECT_NEAR(reference.reconstruction(a, b).item<double>(), squared / (2.0 * n * 3), 1e-5);
  EXPECT_NEAR(paper.reconstruction(a, b).item<double>(), squared / (2.0 * n), 1e-4);
  const torch::Tensor mu = torch::tensor({{0.5f, -1.0f}, {0.0f, 2.0f}}), logvar = torch::tensor({{0.0f, 0.2f}, {-0.4f, 0.0f}});
  double kl = 0;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double lv = logvar[i][j].item<double>(), u = mu[i][j].item<double>();
      kl += -0.5 * (1 + lv - u * u - std::exp(lv));
    }
  EXPECT_NEAR(reference.kl(mu, logvar).item<double>(), kl / 2, 1e-6);
  // LE: per sample sum over regions of the mean over kappa of |z - zhat|, averaged over the batch;
  // the paper divides by the number of regions too.
  const torch::Tensor target = reference.eigenprojections(a);
  const torch::Tensor z = target + 0.5;  // every gap is 0.5
  EXPECT_NEAR(reference.local_eigenprojection(z, a).item<double>(), 0.5 * reference.regions(), 1e-5);
  EXPECT_NEAR(paper.local_eigenprojection(z, a).item<double>(), 0.5, 1e-5);
  // The mean shape (standardised zero) has zero signed distances: zhat = -m*/s*.
  const torch::Tensor zero = reference.eigenprojections(torch::zeros({1, n, 3}));
  EXPECT_NEAR(zero[0][0].item<double>(), -m.local_bases[0].mean[0] / m.local_bases[0].scale[0], 1e-5);
}

// The LE loss's targets (torch, on standardised batches) are the local eigenprojections of
// analysis/shape (Eigen, on raw displacements) for every displacement field.
TEST_F(TinyModel, LossTargetsAreTheEigenprojectionsOfEveryVariant) {
  const PreparedModel xyz = read_prepared_model(model());
  ASSERT_EQ(xyz.signed_distance, SignedDistance::Xyz);  // the default
  const int n = xyz.hierarchy.meshes[0].vertex_count();
  const std::vector<Vertices> meshes = {read_mesh(mesh(3)).V, read_mesh(mesh(8)).V};
  for (SignedDistance variant : {SignedDistance::Xyz, SignedDistance::Normal, SignedDistance::Norm}) {
    PreparedModel m = xyz;
    m.signed_distance = variant;
    if (variant != SignedDistance::Xyz)
      for (LocalEigenbasis& b : m.local_bases) b.channels.assign(b.selected.size(), 0);
    const LossTerms terms(m, torch::kCPU);
    torch::Tensor x = torch::empty({2, n, 3});
    for (int i = 0; i < 2; ++i) x[i] = vertices_to_tensor(Vertices((meshes[i] - m.mean).array() / m.std.array()));
    const torch::Tensor z = terms.eigenprojections(x);
    for (int i = 0; i < 2; ++i) {
      const Eigen::VectorXd expected = project_all(m.local_bases, displacement_field(meshes[i] - m.mean, m.normals, variant));
      for (Eigen::Index c = 0; c < expected.size(); ++c)
        EXPECT_NEAR(z[i][c].item<double>(), expected[c], 2e-3 * (1 + std::abs(expected[c]))) << signed_distance_name(variant) << " " << c;
    }
  }
}

TEST(TrainPresets, DefaultAndReferenceWeights) {
  PreparedModel m;
  m.manifest = {{"latent_size", 6}};
  m.hierarchy.levels.resize(2);
  const ModelConfig ae = resolve_model_config(m, TrainOptions());
  EXPECT_EQ(ae.code_source, CodeSource::Eigenprojection);  // the default model is the led-ae
  EXPECT_EQ(ae.hyperparameters.at("generator"), "linear-spiral");
  EXPECT_EQ(ae.weights.eta1, 0.0);
  TrainOptions led_vae;
  led_vae.arch = Arch::LedVae;
  const ModelConfig d = resolve_model_config(m, led_vae);
  EXPECT_EQ(d.weights.alpha, 0.0);
  EXPECT_EQ(d.weights.eta1, 0.5);
  EXPECT_EQ(d.weights.eta2, 0.05);
  EXPECT_EQ(d.hyperparameters.at("warmup_epochs"), 1);
  EXPECT_EQ(d.hyperparameters.at("early_stopping_patience"), 5);
  const TrainOptions reference = preset_train_options(TrainPreset::Reference);
  EXPECT_EQ(reference.lr, 1e-4);
  EXPECT_EQ(reference.batch_size, 16);
  const ModelConfig r = resolve_model_config(m, reference);
  EXPECT_EQ(r.code_source, CodeSource::Encoder);  // the authors' LED-VAE, with the paper's generator
  EXPECT_FALSE(r.hyperparameters.contains("generator"));
  EXPECT_EQ(r.shape.generator, GeneratorKind::Spiral);
  EXPECT_EQ(r.weights.alpha, 50.0);
  EXPECT_EQ(r.weights.eta1, 1.0);
  EXPECT_EQ(r.weights.eta2, 0.5);
  EXPECT_FALSE(r.hyperparameters.contains("warmup_epochs"));  // so that older checkpoints still resume
  EXPECT_FALSE(r.hyperparameters.contains("lr_decay_every"));
  TrainOptions vae = reference;
  vae.arch = Arch::Vae;
  EXPECT_EQ(resolve_model_config(m, vae).weights.alpha, 1.0);
  EXPECT_EQ(resolve_model_config(m, vae).weights.eta1, 0.0);
  EXPECT_THROW(parse_train_preset("fast"), UsageError);
}

// A budget shorter than one epoch: the first epoch completes, none is started after it, and the
// checkpoint and model.json say so. A learning rate too small to move the weights leaves the
// reconstruction at the mean shape's, and training says so.
TEST_F(TinyModel, TimeBudgetStopsCleanlyAndAStuckModelIsReported) {
  const fs::path m = fresh_copy("budget");
  const auto r = run_ledvae("train --model " + m.string() + " --arch led-vae --epochs 50 --max-minutes 0.0001 --lr 1e-12 --warmup-epochs 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("stopped after epoch 1 (max-minutes)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("warning: the validation reconstruction"), std::string::npos) << r.output;
  const nlohmann::json training = ModelDirectory(m).read_manifest().at("training");
  EXPECT_EQ(training.at("epochs_completed"), 1);
  EXPECT_EQ(training.at("stopped_by"), "max-minutes");
  EXPECT_EQ(nlohmann::json::parse(read_file_bytes(m / "checkpoint" / "state.json")).at("epoch"), 1);
  const CsvTable log = read_csv(m / "train_log.csv");
  ASSERT_EQ(log.rows.size(), 1u);
  EXPECT_GT(log.number(0, log.column("val_relative_error")), 0.9);
  // Trained for real, the same model is below the baseline: no warning.
  const auto trained = run_ledvae("train --model " + fresh_copy("budget_ok").string() + " --epochs 6");
  ASSERT_EQ(trained.exit_code, 0) << trained.output;
  EXPECT_EQ(trained.output.find("warning: the validation reconstruction"), std::string::npos) << trained.output;
}

// With early stopping network.pt holds the best validation epoch's weights, and a resumed run keeps them.
TEST_F(TinyModel, EarlyStoppingKeepsTheBestEpochsWeights) {
  const fs::path m = fresh_copy("early");
  // An lr that overshoots after a few epochs makes the validation loss rise: early stopping ends it.
  const auto r = run_ledvae("train --model " + m.string() + " --epochs 30 --early-stopping 1 --lr 0.01 --lr-decay 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json training = ModelDirectory(m).read_manifest().at("training");
  const CsvTable log = read_csv(m / "train_log.csv");
  int best = 0;
  double best_loss = 1e300;
  for (size_t i = 0; i < log.rows.size(); ++i)
    if (log.number(i, log.column("val_total")) < best_loss * (1 - 1e-3)) {
      best_loss = log.number(i, log.column("val_total"));
      best = static_cast<int>(log.number(i, log.column("epoch")));
    }
  EXPECT_EQ(training.at("weights_epoch"), best);
  if (training.at("stopped_by") == "early-stopping") {
    EXPECT_LT(best, training.at("epochs_completed").get<int>());
    EXPECT_TRUE(fs::exists(m / "checkpoint" / "best_network.pt"));
  }
  // The saved weights reproduce the best epoch's validation vertex error (evaluate recomputes it).
  EvaluateOptions e;
  e.model_dir = m;
  e.split = "val";
  const EvaluateResult val = run_evaluate(e);
  const double logged = log.number(static_cast<size_t>(best - 1), log.column("val_vertex_error"));
  EXPECT_NEAR(val.reconstruction_error, logged, 1e-4 * logged);
  EXPECT_NEAR(val.relative_error, log.number(static_cast<size_t>(best - 1), log.column("val_relative_error")), 1e-4);
}

// The paper's evaluation: a unit scales every distance by itself (Chamfer by its square) and leaves
// the shares alone; the authors' protocol stays in raw units; the factors give MIG and DCI in [0, 1].
TEST_F(TinyModel, EvaluationReportsMillimetresWhenTheUnitIsKnown) {
  EvaluateOptions e;
  e.model_dir = model();
  e.diversity_pairs = 300;
  e.specificity_samples = 20;
  e.generation = true;
  e.generation_options.points = 256;
  e.generation_options.progress = false;
  e.factors = dir_->path() / "pop" / "factors.csv";
  const EvaluateResult units = run_evaluate(e);
  e.mm_per_unit = 7.0;
  const EvaluateResult mm = run_evaluate(e);
  EXPECT_EQ(units.unit, "units");
  EXPECT_EQ(mm.unit, "mm");
  for (auto [a, b] : {std::pair{units.reconstruction_error, mm.reconstruction_error}, {units.reconstruction_max, mm.reconstruction_max},
                      {units.diversity, mm.diversity}, {units.train_diversity, mm.train_diversity}, {units.specificity, mm.specificity}})
    EXPECT_NEAR(b, 7 * a, 1e-9 * b);
  EXPECT_NEAR(mm.generation->mmd, 49 * units.generation->mmd, 1e-5 * mm.generation->mmd);
  EXPECT_EQ(mm.generation->coverage, units.generation->coverage);
  EXPECT_LE(units.reconstruction_median, units.reconstruction_max);
  EXPECT_GT(units.diversity, 0);
  EXPECT_GT(units.specificity, 0);
  ASSERT_TRUE(units.disentanglement);
  for (double score : {units.disentanglement->mig, units.disentanglement->dci_disentanglement, units.disentanglement->region_completeness}) {
    EXPECT_GE(score, 0);
    EXPECT_LE(score, 1);
  }
  e.generation_options.reference_protocol = true;
  const EvaluateResult code = run_evaluate(e);
  e.mm_per_unit.reset();
  EXPECT_NEAR(code.generation->mmd, run_evaluate(e).generation->mmd, 1e-12);
  EXPECT_EQ(code.generation->chamfer_unit, "units^2");
}

// Two processes training (or preparing) one model directory: the second is refused, never interleaved.
TEST_F(TinyModel, ASecondTrainingOfTheSameModelIsRefused) {
  const fs::path busy = fresh_copy("busy");
  const DestinationLock first(busy);
  const auto r = run_ledvae("train --model " + busy.string() + " --epochs 1 --batch-size 4");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(busy.string() + ": another ledvae process (pid"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(busy / "checkpoint"));
}

TEST_F(TinyModel, ResumeAfterKillNineReachesTheUninterruptedState) {
  const fs::path straight = fresh_copy("k_straight"), killed = fresh_copy("k_killed");
  const std::string common = " --epochs 4 --batch-size 4 --checkpoint-every 1 --threads 2";
  ASSERT_EQ(run_ledvae("train --model " + straight.string() + common).exit_code, 0);
  // Start the same run, kill -9 it once its first checkpoint exists, then resume.
  ASSERT_TRUE(testing::kill_ledvae_when({"train", "--model", killed.string(), "--epochs", "4", "--batch-size", "4", "--checkpoint-every", "1",
                                         "--threads", "2"},
                                        [&] { return fs::exists(killed / "checkpoint" / "state.json"); }, 30));
  const auto r = run_ledvae("train --model " + killed.string() + common + " --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Nothing the killed run was writing is left behind: no temporary files, no staged checkpoint, no lock.
  for (const fs::path& folder : {killed, killed.parent_path()})
    for (const auto& entry : fs::directory_iterator(folder)) {
      const std::string name = entry.path().filename().string();
      EXPECT_TRUE(name.find(".tmp-") == std::string::npos && name.find(".partial-") == std::string::npos &&
                  name.find(".lock") == std::string::npos)
          << entry.path();
    }
  const auto a = TrainedModel::load(straight), b = TrainedModel::load(killed);
  const std::vector<Vertices> meshes = {read_mesh(mesh(7)).V, read_mesh(mesh(8)).V};
  EXPECT_LT((a->encode(meshes) - b->encode(meshes)).cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace ledvae
