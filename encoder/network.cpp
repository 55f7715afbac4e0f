#include "encoder/network.h"

#include <cmath>

#include "analysis/core/parallel.h"

namespace ledvae {

namespace {

// out[b, r, :] = sum_g w[s] x[b, index[s], :] over the slots s of row r, for contiguous float CPU
// tensors; index_select along dimension 1 with index_add_ as its backward is several times slower.
class ScaledGather : public torch::autograd::Function<ScaledGather> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, const GatherTable& t) {
    ctx->saved_data["vertices"] = x.size(1);
    ctx->saved_data["table"] = reinterpret_cast<int64_t>(&t);
    const torch::Tensor input = x.contiguous();
    const int64_t group = t.group, slots = t.index.size(0), rows = slots / group;
    if (!input.device().is_cpu() || input.scalar_type() != torch::kFloat) {
      torch::Tensor out = input.index_select(1, t.index.to(input.device()));
      if (t.weights.defined()) out = out * t.weights.to(input.device()).view({1, -1, 1});
      return group == 1 ? out : out.view({input.size(0), rows, group, input.size(2)}).sum(2);
    }
    const int64_t batch = input.size(0), vertices = input.size(1), channels = input.size(2);
    torch::Tensor out = torch::empty({batch, rows, channels}, input.options());
    const float* src = input.data_ptr<float>();
    float* dst = out.data_ptr<float>();
    const int64_t* index = t.index.data_ptr<int64_t>();
    const float* weight = t.weights.defined() ? t.weights.data_ptr<float>() : nullptr;
    at::parallel_for(0, batch * rows, 1024, [&](int64_t begin, int64_t end) {
      for (int64_t br = begin; br < end; ++br) {
        const int64_t b = br / rows, r = br % rows;
        const float* base = src + b * vertices * channels;
        float* to = dst + br * channels;
        if (!weight) {
          std::memcpy(to, base + index[r] * channels, sizeof(float) * channels);  // group == 1
          continue;
        }
        for (int64_t c = 0; c < channels; ++c) to[c] = 0.0f;
        for (int64_t g = 0; g < group; ++g) {
          const int64_t s = r * group + g;
          const float w = weight[s];
          const float* from = base + index[s] * channels;
          for (int64_t c = 0; c < channels; ++c) to[c] += w * from[c];
        }
      }
    });
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const int64_t vertices = ctx->saved_data["vertices"].toInt();
    const auto& t = *reinterpret_cast<const GatherTable*>(ctx->saved_data["table"].toInt());
    const torch::Tensor g = grads[0].contiguous();
    const int64_t batch = g.size(0), rows = g.size(1), channels = g.size(2), group = t.group;
    // A gradient that itself requires grad (create_graph: a gradient penalty differentiates this backward)
    // takes the generic, differentiable ops; the backward is linear in g, so nothing else needs them.
    if (!g.device().is_cpu() || g.scalar_type() != torch::kFloat || g.requires_grad()) {
      torch::Tensor per_slot = group == 1 ? g : g.repeat_interleave(group, 1);
      if (t.weights.defined()) per_slot = per_slot * t.weights.to(g.device()).view({1, -1, 1});
      torch::Tensor out = torch::zeros({batch, vertices, channels}, g.options());
      out.index_add_(1, t.index.to(g.device()), per_slot);
      return {out, torch::Tensor()};
    }
    // Each batch item is one task: read its slots in order (sequential in g) and accumulate into its
    // own output block, which stays in cache; no two tasks write the same memory, so the sums are
    // deterministic.
    torch::Tensor out = torch::zeros({batch, vertices, channels}, g.options());
    const float* src = g.data_ptr<float>();
    float* dst = out.data_ptr<float>();
    const int64_t* index = t.index.data_ptr<int64_t>();
    const int64_t slots = t.index.size(0);
    const float* weight = t.weights.defined() ? t.weights.data_ptr<float>() : nullptr;
    at::parallel_for(0, batch, 1, [&](int64_t begin, int64_t end) {
      for (int64_t b = begin; b < end; ++b) {
        const float* grad = src + b * rows * channels;
        float* o = dst + b * vertices * channels;
        for (int64_t s = 0; s < slots; ++s) {
          const float* from = grad + (s / group) * channels;
          float* to = o + index[s] * channels;
          const float w = weight ? weight[s] : 1.0f;
          for (int64_t c = 0; c < channels; ++c) to[c] += w * from[c];
        }
      }
    });
    return {out, torch::Tensor()};
  }
};

