// The paper's other models: DIP-VAE-I and SD-VAE terms against hand computations, and their training.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <map>
#include <nlohmann/json.hpp>

#include "analysis/core/random.h"
#include "analysis/io/csv.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "encoder/losses.h"
#include "encoder/model_config.h"
#include "encoder/network.h"
#include "encoder/training_step.h"
#include "phantom_model.h"
#include "encoder/trained_model.h"
#include "encoder/trainer.h"
#include "studies/traversal_study.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;

// The GANs' training in the suite: 60 epochs of 10 batches of 8 on the phantom, the default settings (WGANs:
// the gradient penalty; with the reference's weight clipping the WGAN collapsed at this budget, README).
constexpr const char* kGanTestSettings = "--epochs 60 --batch-size 8 --threads 1";

torch::Tensor double_tensor(const std::vector<std::vector<double>>& rows) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(rows.size()), static_cast<int64_t>(rows[0].size())}, torch::kFloat64);
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t j = 0; j < rows[0].size(); ++j) t[static_cast<int64_t>(i)][static_cast<int64_t>(j)] = rows[i][j];
  return t;
}

TEST(DipVaeI, RegulariserEqualsAHandComputationInBothForms) {
  const std::vector<std::vector<double>> mu = {{0.5, -1.0, 2.0}, {1.5, 0.0, -0.5}, {-0.25, 0.75, 1.0}, {1.0, 1.0, 0.0}};
  const size_t b = mu.size(), l = mu[0].size();
  const double lambda_od = 10, lambda_d = 100;
  auto regulariser = [&](const std::vector<std::vector<double>>& centred, double divide) {
    double od = 0, d = 0;
    for (size_t i = 0; i < l; ++i)
      for (size_t j = 0; j < l; ++j) {
        double c = 0;
        for (size_t s = 0; s < b; ++s) c += centred[s][i] * centred[s][j];
        c /= divide;
        if (i == j) d += (c - 1) * (c - 1);
        else od += c * c;
      }
    return lambda_od * od + lambda_d * d;
  };
  // Standard: centred over the batch, covariance divided by B.
  std::vector<std::vector<double>> batch_centred = mu;
  for (size_t j = 0; j < l; ++j) {
    double mean = 0;
    for (size_t s = 0; s < b; ++s) mean += mu[s][j] / static_cast<double>(b);
    for (size_t s = 0; s < b; ++s) batch_centred[s][j] -= mean;
  }
  // Reference code: each row centred over its own latents, no division.
  std::vector<std::vector<double>> row_centred = mu;
  for (size_t s = 0; s < b; ++s) {
    double mean = 0;
    for (size_t j = 0; j < l; ++j) mean += mu[s][j] / static_cast<double>(l);
    for (size_t j = 0; j < l; ++j) row_centred[s][j] -= mean;
  }
  const torch::Tensor t = double_tensor(mu);
  EXPECT_NEAR(dip_vae_i_regulariser(t, lambda_od, lambda_d, DipCovariance::Batch).item<double>(),
              regulariser(batch_centred, static_cast<double>(b)), 1e-10);
  EXPECT_NEAR(dip_vae_i_regulariser(t, lambda_od, lambda_d, DipCovariance::Reference).item<double>(), regulariser(row_centred, 1.0),
              1e-9);
}

TEST(SdVae, SwapBuildsEveryPairWithTheRegionOfTheSecond) {
  // Three meshes of four vertices, mesh m's vertex v at (m, v, 10 m + v); the region is vertices 1 and 3.
  torch::Tensor x = torch::empty({3, 4, 3}, torch::kFloat64);
  for (int m = 0; m < 3; ++m)
    for (int v = 0; v < 4; ++v) {
      x[m][v][0] = m;
      x[m][v][1] = v;
      x[m][v][2] = 10 * m + v;
    }
  const torch::Tensor swapped = swap_region_batch(x, torch::tensor(std::vector<int64_t>{1, 3}, torch::kInt64));
  ASSERT_EQ(swapped.size(0), 9);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int v = 0; v < 4; ++v) {
        const int from = (v == 1 || v == 3) ? j : i;
        EXPECT_EQ(swapped[3 * i + j][v][0].item<double>(), from) << i << j << v;
        EXPECT_EQ(swapped[3 * i + j][v][1].item<double>(), v);
        EXPECT_EQ(swapped[3 * i + j][v][2].item<double>(), 10 * from + v);
      }
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(torch::equal(swapped[4 * i], x[i]));  // the originals at (B + 1) i
}

