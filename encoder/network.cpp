#include "encoder/network.h"

#include "analysis/parallel.h"

namespace ledvae {

namespace {

// Reverse index of a gather: for every source vertex, the flat slots that read it (CSR, slots ascending).
void reverse_index(const int64_t* index, int64_t slots, int64_t vertices, torch::Tensor* offsets, torch::Tensor* order) {
  std::vector<int64_t> count(static_cast<size_t>(vertices) + 1, 0);
  for (int64_t s = 0; s < slots; ++s) ++count[index[s] + 1];
  for (int64_t v = 0; v < vertices; ++v) count[v + 1] += count[v];
  *offsets = torch::from_blob(count.data(), {vertices + 1}, torch::kInt64).clone();
  std::vector<int64_t> fill(count.begin(), count.end() - 1), out(static_cast<size_t>(slots));
  for (int64_t s = 0; s < slots; ++s) out[fill[index[s]]++] = s;
  *order = torch::from_blob(out.data(), {slots}, torch::kInt64).clone();
}

// out[b, s, :] = w[s] * x[b, index[s], :] for contiguous float CPU tensors; the backward sums, for each
// source vertex, the weighted gradients of the slots that read it (no atomics, deterministic).
// index_select along dimension 1 and its index_add_ backward are an order of magnitude slower here.
class ScaledGather : public torch::autograd::Function<ScaledGather> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, const GatherTable& t) {
    ctx->saved_data["vertices"] = x.size(1);
    ctx->saved_data["table"] = reinterpret_cast<int64_t>(&t);
    const torch::Tensor input = x.contiguous();
    if (!input.device().is_cpu() || input.scalar_type() != torch::kFloat) {
      torch::Tensor out = input.index_select(1, t.index.to(input.device()));
      return t.weights.defined() ? out * t.weights.to(input.device()).view({1, -1, 1}) : out;
    }
    const int64_t batch = input.size(0), vertices = input.size(1), channels = input.size(2), slots = t.index.size(0);
    torch::Tensor out = torch::empty({batch, slots, channels}, input.options());
    const float* src = input.data_ptr<float>();
    float* dst = out.data_ptr<float>();
    const int64_t* index = t.index.data_ptr<int64_t>();
    const float* weight = t.weights.defined() ? t.weights.data_ptr<float>() : nullptr;
    at::parallel_for(0, batch * slots, 1024, [&](int64_t begin, int64_t end) {
      for (int64_t bs = begin; bs < end; ++bs) {
        const int64_t b = bs / slots, s = bs % slots;
        const float* from = src + (b * vertices + index[s]) * channels;
        float* to = dst + bs * channels;
        if (weight) {
          const float w = weight[s];
          for (int64_t c = 0; c < channels; ++c) to[c] = w * from[c];
        } else {
          std::memcpy(to, from, sizeof(float) * channels);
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
    const int64_t batch = g.size(0), slots = g.size(1), channels = g.size(2);
    torch::Tensor out = torch::zeros({batch, vertices, channels}, g.options());
    if (!g.device().is_cpu() || g.scalar_type() != torch::kFloat) {
      const torch::Tensor weighted = t.weights.defined() ? g * t.weights.to(g.device()).view({1, -1, 1}) : g;
      out.index_add_(1, t.index.to(g.device()), weighted);
      return {out, torch::Tensor()};
    }
    const float* src = g.data_ptr<float>();
    float* dst = out.data_ptr<float>();
    const int64_t* offsets = t.reverse_offsets.data_ptr<int64_t>();
    const int64_t* order = t.reverse_slots.data_ptr<int64_t>();
    const float* weight = t.weights.defined() ? t.weights.data_ptr<float>() : nullptr;
    at::parallel_for(0, batch * vertices, 256, [&](int64_t begin, int64_t end) {
      for (int64_t bv = begin; bv < end; ++bv) {
        const int64_t b = bv / vertices, v = bv % vertices;
        float* o = dst + bv * channels;
        const float* base = src + b * slots * channels;
        for (int64_t k = offsets[v]; k < offsets[v + 1]; ++k) {
          const float* s = base + order[k] * channels;
          const float w = weight ? weight[order[k]] : 1.0f;
          for (int64_t c = 0; c < channels; ++c) o[c] += w * s[c];
        }
      }
    });
    return {out, torch::Tensor()};
  }
};

}  // namespace

GatherTable make_gather_table(const std::vector<int64_t>& index, const std::vector<float>& weights, int64_t vertices) {
  GatherTable t;
  const int64_t slots = static_cast<int64_t>(index.size());
  t.index = torch::from_blob(const_cast<int64_t*>(index.data()), {slots}, torch::kInt64).clone();
  if (!weights.empty()) t.weights = torch::from_blob(const_cast<float*>(weights.data()), {slots}, torch::kFloat).clone();
  reverse_index(index.data(), slots, vertices, &t.reverse_offsets, &t.reverse_slots);
  return t;
}

torch::Tensor scaled_gather(const torch::Tensor& x, const GatherTable& table) { return ScaledGather::apply(x, table); }

SpiralConvImpl::SpiralConvImpl(int in_channels, int out_channels, const Spirals& spirals)
    : vertices_(static_cast<int>(spirals.rows())), length_(static_cast<int>(spirals.cols())) {
  std::vector<int64_t> index(spirals.data(), spirals.data() + spirals.size());
  table_ = make_gather_table(index, {}, vertices_);
  register_buffer("spirals", table_.index);
  layer = register_module("layer", torch::nn::Linear(in_channels * length_, out_channels));
}

torch::Tensor SpiralConvImpl::forward(const torch::Tensor& x) {
  const int64_t batch = x.size(0), channels = x.size(2);
  return layer(scaled_gather(x, table_).view({batch, vertices_, length_ * channels}));
}

PoolImpl::PoolImpl(const std::vector<int64_t>& index, const std::vector<float>& weights, int64_t outputs,
                   int64_t inputs)
    : outputs_(outputs), per_output_(static_cast<int64_t>(index.size()) / outputs) {
  table_ = make_gather_table(index, per_output_ == 1 ? std::vector<float>() : weights, inputs);
  register_buffer("indices", table_.index);
  if (table_.weights.defined()) register_buffer("weights", table_.weights);
}

Pool down_pool(const std::vector<int>& kept, int64_t inputs) {
  std::vector<int64_t> index(kept.begin(), kept.end());
  return Pool(index, std::vector<float>(), static_cast<int64_t>(kept.size()), inputs);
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
  return Pool(index, weights, rows.rows(), rows.cols());
}

torch::Tensor PoolImpl::forward(const torch::Tensor& x) {
  const torch::Tensor gathered = scaled_gather(x, table_);
  if (per_output_ == 1) return gathered;
  return gathered.view({x.size(0), outputs_, per_output_, x.size(2)}).sum(2);
}

LedVaeNetworkImpl::LedVaeNetworkImpl(const PreparedModel& model, const NetworkShape& shape) : shape_(shape) {
  const int levels = static_cast<int>(model.hierarchy.levels.size());
  if (static_cast<int>(shape.channels.size()) != levels)
    throw std::invalid_argument("network: " + std::to_string(shape.channels.size()) + " channel counts for " +
                                std::to_string(levels) + " hierarchy levels");
  encoder_convs = register_module("encoder_convs", torch::nn::ModuleList());
  encoder_pools = register_module("encoder_pools", torch::nn::ModuleList());
  generator_convs = register_module("generator_convs", torch::nn::ModuleList());
  generator_pools = register_module("generator_pools", torch::nn::ModuleList());
  int in = 3;
  for (int l = 0; l < levels; ++l) {
    encoder_convs->push_back(SpiralConv(in, shape.channels[l], model.spirals[l]));
    encoder_pools->push_back(down_pool(model.hierarchy.levels[l].kept, model.hierarchy.meshes[l].vertex_count()));
    in = shape.channels[l];
  }
  coarsest_vertices_ = model.hierarchy.levels.back().mesh.vertex_count();
  const int flat = coarsest_vertices_ * shape.channels.back();
  mu_head = register_module("mu_head", torch::nn::Linear(flat, shape.latent));
  if (shape.variational) logvar_head = register_module("logvar_head", torch::nn::Linear(flat, shape.latent));
  generator_input = register_module("generator_input", torch::nn::Linear(shape.latent, flat));
  for (int l = levels - 1; l >= 0; --l) {
    generator_pools->push_back(up_pool(model.hierarchy.levels[l].up));
    const int from = l == levels - 1 ? shape.channels[levels - 1] : shape.channels[l + 1];
    generator_convs->push_back(SpiralConv(from, shape.channels[l], model.spirals[l]));
  }
  output_conv = register_module("output_conv", SpiralConv(shape.channels[0], 3, model.spirals[0]));
  // Xavier-uniform weights, zero biases (METHOD §5.4).
  for (auto& p : named_parameters()) {
    if (p.key().find("bias") != std::string::npos) torch::nn::init::zeros_(p.value());
    else torch::nn::init::xavier_uniform_(p.value());
  }
}

std::pair<torch::Tensor, torch::Tensor> LedVaeNetworkImpl::encode(const torch::Tensor& x) {
  torch::Tensor h = x;
  for (size_t l = 0; l < encoder_convs->size(); ++l) {
    h = torch::elu(encoder_convs[l]->as<SpiralConv>()->forward(h));
    h = encoder_pools[l]->as<Pool>()->forward(h);
  }
  h = h.reshape({h.size(0), -1});
  return {mu_head(h), shape_.variational ? logvar_head(h) : torch::Tensor()};
}

torch::Tensor LedVaeNetworkImpl::generate(const torch::Tensor& z) {
  torch::Tensor h = generator_input(z).view({z.size(0), coarsest_vertices_, shape_.channels.back()});
  for (size_t k = 0; k < generator_convs->size(); ++k) {
    h = generator_pools[k]->as<Pool>()->forward(h);
    h = torch::elu(generator_convs[k]->as<SpiralConv>()->forward(h));
  }
  return output_conv(h);
}

std::vector<torch::Tensor> LedVaeNetworkImpl::encoder_parameters() {
  std::vector<torch::Tensor> out;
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
  return out;
}

}  // namespace ledvae