// The generic form of spiral_linear: the whole gather, then the Linear (differentiable to any order).
torch::Tensor gathered_linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias, const GatherTable& spiral,
                              int64_t length) {
  return torch::linear(scaled_gather(x, spiral).view({x.size(0), spiral.index.size(0) / length, length * x.size(2)}), weight, bias);
}

constexpr int64_t kSpiralBlockBytes = int64_t{4} << 20;

// rows (n, length * channels) = x[b, spiral(first + r, l)] for r < n: one batch item's block of gathered rows.
void gather_spiral_rows(const float* x_item, int64_t channels, const int64_t* spiral, int64_t length, int64_t first, int64_t n,
                        float* rows) {
  for (int64_t r = 0; r < n; ++r) {
    const int64_t* s = spiral + (first + r) * length;
    float* to = rows + r * length * channels;
    for (int64_t l = 0; l < length; ++l) std::memcpy(to + l * channels, x_item + s[l] * channels, sizeof(float) * channels);
  }
}

// dx_item[spiral(first + r, l)] += row_grads[r, l-th channel block]: the gather's adjoint for one batch item.
void scatter_spiral_rows(const float* row_grads, int64_t channels, const int64_t* spiral, int64_t length, int64_t first, int64_t n,
                         float* dx_item) {
  for (int64_t r = 0; r < n; ++r) {
    const float* from = row_grads + r * length * channels;
    const int64_t* s = spiral + (first + r) * length;
    for (int64_t l = 0; l < length; ++l) {
      float* to = dx_item + s[l] * channels;
      const float* f = from + l * channels;
      for (int64_t c = 0; c < channels; ++c) to[c] += f[c];
    }
  }
}

