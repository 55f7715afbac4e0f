// The network: gradient routing of the loss terms, gathers and pooling, save and load, the loss reductions
// and targets; the presets' loss weights.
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
#include "encoder/runtime.h"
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
    std::vector<torch::Tensor> routed, routed_generator;
    for (auto& p : net->encoder_parameters()) routed.push_back(p.grad().clone());
    for (auto& p : net->generator_parameters()) routed_generator.push_back(p.grad().defined() ? p.grad().clone() : torch::Tensor());
    const StepLosses b = compute_losses(net, terms, x, noise, config.weights);
    for (auto& p : net->parameters()) p.mutable_grad() = torch::Tensor();
    b.total.backward();
    const auto enc = net->encoder_parameters();
    for (size_t i = 0; i < enc.size(); ++i) EXPECT_TRUE(torch::equal(routed[i], enc[i].grad())) << i;
    // The generator's: the total's plus the LE term's own backward into the generator (the paper's two passes), up
    // to the order of the float sums (one weight pass of the summed gradients against two added).
    const StepLosses c = compute_losses(net, terms, x, noise, config.weights);
    for (auto& p : net->parameters()) p.mutable_grad() = torch::Tensor();
    torch::autograd::backward({config.weights.eta2 * c.le_generator}, {}, true, false, net->generator_parameters());
    c.total.backward();
    const auto gen = net->generator_parameters();
    ASSERT_EQ(gen.size(), routed_generator.size());
    for (size_t i = 0; i < gen.size(); ++i) {
      ASSERT_EQ(routed_generator[i].defined(), gen[i].grad().defined()) << i;
      if (!routed_generator[i].defined()) continue;
      const double scale = gen[i].grad().abs().max().item<double>();
      EXPECT_LE((routed_generator[i] - gen[i].grad()).abs().max().item<double>(), 1e-5 * scale) << i;
    }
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

// The blockwise spiral convolution against the whole gather and torch's Linear: values, first derivatives and
// the second derivatives a gradient penalty takes (create_graph), with blocks that do not divide the spiral's
// rows, and spirals that read a larger input than they write (a region copy's).
TEST(SpiralLinear, MatchesTheWholeGatherAndLinearToTheSecondDerivative) {
  torch::manual_seed(4);
  const int64_t batch = 3, inputs = 12, rows = 10, length = 4, channels = 5, outputs = 3;
  const torch::Tensor spiral_index = torch::randint(0, inputs, {rows * length}, torch::kInt64);
  const std::vector<int64_t> index(spiral_index.data_ptr<int64_t>(), spiral_index.data_ptr<int64_t>() + rows * length);
  const GatherTable table = make_gather_table(index, {});
  const torch::Tensor x = torch::randn({batch, inputs, channels}, torch::requires_grad());
  const torch::Tensor w = torch::randn({outputs, length * channels}, torch::requires_grad());
  const torch::Tensor b = torch::randn({outputs}, torch::requires_grad());
  const torch::Tensor g = torch::randn({batch, rows, outputs});
  const torch::Tensor reference = torch::linear(x.index_select(1, spiral_index).view({batch, rows, length * channels}), w, b);
  const auto reference_grads = torch::autograd::grad({reference}, {x, w, b}, {g}, true, true);
  const torch::Tensor reference_second = torch::autograd::grad({reference_grads[0].pow(2).sum()}, {w})[0];
  for (const int64_t block : {int64_t{3}, int64_t{0}}) {
    const torch::Tensor ours = spiral_linear(x, w, b, table, length, block);
    EXPECT_TRUE(torch::allclose(ours, reference, 1e-5, 1e-6)) << block;
    const auto grads = torch::autograd::grad({ours}, {x, w, b}, {g}, true);
    for (size_t k = 0; k < 3; ++k) EXPECT_TRUE(torch::allclose(grads[k], reference_grads[k], 1e-5, 1e-5)) << block << " " << k;
    const auto again = torch::autograd::grad({spiral_linear(x, w, b, table, length, block)}, {x, w, b}, {g}, true, true);
    const torch::Tensor second = torch::autograd::grad({again[0].pow(2).sum()}, {w})[0];
    EXPECT_TRUE(torch::allclose(second, reference_second, 1e-5, 1e-5)) << block;
  }
  // Without a bias, and through the module: a SpiralConv is this on its Linear's weight and bias.
  const torch::Tensor no_bias = spiral_linear(x, w, torch::Tensor(), table, length, 4);
  EXPECT_TRUE(torch::allclose(no_bias, reference - b, 1e-5, 1e-5));
}