TEST(SdVae, ConsistencyEqualsTheHandLoopOverPairs) {
  const int64_t b = 3, latent = 5, first = 1, kappa = 2;
  torch::manual_seed(3);
  const torch::Tensor z = torch::randn({b * b, latent}, torch::kFloat64);
  auto squared = [&](int64_t p, int64_t q, bool own) {  // |z_part[p] - z_part[q]|^2, rows p and q of z
    double s = 0;
    for (int64_t k = 0; k < latent; ++k) {
      const bool in_region = k >= first && k < first + kappa;
      if (in_region != own) continue;
      const double d = z[p][k].item<double>() - z[q][k].item<double>();
      s += d * d;
    }
    return s;
  };
  const double margin_region = 0.5, margin_rest = 0.3;
  double expected = 0;
  for (int64_t a = 0; a < b; ++a)
    for (int64_t c2 = a + 1; c2 < b; ++c2)  // the pair (a, c2), a < c2
      for (int64_t c = 0; c < b; ++c) {
        const double lg = squared(c2 * b + c, a * b + c, true), dg = squared(c * b + c2, c * b + a, true);
        const double dr = squared(c2 * b + c, a * b + c, false), lr = squared(c * b + c2, c * b + a, false);
        expected += std::max(0.0, lg - dg + margin_region) + std::max(0.0, lr - dr + margin_rest);
      }
  expected /= static_cast<double>(b * b * b - b * b);
  EXPECT_NEAR(swap_consistency(z, b, first, kappa, margin_region, margin_rest).item<double>(), expected, 1e-10);
}

// DIP-VAE-I and SD-VAE train through the product, log their own term, resume, and load as models.
TEST(ModelFamily, DipVaeAndSdVaeTrainLogTheirTermAndLoad) {
  testing::ScratchDir dir;
  const fs::path prepared = testing::prepare_phantom_model(dir.path(), testing::phantom_population(40));
  for (const std::string arch : {"dip-vae-i", "sd-vae"}) {
    const fs::path model = dir.path() / arch;
    fs::copy(prepared, model, fs::copy_options::recursive);
    const auto r = run_ledvae("train --model " + model.string() + " --arch " + arch + " --epochs 2 --batch-size 4 --checkpoint-every 1");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const CsvTable log = read_csv(ModelDirectory(model).train_log_file());
    ASSERT_EQ(log.rows.size(), 2u);
    for (size_t e = 0; e < 2; ++e) {
      const double term = log.number(e, log.column("train_model_term"));
      EXPECT_TRUE(std::isfinite(term) && term > 0) << arch << " epoch " << e + 1 << ": " << term;
    }
    const nlohmann::json training = ModelDirectory(model).read_manifest().at("training");
    EXPECT_EQ(training.at("arch"), arch);
    EXPECT_EQ(training.at("eta1"), 0.0);
    EXPECT_EQ(training.at("eta2"), 0.0);
    EXPECT_EQ(training.contains("dip"), arch == "dip-vae-i");
    EXPECT_EQ(training.contains("consistency"), arch == "sd-vae");
    const auto loaded = TrainedModel::load(model);
    EXPECT_TRUE(loaded->has_sigma());
    const auto resumed = run_ledvae("train --model " + model.string() + " --epochs 3 --resume");
    EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
    EXPECT_NE(resumed.output.find("resuming after epoch 2"), std::string::npos) << resumed.output;
    EXPECT_EQ(read_csv(ModelDirectory(model).train_log_file()).rows.size(), 3u);
  }
  EXPECT_EQ(run_ledvae("train --model " + (dir.path() / "sd-vae").string() + " --arch sd-vae --batch-size 1").exit_code, 2);
  EXPECT_EQ(run_ledvae("train --model " + (dir.path() / "sd-vae").string() + " --arch dip-vae-i --eta1 1").exit_code, 2);
}