// The work is split into (batch item, block of vertices) pieces fixed by the shapes alone, never by the thread
// count, and each matrix product runs on one thread (BLAS is kept single-threaded, runtime.cpp) over pieces
// spread across LibTorch's threads: the results are the same bitwise on any number of threads.
class SpiralLinear : public torch::autograd::Function<SpiralLinear> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x_in, const torch::Tensor& weight_in,
                               const torch::Tensor& bias_in, const GatherTable& spiral, int64_t length, int64_t block) {
    const torch::Tensor x = x_in.contiguous();
    ctx->save_for_backward({x, weight_in, bias_in});
    ctx->saved_data["table"] = reinterpret_cast<int64_t>(&spiral);
    ctx->saved_data["length"] = length;
    ctx->saved_data["block"] = block;
    // Detached: LibTorch's worker threads do not inherit this thread's disabled grad mode.
    const torch::Tensor transposed = weight_in.detach().t(), bias = bias_in.detach();
    const int64_t batch = x.size(0), vertices = spiral.index.size(0) / length, channels = x.size(2), width = length * channels,
                  outputs = weight_in.size(0), blocks = (vertices + block - 1) / block;
    torch::Tensor out = torch::empty({batch, vertices, outputs}, x.options());
    const float* src = x.data_ptr<float>();
    const int64_t* index = spiral.index.data_ptr<int64_t>();
    at::parallel_for(0, batch * blocks, 1, [&](int64_t begin, int64_t end) {
      torch::Tensor rows = torch::empty({std::min(block, vertices), width}, x.options());
      for (int64_t piece = begin; piece < end; ++piece) {
        const int64_t b = piece / blocks, first = (piece % blocks) * block, n = std::min(block, vertices - first);
        torch::Tensor gathered = rows.narrow(0, 0, n);
        gather_spiral_rows(src + b * x.size(1) * channels, channels, index, length, first, n, gathered.data_ptr<float>());
        torch::Tensor y = out.select(0, b).narrow(0, first, n);
        torch::addmm_out(y, bias, gathered, transposed);
      }
    });
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &x = saved[0], &weight = saved[1], &bias = saved[2];
    const auto& spiral = *reinterpret_cast<const GatherTable*>(ctx->saved_data["table"].toInt());
    const int64_t length = ctx->saved_data["length"].toInt(), block = ctx->saved_data["block"].toInt();
    if (torch::GradMode::is_enabled()) {  // create_graph: the backward is differentiated in turn
      const torch::Tensor g = grads[0];
      const torch::Tensor gathered = scaled_gather(x, spiral).view({x.size(0), g.size(1), length * x.size(2)});
      const torch::Tensor per_slot = torch::matmul(g, weight).view({x.size(0), g.size(1) * length, x.size(2)});
      const torch::Tensor dx = torch::zeros_like(x).index_add(1, spiral.index, per_slot);
      const torch::Tensor dw = torch::matmul(g.reshape({-1, g.size(2)}).t(), gathered.reshape({-1, gathered.size(2)}));
      return {dx, dw, bias.defined() ? g.sum(at::IntArrayRef{0, 1}) : torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
    }
    const torch::Tensor g = grads[0].contiguous(), w = weight.detach();
    const int64_t batch = x.size(0), vertices = g.size(1), channels = x.size(2), width = length * channels, outputs = weight.size(0);
    // Only what the pass asks for: no weight gradient in a pass to the code alone (the routing's first), no input
    // gradient for the mesh itself (the encoder's first convolution).
    const bool want_x = ctx->needs_input_grad(0), want_w = ctx->needs_input_grad(1);
    torch::Tensor dx = want_x ? torch::zeros_like(x, torch::MemoryFormat::Contiguous) : torch::Tensor();
    // One weight gradient per batch item, summed in item order afterwards: a sum that does not depend on the threads.
    torch::Tensor dw_items = want_w ? torch::zeros({batch, outputs, width}, x.options()) : torch::Tensor();
    const float* src = x.data_ptr<float>();
    const int64_t* index = spiral.index.data_ptr<int64_t>();
    if (want_x || want_w) at::parallel_for(0, batch, 1, [&](int64_t begin, int64_t end) {
      torch::Tensor rows = torch::empty({std::min(block, vertices), width}, x.options());
      torch::Tensor row_grads = torch::empty_like(rows);
      for (int64_t b = begin; b < end; ++b) {
        for (int64_t first = 0; first < vertices; first += block) {
          const int64_t n = std::min(block, vertices - first);
          const torch::Tensor g_block = g.select(0, b).narrow(0, first, n);
          if (want_w) {
            torch::Tensor gathered = rows.narrow(0, 0, n);
            gather_spiral_rows(src + b * x.size(1) * channels, channels, index, length, first, n, gathered.data_ptr<float>());
            torch::Tensor dw_b = dw_items.select(0, b);
            dw_b.addmm_(g_block.t(), gathered);
          }
          if (want_x) {
            torch::Tensor gathered_grad = row_grads.narrow(0, 0, n);
            torch::mm_out(gathered_grad, g_block, w);
            scatter_spiral_rows(gathered_grad.data_ptr<float>(), channels, index, length, first, n,
                                dx.data_ptr<float>() + b * x.size(1) * channels);
          }
        }
      }
    });
    torch::Tensor dw;
    if (want_w) {
      dw = dw_items.select(0, 0).clone();
      for (int64_t b = 1; b < batch; ++b) dw.add_(dw_items.select(0, b));
    }
    const torch::Tensor db = bias.defined() && ctx->needs_input_grad(2) ? g.sum(at::IntArrayRef{0, 1}) : torch::Tensor();
    return {dx, dw, db, torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor spiral_linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias, const GatherTable& spiral,
                            int64_t length, int64_t block_vertices) {
  // (A custom Function cannot take an undefined input: a bias-free product takes the generic ops; every SpiralConv has one.)
  if (!x.device().is_cpu() || x.scalar_type() != torch::kFloat || !bias.defined()) return gathered_linear(x, weight, bias, spiral, length);
  const int64_t width = length * x.size(2) * static_cast<int64_t>(sizeof(float));
  const int64_t block = block_vertices > 0 ? block_vertices : std::max<int64_t>(1, kSpiralBlockBytes / std::max<int64_t>(1, width));
  return SpiralLinear::apply(x, weight, bias, spiral, length, block);
}

GatherTable make_gather_table(const std::vector<int64_t>& index, const std::vector<float>& weights, int64_t group) {
  GatherTable t;
  t.group = group;
  const int64_t slots = static_cast<int64_t>(index.size());
  t.index = torch::from_blob(const_cast<int64_t*>(index.data()), {slots}, torch::kInt64).clone();
  if (!weights.empty()) t.weights = torch::from_blob(const_cast<float*>(weights.data()), {slots}, torch::kFloat).clone();
  return t;
}

torch::Tensor scaled_gather(const torch::Tensor& x, const GatherTable& table) { return ScaledGather::apply(x, table); }

SpiralConvImpl::SpiralConvImpl(int in_channels, int out_channels, const Spirals& spirals)
    : length_(static_cast<int>(spirals.cols())) {
  std::vector<int64_t> index(spirals.data(), spirals.data() + spirals.size());
  table_ = make_gather_table(index, {});
  register_buffer("spirals", table_.index);
  layer = register_module("layer", torch::nn::Linear(in_channels * length_, out_channels));
}

torch::Tensor SpiralConvImpl::forward(const torch::Tensor& x) {
  return spiral_linear(x, layer->weight, layer->bias, table_, length_);
}

PoolImpl::PoolImpl(const std::vector<int64_t>& index, const std::vector<float>& weights, int64_t outputs) {
  const int64_t per_output = static_cast<int64_t>(index.size()) / outputs;
  table_ = make_gather_table(index, per_output == 1 ? std::vector<float>() : weights, per_output);
  register_buffer("indices", table_.index);
  if (table_.weights.defined()) register_buffer("weights", table_.weights);
}

Pool down_pool(const std::vector<int>& kept) {
  std::vector<int64_t> index(kept.begin(), kept.end());
  return Pool(index, std::vector<float>(), static_cast<int64_t>(kept.size()));
}

Pool up_pool(const Eigen::SparseMatrix<double>& U) {
  const Eigen::SparseMatrix<double, Eigen::RowMajor> rows = U;
  std::vector<int64_t> index;
  std::vector<float> weights;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    int k = 0;
    int64_t first = -1;
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(rows, r); it && k < 3; ++it, ++k) {
      if (first < 0) first = it.col();
      index.push_back(it.col());
      weights.push_back(static_cast<float>(it.value()));
    }
    for (; k < 3; ++k) {  // kept vertices have a single 1: pad with zero weights
      index.push_back(first);
      weights.push_back(0.0f);
    }
  }
  return Pool(index, weights, rows.rows());
}

