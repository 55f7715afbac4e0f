// LibTorch LED-VAE networks (SpiralNet++, Gong et al. 2019). Tensors are (B, N, C), standardised.
// SpiralConv: gather x[:, spirals] -> (B, N, L*C_in), spiral-position-major, then one Linear.
// Pool: out[:, r] = sum_k w[r, k] x[:, idx[r, k]] (D: one index with weight 1; U: three barycentric).
// Internal to led_encoder (it includes torch): studies use the torch-free bundle and trainer headers.
#pragma once
#include <torch/torch.h>

#include <vector>

#include "analysis/geometry/region_spirals.h"
#include "analysis/shape/model_directory.h"
#include "encoder/encoder_kind.h"

namespace ledvae {

// A gather x[:, index], optionally scaled per slot and summed over groups of `group` consecutive slots.
struct GatherTable {
  torch::Tensor index;            // (S) int64: source vertex of each slot
  torch::Tensor weights;          // (S) float, or undefined for all ones
  int64_t group = 1;              // output row r = sum of slots r*group .. r*group + group - 1
};
GatherTable make_gather_table(const std::vector<int64_t>& index, const std::vector<float>& weights, int64_t group = 1);
// (B, N, C) -> (B, S / group, C); float CPU tensors use a hand-written kernel and backward (index_select
// on dimension 1 with index_add_ as its backward is several times slower), other tensors generic ops.
torch::Tensor scaled_gather(const torch::Tensor& x, const GatherTable& table);

// A spiral convolution's gather and Linear in one: y[b, v] = bias + W [x[b, s(v, 0)], ..., x[b, s(v, L-1)]], with
// `spiral` the gather of the (N x L) row-major spiral indices. Float CPU tensors are done one mesh's `block_vertices`
// vertices at a time (0: blocks of about 4 MiB of gathered rows), the blocks spread over LibTorch's threads, so the
// (B, N, L*C) gathered activations are never whole in memory: the backward pass keeps x and gathers each block again
// (the weight gradient needs it); the results do not depend on the thread count. Other tensors,
// and a backward pass that is itself differentiated (create_graph: the WGAN gradient penalty), take generic ops.
torch::Tensor spiral_linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias, const GatherTable& spiral,
                            int64_t length, int64_t block_vertices = 0);

class SpiralConvImpl : public torch::nn::Module {
 public:
  SpiralConvImpl(int in_channels, int out_channels, const Spirals& spirals);
  torch::Tensor forward(const torch::Tensor& x);
  int64_t rows() const { return table_.index.size(0) / length_; }  // the vertices it writes
  torch::nn::Linear layer{nullptr};

 private:
  GatherTable table_;
  int length_;
};
TORCH_MODULE(SpiralConv);

class PoolImpl : public torch::nn::Module {
 public:
  // index and weights: `outputs` groups of equal size (1 for D, 3 for U).
  PoolImpl(const std::vector<int64_t>& index, const std::vector<float>& weights, int64_t outputs);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  GatherTable table_;
};
TORCH_MODULE(Pool);
Pool down_pool(const std::vector<int>& kept);
Pool up_pool(const Eigen::SparseMatrix<double>& U);

// The generator: the paper's spiral network, or (beyond the paper) a linear map from the code to every
// vertex plus that spiral network, which then learns only what the linear map cannot say. The local
// eigenprojections are linear in the shape, so the linear map alone reaches the linear read-out ceiling
// in a few epochs, where the spiral path alone needs hundreds (README: "A model that learns on a CPU budget").
enum class GeneratorKind { Spiral, LinearSpiral };

struct NetworkShape {
  std::vector<int> channels;  // per level, e.g. 32, 32, 32, 64
  int latent = 60;
  bool variational = true;    // logvar head
  EncoderKind encoder = EncoderKind::Spiral;
  GeneratorKind generator = GeneratorKind::Spiral;
  // A GAN's network: the encoder (not variational) is the discriminator D (B, latent); with critic, the
  // WGAN critic C = D followed by ELU and Linear(latent -> 1) in PyTorch's default initialisation (the
  // reference's; the paper calls it D with a one-unit last layer).
  bool critic = false;
};

class LedVaeNetworkImpl : public torch::nn::Module {
 public:
  LedVaeNetworkImpl(const PreparedModel& model, const NetworkShape& shape);
  // mu and logvar (logvar undefined for a non-variational network).
  std::pair<torch::Tensor, torch::Tensor> encode(const torch::Tensor& x);
  torch::Tensor generate(const torch::Tensor& z);
  std::vector<torch::Tensor> encoder_parameters();
  std::vector<torch::Tensor> generator_parameters();
  // A GAN's discriminator output: D(x) (B, latent), or C(x) (B, 1) with a critic head.
  torch::Tensor discriminate(const torch::Tensor& x);
  std::vector<torch::Tensor> discriminator_parameters();  // the encoder's and the critic head's
  const NetworkShape& shape() const { return shape_; }

  torch::nn::ModuleList encoder_convs, encoder_pools, generator_convs, generator_pools;
  torch::nn::ModuleList local_mu, local_logvar;  // EncoderKind::Local and RegionSpiral: one Linear per region
  torch::nn::Linear mu_head{nullptr}, logvar_head{nullptr}, generator_input{nullptr};
  torch::nn::Linear generator_linear{nullptr};  // GeneratorKind::LinearSpiral: latent -> 3 V, no bias
  torch::nn::Linear critic_head{nullptr};       // NetworkShape::critic: latent -> 1
  SpiralConv output_conv{nullptr};

 private:
  NetworkShape shape_;
  int coarsest_vertices_ = 0, vertices_ = 0;
  std::vector<torch::Tensor> region_vertices_;  // EncoderKind::Local: (N_w) int64 per region
  // EncoderKind::RegionSpiral: the gather of every region's copy of its vertices, and per region the
  // stage its head reads (the layout's head_stage) with the copy's first entry and size there.
  GatherTable region_gather_;
  std::vector<int> head_stage_, head_offset_, head_count_;

  std::pair<torch::Tensor, torch::Tensor> encode_regions(const torch::Tensor& x);
  void build_region_spiral_encoder(const PreparedModel& model);
};
TORCH_MODULE(LedVaeNetwork);

}  // namespace ledvae