// Every iterative model stops on a non-finite loss with exit 4 and writes no weights: an absurd learning
// rate (both of a GAN's) overflows within the first iterations.
TEST(ModelFamily, DivergenceStopsEveryModelWithExitFourAndWritesNoWeights) {
  testing::ScratchDir dir;
  const fs::path prepared = testing::prepare_phantom_model(dir.path(), testing::phantom_population(30));
  for (const std::string arch : {"dip-vae-i", "sd-vae", "lsgan", "led-wgan"}) {
    const fs::path model = dir.path() / arch;
    fs::copy(prepared, model, fs::copy_options::recursive);
    ASSERT_FALSE(fs::exists(model / "network.pt"));  // prepared, never trained
    const auto r = run_ledvae("train --model " + model.string() + " --arch " + arch +
                              " --epochs 3 --batch-size 4 --lr 1e30 --critic-lr 1e30 --checkpoint-every 1");
    EXPECT_EQ(r.exit_code, 4) << arch << ": " << r.output;
    EXPECT_NE(r.output.find("training diverged at epoch 1, iteration"), std::string::npos) << arch << ": " << r.output;
    EXPECT_FALSE(fs::exists(model / "network.pt")) << arch;
    EXPECT_FALSE(ModelDirectory(model).read_manifest().contains("training")) << arch;
    EXPECT_FALSE(fs::exists(model / "checkpoint")) << arch;
  }
}

}  // namespace
}  // namespace ledvae