torch::Tensor PoolImpl::forward(const torch::Tensor& x) { return scaled_gather(x, table_); }

LedVaeNetworkImpl::LedVaeNetworkImpl(const PreparedModel& model, const NetworkShape& shape) : shape_(shape) {
  const int levels = static_cast<int>(model.hierarchy.levels.size());
  if (static_cast<int>(shape.channels.size()) != levels)
    throw std::invalid_argument("network: " + std::to_string(shape.channels.size()) + " channel counts for " +
                                std::to_string(levels) + " hierarchy levels");
  encoder_convs = register_module("encoder_convs", torch::nn::ModuleList());
  encoder_pools = register_module("encoder_pools", torch::nn::ModuleList());
  generator_convs = register_module("generator_convs", torch::nn::ModuleList());
  generator_pools = register_module("generator_pools", torch::nn::ModuleList());
  coarsest_vertices_ = model.hierarchy.levels.back().mesh.vertex_count();
  vertices_ = static_cast<int>(model.mean.rows());
  const int flat = coarsest_vertices_ * shape.channels.back();
  if (shape.encoder == EncoderKind::Local) {
    local_mu = register_module("local_mu", torch::nn::ModuleList());
    local_logvar = register_module("local_logvar", torch::nn::ModuleList());
    int latents = 0;
    for (const LocalEigenbasis& b : model.local_bases) {
      const int inputs = 3 * static_cast<int>(b.vertices.size()), kappa = static_cast<int>(b.basis.cols());
      local_mu->push_back(torch::nn::Linear(inputs, kappa));
      if (shape.variational) local_logvar->push_back(torch::nn::Linear(inputs, kappa));
      region_vertices_.push_back(torch::tensor(std::vector<int64_t>(b.vertices.begin(), b.vertices.end()), torch::kInt64));
      latents += kappa;
    }
    if (latents != shape.latent)
      throw std::invalid_argument("network: the regions' kappa sum to " + std::to_string(latents) + ", the latent size is " +
                                  std::to_string(shape.latent));
  } else if (shape.encoder == EncoderKind::RegionSpiral) {
    build_region_spiral_encoder(model);
  } else {
    int in = 3;
    for (int l = 0; l < levels; ++l) {
      encoder_convs->push_back(SpiralConv(in, shape.channels[l], model.spirals[l]));
      encoder_pools->push_back(down_pool(model.hierarchy.levels[l].kept));
      in = shape.channels[l];
    }
    mu_head = register_module("mu_head", torch::nn::Linear(flat, shape.latent));
    if (shape.variational) logvar_head = register_module("logvar_head", torch::nn::Linear(flat, shape.latent));
  }
  generator_input = register_module("generator_input", torch::nn::Linear(shape.latent, flat));
  for (int l = levels - 1; l >= 0; --l) {
    generator_pools->push_back(up_pool(model.hierarchy.levels[l].up));
    const int from = l == levels - 1 ? shape.channels[levels - 1] : shape.channels[l + 1];
    generator_convs->push_back(SpiralConv(from, shape.channels[l], model.spirals[l]));
  }
  output_conv = register_module("output_conv", SpiralConv(shape.channels[0], 3, model.spirals[0]));
  if (shape.generator == GeneratorKind::LinearSpiral)
    generator_linear = register_module("generator_linear", torch::nn::Linear(torch::nn::LinearOptions(shape.latent, 3 * vertices_).bias(false)));
  // Every parameter: xavier-uniform weights, zero biases (as the authors' reference implementation).
  for (auto& p : named_parameters()) {
    if (p.key().find("bias") != std::string::npos) torch::nn::init::zeros_(p.value());
    else torch::nn::init::xavier_uniform_(p.value());
  }
  if (shape.critic) critic_head = register_module("critic_head", torch::nn::Linear(shape.latent, 1));  // default init
  // The local encoder's posterior starts narrow (sigma 0.1 of a code sd). Its heads read 1/sqrt(inputs)-scaled
  // vertices, so an Adam step moves the log-variance by about the learning rate, mostly through the bias:
  // from the reference's zero bias (sigma 1, as wide as the codes) it was still at a median sigma of 0.43
  // after 24 epochs, and the generator had learned from codes drowned in noise (docs/locality.md).
  if (shape.encoder == EncoderKind::Local && shape.variational) {
    torch::NoGradGuard no_grad;
    for (const auto& head : *local_logvar) head->as<torch::nn::Linear>()->bias.fill_(std::log(0.01));
  }
  // The linear path starts at zero, so that the untrained generator is the paper's.
  if (generator_linear) {
    torch::NoGradGuard no_grad;
    generator_linear->weight.zero_();
  }
}