// The convolution's pieces (a mesh's block of vertices) are fixed by the shapes, so one thread and two give the
// same values and gradients bitwise; and the kernels do run on the threads asked for (they did not: the encoder was
// compiled without OpenMP, so LibTorch's inline at::parallel_for ran every piece on the calling thread).
TEST(SpiralLinear, RunsOnTheThreadsAskedForWithTheSameResultsBitwise) {
  const int threads_before = torch::get_num_threads();
  torch::manual_seed(5);
  const int64_t batch = 5, inputs = 300, rows = 257, length = 9, channels = 16, outputs = 24;
  const torch::Tensor spiral_index = torch::randint(0, inputs, {rows * length}, torch::kInt64);
  const GatherTable table = make_gather_table(std::vector<int64_t>(spiral_index.data_ptr<int64_t>(), spiral_index.data_ptr<int64_t>() + rows * length), {});
  const torch::Tensor x = torch::randn({batch, inputs, channels}, torch::requires_grad());
  const torch::Tensor w = torch::randn({outputs, length * channels}, torch::requires_grad());
  const torch::Tensor b = torch::randn({outputs}, torch::requires_grad());
  const torch::Tensor g = torch::randn({batch, rows, outputs});
  std::vector<std::vector<torch::Tensor>> runs;
  for (const int threads : {1, 2}) {
    torch::set_num_threads(threads);
#if defined(__GNUC__) && !defined(__clang__)
    EXPECT_EQ(parallel_kernel_threads(), threads);
#endif
    const torch::Tensor y = spiral_linear(x, w, b, table, length, 40);  // 7 blocks a mesh, the last one short
    std::vector<torch::Tensor> run{y.detach()};
    for (const torch::Tensor& grad : torch::autograd::grad({y}, {x, w, b}, {g})) run.push_back(grad);
    runs.push_back(run);
  }
  torch::set_num_threads(threads_before);
  for (size_t k = 0; k < runs[0].size(); ++k) EXPECT_TRUE(torch::equal(runs[0][k], runs[1][k])) << k;
  const torch::Tensor reference = torch::linear(x.index_select(1, spiral_index).view({batch, rows, length * channels}), w, b);
  EXPECT_TRUE(torch::allclose(runs[0][0], reference, 1e-5, 1e-5));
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

// d mu_w / d x_v for every vertex v outside region w: exactly zero with the region-spiral and local
// encoders at any weights; not with the paper's spiral encoder (so the test can tell them apart).
TEST_F(TinyModel, RegionSpiralAndLocalCodesDependOnTheirRegionsVerticesOnly) {
  const PreparedModel m = read_prepared_model(model());
  const int vertices = m.hierarchy.meshes[0].vertex_count();
  for (EncoderKind kind : {EncoderKind::RegionSpiral, EncoderKind::Local, EncoderKind::Spiral}) {
    NetworkShape shape = model_config_from_manifest(m, model()).shape;
    shape.encoder = kind;
    torch::manual_seed(3);
    LedVaeNetwork net(m, shape);
    float largest_outside = 0, smallest_inside = 1e30f;
    int64_t offset = 0;
    for (const LocalEigenbasis& b : m.local_bases) {
      const torch::Tensor x = torch::randn({2, vertices, 3}).requires_grad_(true);
      const int64_t kappa = b.basis.cols();
      net->encode(x).first.narrow(1, offset, kappa).sum().backward();
      offset += kappa;
      const torch::Tensor per_vertex = x.grad().abs().sum(torch::IntArrayRef{0, 2});  // (N)
      torch::Tensor inside = torch::zeros({vertices}, torch::kBool);
      for (int v : b.vertices) inside[v] = true;
      largest_outside = std::max(largest_outside, per_vertex.masked_select(~inside).max().item<float>());
      smallest_inside = std::min(smallest_inside, per_vertex.masked_select(inside).sum().item<float>());
    }
    SCOPED_TRACE(encoder_kind_name(kind));
    EXPECT_GT(smallest_inside, 0.0f);
    if (kind == EncoderKind::Spiral) EXPECT_GT(largest_outside, 0.0f);
    else EXPECT_EQ(largest_outside, 0.0f);
  }
}

// The local encoder's posterior starts narrow (sigma about 0.1, network.cpp), the spiral encoder's at the
// reference's zero log-variance bias (sigma about 1).
TEST_F(TinyModel, TheLocalEncodersPosteriorStartsNarrow) {
  const PreparedModel m = read_prepared_model(model());
  const torch::Tensor x = torch::randn({8, m.hierarchy.meshes[0].vertex_count(), 3});
  for (EncoderKind kind : {EncoderKind::Local, EncoderKind::Spiral}) {
    NetworkShape shape = model_config_from_manifest(m, model()).shape;
    shape.encoder = kind;
    torch::manual_seed(5);
    LedVaeNetwork net(m, shape);
    torch::NoGradGuard no_grad;
    const double sigma = torch::exp(0.5 * net->encode(x).second).median().item<double>();
    if (kind == EncoderKind::Local) EXPECT_NEAR(sigma, 0.1, 0.05);
    else EXPECT_GT(sigma, 0.3);
  }
}

// led-vae's default encoder is recorded; a model trained before the choice (no "encoder") loads as spiral.
TEST_F(TinyModel, TheEncoderIsRecordedAndOldModelsLoadTheirs) {
  PreparedModel m = read_prepared_model(model());
  EXPECT_EQ(m.manifest.at("training").at("encoder"), "local");
  EXPECT_EQ(model_config_from_manifest(m, model()).shape.encoder, EncoderKind::Local);
  m.manifest["training"].erase("encoder");
  EXPECT_EQ(model_config_from_manifest(m, model()).shape.encoder, EncoderKind::Spiral);
  m.manifest["training"]["encoder"] = "conv";
  EXPECT_THROW(model_config_from_manifest(m, model()), InputError);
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
  EXPECT_EQ(d.shape.encoder, EncoderKind::Local);  // local codes by construction (docs/locality.md)
  EXPECT_EQ(d.hyperparameters.at("encoder"), "local");
  EXPECT_FALSE(ae.hyperparameters.contains("encoder"));
  TrainOptions given = led_vae;
  given.encoder = EncoderKind::Spiral;
  EXPECT_EQ(resolve_model_config(m, given).hyperparameters.at("encoder"), "spiral");
  given.arch = Arch::LedAe;
  EXPECT_THROW(resolve_model_config(m, given), UsageError);
  EXPECT_THROW(parse_encoder_kind("conv"), UsageError);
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
  EXPECT_EQ(r.shape.encoder, EncoderKind::Spiral);  // the paper's
  EXPECT_FALSE(r.hyperparameters.contains("warmup_epochs"));  // so that older checkpoints still resume
  EXPECT_FALSE(r.hyperparameters.contains("lr_decay_every"));
  TrainOptions vae = reference;
  vae.arch = Arch::Vae;
  EXPECT_EQ(resolve_model_config(m, vae).weights.alpha, 1.0);
  EXPECT_EQ(resolve_model_config(m, vae).weights.eta1, 0.0);
  vae.preset = TrainPreset::Default;
  EXPECT_EQ(resolve_model_config(m, vae).shape.encoder, EncoderKind::Spiral);  // the baseline keeps the paper's
  EXPECT_THROW(parse_train_preset("fast"), UsageError);
}

}  // namespace
}  // namespace ledvae