namespace ledvae {
namespace {

bool no_gradient(const std::vector<torch::Tensor>& params) {
  for (const auto& p : params)
    if (p.grad().defined() && p.grad().abs().max().item<float>() != 0.0f) return false;
  return true;
}
bool some_gradient(const std::vector<torch::Tensor>& params) { return !no_gradient(params); }
void clear_gradients(LedVaeNetwork& net) {
  for (auto& p : net->parameters()) p.mutable_grad() = torch::Tensor();
}

// What reaches which network, for both GAN losses: the generator's total (adversarial, LE, Laplacian)
// reaches G only, the critic's loss D only, and the LE term has exactly no gradient on D.
TEST(Gan, GradientRoutingOfTheGeneratorCriticAndLeTerms) {
  testing::ScratchDir dir;
  const fs::path model = testing::prepare_phantom_model(dir.path(), testing::phantom_population(30));
  const PreparedModel prepared = read_prepared_model(model);
  const LossTerms terms(prepared, torch::kCPU);
  for (const std::string arch : {"led-lsgan", "led-wgan"}) {
    TrainOptions o;
    o.arch = parse_arch(arch);
    o.early_stopping_patience = 0;
    o.gradient_penalty = arch == "led-wgan" ? 10 : 0;
    const ModelConfig config = resolve_model_config(prepared, o);
    EXPECT_GT(config.gan.eta, 0);
    torch::manual_seed(5);
    LedVaeNetwork net(prepared, config.shape);
    EXPECT_EQ(static_cast<bool>(net->critic_head), arch == "led-wgan");
    const int n = prepared.hierarchy.meshes[0].vertex_count();
    const torch::Tensor z = torch::randn({4, config.shape.latent}), real = torch::randn({4, n, 3});
    GanLosses l = gan_generator_losses(net, terms, z, torch::Tensor(), config.gan);
    // The LE term depends on G only: its gradient on every D parameter is exactly zero (unused).
    const std::vector<torch::Tensor> d_params = net->discriminator_parameters();
    const auto le_on_d = torch::autograd::grad({l.le}, d_params, {}, true, false, true);
    for (const auto& g : le_on_d) EXPECT_TRUE(!g.defined() || g.abs().max().item<float>() == 0.0f) << arch;
    clear_gradients(net);
    gan_generator_backward(net, l);
    EXPECT_TRUE(some_gradient(net->generator_parameters())) << arch;
    EXPECT_TRUE(no_gradient(net->discriminator_parameters())) << arch;
    clear_gradients(net);
    const torch::Tensor critic = gan_critic_loss(net, real, l.fake.detach(), config.gan, torch::rand({4}));
    EXPECT_TRUE(std::isfinite(critic.item<double>()));
    gan_critic_backward(net, critic);
    EXPECT_TRUE(some_gradient(net->discriminator_parameters())) << arch;
    EXPECT_TRUE(no_gradient(net->generator_parameters())) << arch;
  }
}

TrainOptions wgan_options(std::optional<double> gradient_penalty) {
  TrainOptions o;
  o.arch = Arch::Wgan;
  o.early_stopping_patience = 0;
  o.gradient_penalty = gradient_penalty;
  return o;
}

// WGAN-GP against finite differences, in double precision: the critic's input gradient (which the penalty
// takes the norm of) along random directions, and the penalty's gradient on the critic's weights (its double
// backward through the spiral layers' gathers) along a random direction of all of them.
TEST(Gan, GradientPenaltyMatchesFiniteDifferences) {
  testing::ScratchDir dir;
  const PreparedModel prepared = read_prepared_model(testing::prepare_phantom_model(dir.path(), testing::phantom_population(30)));
  const ModelConfig config = resolve_model_config(prepared, wgan_options(10));
  ASSERT_EQ(config.gan.gradient_penalty, 10);
  torch::manual_seed(3);
  LedVaeNetwork net(prepared, config.shape);
  // Module::to(dtype) would convert the spiral index buffers too: only the floating-point state goes to double.
  for (torch::Tensor p : net->parameters()) p.set_data(p.data().to(torch::kFloat64));
  for (torch::Tensor b : net->buffers())
    if (b.is_floating_point()) b.set_data(b.to(torch::kFloat64));
  const int n = prepared.hierarchy.meshes[0].vertex_count();
  const auto f64 = torch::TensorOptions().dtype(torch::kFloat64);
  const torch::Tensor real = torch::randn({2, n, 3}, f64), fake = torch::randn({2, n, 3}, f64);
  const torch::Tensor mix = torch::tensor({0.3, 0.8}, f64);
  GanWeights plain = config.gan;
  plain.gradient_penalty = 0;
  auto penalty = [&] { return (gan_critic_loss(net, real, fake, config.gan, mix) - gan_critic_loss(net, real, fake, plain, mix)); };

  // The input gradient at the interpolated meshes, by central differences along three directions.
  const torch::Tensor between = (mix.view({-1, 1, 1}) * real + (1 - mix.view({-1, 1, 1})) * fake).detach().requires_grad_(true);
  const torch::Tensor g = torch::autograd::grad({net->discriminate(between).sum()}, {between})[0];
  const double h = 1e-5;
  for (int k = 0; k < 3; ++k) {
    const torch::Tensor u = torch::randn({2, n, 3}, f64);
    torch::NoGradGuard no_grad;
    const double fd = ((net->discriminate(between + h * u).sum() - net->discriminate(between - h * u).sum()) / (2 * h)).item<double>();
    EXPECT_NEAR((g * u).sum().item<double>(), fd, 1e-6 * std::max(1.0, std::abs(fd))) << "direction " << k;
  }
  // The penalty's value is lambda mean_b (|grad_b| - 1)^2 of that gradient.
  const torch::Tensor norms = g.reshape({2, -1}).norm(2, 1);
  EXPECT_NEAR(penalty().item<double>(), 10 * (norms - 1).pow(2).mean().item<double>(), 1e-9);

  // Its gradient on the critic's weights (double backward) against the change of its value.
  std::vector<torch::Tensor> weights = net->discriminator_parameters();
  const std::vector<torch::Tensor> analytic = torch::autograd::grad({penalty()}, weights, {}, false, false, true);
  std::vector<torch::Tensor> direction;
  double predicted = 0;
  for (size_t i = 0; i < weights.size(); ++i) {
    direction.push_back(torch::randn_like(weights[i]));
    if (analytic[i].defined()) predicted += (analytic[i] * direction[i]).sum().item<double>();
  }
  auto shifted = [&](double step) {
    {
      torch::NoGradGuard no_grad;
      for (size_t i = 0; i < weights.size(); ++i) weights[i].add_(step * direction[i]);
    }
    const double value = penalty().item<double>();
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < weights.size(); ++i) weights[i].sub_(step * direction[i]);
    return value;
  };
  const double step = 1e-6;
  const double fd = (shifted(step) - shifted(-step)) / (2 * step);
  EXPECT_GT(std::abs(predicted), 1e-6);
  EXPECT_NEAR(predicted, fd, 1e-4 * std::abs(fd));
}

TEST(Gan, WeightClippingBoundsEveryCriticParameterAndLeavesTheGenerator) {
  testing::ScratchDir dir;
  const PreparedModel prepared = read_prepared_model(testing::prepare_phantom_model(dir.path(), testing::phantom_population(30)));
  LedVaeNetwork net(prepared, resolve_model_config(prepared, wgan_options(std::nullopt)).shape);
  const std::vector<torch::Tensor> before = [&] {
    std::vector<torch::Tensor> g;
    for (const auto& p : net->generator_parameters()) g.push_back(p.detach().clone());
    return g;
  }();
  clip_critic(net, 0.01);
  for (const auto& p : net->discriminator_parameters()) EXPECT_LE(p.abs().max().item<float>(), 0.01f);
  const std::vector<torch::Tensor> after = net->generator_parameters();
  for (size_t i = 0; i < after.size(); ++i) EXPECT_TRUE(torch::equal(before[i], after[i]));
}

}  // namespace
}  // namespace ledvae