void LedVaeNetworkImpl::build_region_spiral_encoder(const PreparedModel& model) {
  std::vector<std::vector<int>> regions;
  for (const LocalEigenbasis& b : model.local_bases) regions.push_back(b.vertices);
  const RegionSpiralLayout layout = region_spiral_layout(model.hierarchy, model.spirals, regions);
  region_gather_ = make_gather_table(std::vector<int64_t>(layout.gather.begin(), layout.gather.end()), {});
  register_buffer("region_gather", region_gather_.index);
  int in = 3;
  for (size_t l = 0; l < layout.levels.size(); ++l) {
    encoder_convs->push_back(SpiralConv(in, shape_.channels[l], layout.levels[l].spirals));
    encoder_pools->push_back(down_pool(layout.levels[l].kept));
    in = shape_.channels[l];
  }
  local_mu = register_module("local_mu", torch::nn::ModuleList());
  local_logvar = register_module("local_logvar", torch::nn::ModuleList());
  int latents = 0;
  for (size_t r = 0; r < model.local_bases.size(); ++r) {
    const int stage = layout.head_stage[r], region = static_cast<int>(r);
    const int channels = shape_.channels[static_cast<size_t>(std::max(0, stage - 1))];
    const int kappa = static_cast<int>(model.local_bases[r].basis.cols()), inputs = layout.head_vertices(region) * channels;
    local_mu->push_back(torch::nn::Linear(inputs, kappa));
    if (shape_.variational) local_logvar->push_back(torch::nn::Linear(inputs, kappa));
    head_stage_.push_back(stage);
    head_offset_.push_back(layout.stage_offsets[static_cast<size_t>(stage)][r]);
    head_count_.push_back(layout.head_vertices(region));
    latents += kappa;
  }
  if (latents != shape_.latent)
    throw std::invalid_argument("network: the regions' kappa sum to " + std::to_string(latents) + ", the latent size is " +
                                std::to_string(shape_.latent));
}

namespace {
// ELU in place on a convolution's fresh output: its backward then reads the result (grad * (y + 1) below zero)
// instead of recomputing exp of the input, about 30 ms for a (16, 5023, 64) activation in LibTorch 1.13 against
// under 1 ms, and the input's copy is not kept. The convolution's own backward needs only its input.
torch::Tensor activate(torch::Tensor conv_output) { return torch::elu_(conv_output); }
}  // namespace

// Each region's head reads its own copy's features at its stage; no copy's features mix with another's.
std::pair<torch::Tensor, torch::Tensor> LedVaeNetworkImpl::encode_regions(const torch::Tensor& x) {
  const int64_t batch = x.size(0);
  std::vector<torch::Tensor> stages;
  torch::Tensor h = scaled_gather(x, region_gather_);
  for (size_t l = 0; l < encoder_convs->size(); ++l) {
    h = activate(encoder_convs[l]->as<SpiralConv>()->forward(h));
    if (l == 0) stages.push_back(h);
    h = encoder_pools[l]->as<Pool>()->forward(h);
    stages.push_back(h);
  }
  std::vector<torch::Tensor> mu, logvar;
  for (size_t r = 0; r < head_stage_.size(); ++r) {
    const torch::Tensor f = stages[static_cast<size_t>(head_stage_[r])].narrow(1, head_offset_[r], head_count_[r]).reshape({batch, -1});
    mu.push_back(local_mu[r]->as<torch::nn::Linear>()->forward(f));
    if (shape_.variational) logvar.push_back(local_logvar[r]->as<torch::nn::Linear>()->forward(f));
  }
  return {torch::cat(mu, 1), shape_.variational ? torch::cat(logvar, 1) : torch::Tensor()};
}