namespace ledvae {
namespace {

// Mean vertex distance between the meshes of consecutive pairs (0, 1), (2, 3), ...: the paper's diversity.
double pair_diversity(const std::vector<Vertices>& meshes) {
  double sum = 0;
  size_t pairs = 0;
  for (size_t i = 0; i + 1 < meshes.size(); i += 2, ++pairs) sum += (meshes[i] - meshes[i + 1]).rowwise().norm().mean();
  return sum / static_cast<double>(pairs);
}

// A GAN and its LED variant train on the phantom without collapsing (samples at least half as diverse as
// the data, every logged loss finite), and the LE term makes the traversals local: the LED variant's
// in-region share is well above chance and above the vanilla GAN's.
void expect_gan_pair_trains(const std::string& vanilla) {
  testing::ScratchDir dir;
  // 120 subjects: 80 train, 20 val, 20 test.
  const fs::path prepared = testing::prepare_phantom_model(dir.path(), testing::phantom_population(120, 3));
  std::vector<Vertices> data;
  {
    const ModelDirectory m(prepared);
    const CoordinateCache cache(m.coordinates_file());
    for (long long row : m.split("train").cache_rows) data.push_back(cache.subject(row));
  }
  const double data_diversity = pair_diversity(data);
  std::map<std::string, double> share;
  for (const std::string& arch : {vanilla, "led-" + vanilla}) {
    const fs::path model = dir.path() / arch;
    fs::copy(prepared, model, fs::copy_options::recursive);
    const auto r = run_ledvae("train --model " + model.string() + " --arch " + arch + " " + kGanTestSettings);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const CsvTable log = read_csv(ModelDirectory(model).train_log_file());
    for (size_t e = 0; e < log.rows.size(); ++e)
      for (const char* column : {"train_total", "train_model_term", "train_critic", "val_total"})
        EXPECT_TRUE(std::isfinite(log.number(e, log.column(column)))) << arch << " epoch " << e + 1 << " " << column;
    const auto loaded = TrainedModel::load(model, Device::Cpu, 1);
    EXPECT_TRUE(loaded->fits_codes());
    Rng rng(7);
    Eigen::MatrixXd z(60, loaded->latent_size());
    for (Eigen::Index i = 0; i < z.size(); ++i) z.data()[i] = rng.normal();
    const std::vector<Vertices> samples = loaded->generate(z);
    const double diversity = pair_diversity(samples);
    EXPECT_GE(diversity, 0.5 * data_diversity) << arch << ": samples " << diversity << ", data " << data_diversity;
    // A GAN's encode fits the code: meshes it made itself come back far closer than samples are to each other.
    const std::vector<Vertices> made(samples.begin(), samples.begin() + 4);
    const std::vector<Vertices> refitted = loaded->generate(loaded->encode(made));
    double refit_error = 0;
    for (size_t m = 0; m < made.size(); ++m) refit_error += (refitted[m] - made[m]).rowwise().norm().mean() / static_cast<double>(made.size());
    std::printf("%s: refitted error %.5f, diversity %.5f\n", arch.c_str(), refit_error, diversity);
    EXPECT_LT(refit_error, 0.25 * diversity) << arch << ": refitted " << refit_error << ", diversity " << diversity;
    TraversalOptions t;
    t.model_dir = model;
    t.out = dir.path() / ("trav_" + arch);
    t.figure_size = 64;
    t.threads = 1;
    const TraversalResult traversal = run_traversals(t);
    share[arch] = traversal.summary.mean_in_region_share;
    std::printf("%s: diversity %.4f of the data's %.4f, in-region share %.3f (chance %.3f)\n", arch.c_str(), diversity, data_diversity,
                share[arch], traversal.summary.chance_share);
    if (arch != vanilla) {
      EXPECT_GT(share[arch], 3 * traversal.summary.chance_share) << arch;
      EXPECT_GT(share[arch], share[vanilla] + 0.1) << arch;
    }
  }
}

TEST(Gan, LsganAndLedLsganTrainWithoutCollapseAndTheLedOneIsLocal) { expect_gan_pair_trains("lsgan"); }
TEST(Gan, WganAndLedWganTrainWithoutCollapseAndTheLedOneIsLocal) { expect_gan_pair_trains("wgan"); }

}  // namespace
}  // namespace ledvae