std::pair<torch::Tensor, torch::Tensor> LedVaeNetworkImpl::encode(const torch::Tensor& x) {
  if (shape_.encoder == EncoderKind::RegionSpiral) return encode_regions(x);
  if (shape_.encoder == EncoderKind::Local) {
    std::vector<torch::Tensor> mu, logvar;
    for (size_t r = 0; r < region_vertices_.size(); ++r) {
      // Scaled by 1/sqrt(inputs): an Adam step then moves the output by about lr * sqrt(inputs) instead of
      // lr * inputs, which diverged on regions of thousands of coordinates.
      const torch::Tensor h = x.index_select(1, region_vertices_[r].to(x.device())).reshape({x.size(0), -1}) *
                              (1.0 / std::sqrt(static_cast<double>(3 * region_vertices_[r].size(0))));
      mu.push_back(local_mu[r]->as<torch::nn::Linear>()->forward(h));
      if (shape_.variational) logvar.push_back(local_logvar[r]->as<torch::nn::Linear>()->forward(h));
    }
    return {torch::cat(mu, 1), shape_.variational ? torch::cat(logvar, 1) : torch::Tensor()};
  }
  torch::Tensor h = x;
  for (size_t l = 0; l < encoder_convs->size(); ++l) {
    h = activate(encoder_convs[l]->as<SpiralConv>()->forward(h));
    h = encoder_pools[l]->as<Pool>()->forward(h);
  }
  h = h.reshape({h.size(0), -1});
  return {mu_head(h), shape_.variational ? logvar_head(h) : torch::Tensor()};
}

torch::Tensor LedVaeNetworkImpl::generate(const torch::Tensor& z) {
  torch::Tensor h = generator_input(z).view({z.size(0), coarsest_vertices_, shape_.channels.back()});
  for (size_t k = 0; k < generator_convs->size(); ++k) {
    h = generator_pools[k]->as<Pool>()->forward(h);
    h = activate(generator_convs[k]->as<SpiralConv>()->forward(h));
  }
  torch::Tensor out = output_conv(h);
  if (generator_linear) out = out + generator_linear(z).view({z.size(0), vertices_, 3});
  return out;
}

std::vector<torch::Tensor> LedVaeNetworkImpl::encoder_parameters() {
  std::vector<torch::Tensor> out;
  if (shape_.encoder == EncoderKind::RegionSpiral)
    for (auto& p : encoder_convs->parameters()) out.push_back(p);
  if (shape_.encoder != EncoderKind::Spiral) {
    for (auto& p : local_mu->parameters()) out.push_back(p);
    if (shape_.variational)
      for (auto& p : local_logvar->parameters()) out.push_back(p);
    return out;
  }
  for (auto& p : encoder_convs->parameters()) out.push_back(p);
  for (auto& p : mu_head->parameters()) out.push_back(p);
  if (shape_.variational)
    for (auto& p : logvar_head->parameters()) out.push_back(p);
  return out;
}

std::vector<torch::Tensor> LedVaeNetworkImpl::generator_parameters() {
  std::vector<torch::Tensor> out;
  for (auto& p : generator_input->parameters()) out.push_back(p);
  for (auto& p : generator_convs->parameters()) out.push_back(p);
  for (auto& p : output_conv->parameters()) out.push_back(p);
  if (generator_linear)
    for (auto& p : generator_linear->parameters()) out.push_back(p);
  return out;
}

torch::Tensor LedVaeNetworkImpl::discriminate(const torch::Tensor& x) {
  const torch::Tensor d = encode(x).first;
  return critic_head ? critic_head(torch::elu(d)) : d;
}

std::vector<torch::Tensor> LedVaeNetworkImpl::discriminator_parameters() {
  std::vector<torch::Tensor> out = encoder_parameters();
  if (critic_head)
    for (auto& p : critic_head->parameters()) out.push_back(p);
  return out;
}

}  // namespace ledvae