namespace ledvae {
namespace {

// A GAN's checkpoint holds both optimisers: a resumed run ends where an uninterrupted one does.
TEST(Gan, ResumeReachesTheUninterruptedStateWithBothOptimisers) {
  testing::ScratchDir dir;
  const fs::path prepared = testing::prepare_phantom_model(dir.path(), testing::phantom_population(40));
  const fs::path straight = dir.path() / "straight", resumed = dir.path() / "resumed";
  fs::copy(prepared, straight, fs::copy_options::recursive);
  fs::copy(prepared, resumed, fs::copy_options::recursive);
  const std::string common = " --arch led-wgan --batch-size 4 --threads 1 --checkpoint-every 1";
  ASSERT_EQ(run_ledvae("train --model " + straight.string() + common + " --epochs 3").exit_code, 0);
  ASSERT_EQ(run_ledvae("train --model " + resumed.string() + common + " --epochs 2").exit_code, 0);
  EXPECT_TRUE(fs::exists(ModelDirectory::checkpoint_critic_optimiser(ModelDirectory(resumed).checkpoint_folder())));
  const auto r = run_ledvae("train --model " + resumed.string() + " --epochs 3 --resume --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Eigen::MatrixXd z = Eigen::MatrixXd::Zero(3, 33);
  z(1, 4) = 1.5;
  z(2, 20) = -2;
  const auto a = TrainedModel::load(straight, Device::Cpu, 1), b = TrainedModel::load(resumed, Device::Cpu, 1);
  ASSERT_EQ(a->latent_size(), 33);
  const std::vector<Vertices> ga = a->generate(z), gb = b->generate(z);
  for (size_t i = 0; i < ga.size(); ++i) EXPECT_LT((ga[i] - gb[i]).cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace ledvae
