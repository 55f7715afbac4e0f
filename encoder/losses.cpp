#include "encoder/losses.h"

#include "analysis/geometry/graph.h"
#include "analysis/geometry/laplacian.h"

namespace ledvae {

namespace {
torch::Tensor to_tensor(const Vertices& v, const torch::Device& device) {
  const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> f = v.cast<float>();
  return torch::from_blob(const_cast<float*>(f.data()), {f.rows(), 3}, torch::kFloat).clone().to(device);
}
}  // namespace

LossTerms::LossTerms(const PreparedModel& model, const torch::Device& device, LossForm form) : form_(form) {
  const Mesh& t = model.hierarchy.meshes.at(0);
  const int n = t.vertex_count();
  const SparseMatrix T = tutte_laplacian(adjacency_from_edges(unique_edges(t.F), n));
  std::vector<int64_t> rows, cols;
  std::vector<float> values;
  for (int c = 0; c < T.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(T, c); it; ++it) {
      rows.push_back(it.row());
      cols.push_back(it.col());
      values.push_back(static_cast<float>(it.value()));
    }
  const int64_t nnz = static_cast<int64_t>(values.size());
  torch::Tensor indices = torch::stack({torch::from_blob(rows.data(), {nnz}, torch::kInt64),
                                        torch::from_blob(cols.data(), {nnz}, torch::kInt64)});
  tutte_ = torch::sparse_coo_tensor(indices, torch::from_blob(values.data(), {nnz}, torch::kFloat), {n, n})
               .coalesce()
               .to(device);
  sigma_ = to_tensor(model.std, device);
  normals_ = to_tensor(model.normals, device);
  regions_ = static_cast<int>(model.local_bases.size());
  kappa_ = regions_ ? static_cast<int>(model.local_bases[0].basis.cols()) : 0;
  variant_ = model.signed_distance;
  const int channels = channel_count(variant_);
  torch::Tensor projection = torch::zeros({n * channels, regions_ * kappa_});  // row i * C + c: channel c of vertex i
  torch::Tensor mean = torch::zeros({regions_ * kappa_}), scale = torch::ones({regions_ * kappa_});
  auto p = projection.accessor<float, 2>();
  for (int r = 0; r < regions_; ++r) {
    const LocalEigenbasis& b = model.local_bases[r];
    for (size_t i = 0; i < b.vertices.size(); ++i)
      for (int k = 0; k < kappa_; ++k)
        p[b.vertices[i] * channels + component_channel(b, k)][r * kappa_ + k] =
            static_cast<float>(b.basis(static_cast<Eigen::Index>(i), k));
    for (int k = 0; k < kappa_; ++k) {
      mean[r * kappa_ + k] = b.mean[k];
      scale[r * kappa_ + k] = b.scale[k];
    }
  }
  projection_ = projection.to(device);
  mean_ = mean.to(device);
  scale_ = scale.to(device);
}

torch::Tensor LossTerms::reconstruction(const torch::Tensor& output, const torch::Tensor& target) const {
  const torch::Tensor mse = torch::mse_loss(output, target);
  return form_ == LossForm::Reference ? mse : mse * 3.0;  // paper: per-vertex sum over xyz
}

torch::Tensor LossTerms::laplacian(const torch::Tensor& output) const {
  const int64_t b = output.size(0), n = output.size(1);
  const torch::Tensor flat = output.permute({1, 0, 2}).reshape({n, b * 3});
  const torch::Tensor smoothed = torch::mm(tutte_, flat).view({n, b, 3});
  if (form_ == LossForm::Paper) return smoothed.pow(2).sum(torch::IntArrayRef{0, 2}).mean() / static_cast<double>(n);
  return torch::linalg_vector_norm(smoothed, 2, {2}, false, c10::nullopt).mean();
}

torch::Tensor LossTerms::kl(const torch::Tensor& mu, const torch::Tensor& logvar) const {
  const torch::Tensor per_sample = (1 + logvar - mu.pow(2) - logvar.exp()).sum(1);
  return (form_ == LossForm::Reference ? -0.5 : -1.0) * per_sample.mean();
}

torch::Tensor LossTerms::eigenprojections(const torch::Tensor& x) const {
  const torch::Tensor diff = x * sigma_;  // X - M, raw units
  torch::Tensor field;                    // (B, N * C), the displacement field of signed_distance.h
  if (variant_ == SignedDistance::Xyz) {
    field = diff.reshape({diff.size(0), -1});
  } else {
    const torch::Tensor along = (diff * normals_).sum(2);
    field = variant_ == SignedDistance::Normal
                ? along
                : torch::sign(along) * torch::linalg_vector_norm(diff, 2, {2}, false, c10::nullopt);
  }
  return (torch::mm(field, projection_) - mean_) / scale_;
}

torch::Tensor LossTerms::local_eigenprojection(const torch::Tensor& z, const torch::Tensor& x) const {
  return local_eigenprojection_to(z, eigenprojections(x));
}

torch::Tensor LossTerms::local_eigenprojection_to(const torch::Tensor& z, const torch::Tensor& target) const {
  const torch::Tensor gap = (z - target).abs().sum(1) / static_cast<double>(kappa_);
  const torch::Tensor loss = gap.mean();
  return form_ == LossForm::Reference ? loss : loss / static_cast<double>(regions_);
}

torch::Tensor dip_vae_i_regulariser(const torch::Tensor& mu, double lambda_od, double lambda_d, DipCovariance form) {
  torch::Tensor covariance;
  if (form == DipCovariance::Batch) {
    const torch::Tensor centred = mu - mu.mean(0, true);
    covariance = centred.t().mm(centred) / static_cast<double>(mu.size(0));
  } else {
    const torch::Tensor centred = mu - mu.mean(1, true);
    covariance = centred.t().mm(centred);
  }
  const torch::Tensor diagonal = covariance.diagonal();
  const torch::Tensor off_diagonal = covariance.pow(2).sum() - diagonal.pow(2).sum();
  return lambda_od * off_diagonal + lambda_d * (diagonal - 1).pow(2).sum();
}

torch::Tensor swap_region_batch(const torch::Tensor& x, const torch::Tensor& region) {
  const int64_t b = x.size(0);
  const torch::Tensor base = x.repeat_interleave(b, 0);  // row i * B + j: mesh i
  const torch::Tensor source = x.repeat({b, 1, 1});      // row i * B + j: mesh j
  return base.index_copy(1, region, source.index_select(1, region));
}

namespace {
// d[a, b, c] = |t[b, c] - t[a, c]|^2 for t (B, B, K).
torch::Tensor first_index_distances(const torch::Tensor& t) { return (t.unsqueeze(0) - t.unsqueeze(1)).pow(2).sum(-1); }
}  // namespace

torch::Tensor swap_consistency(const torch::Tensor& z, int64_t b, int64_t first, int64_t kappa, double margin_region,
                               double margin_rest) {
  const int64_t latent = z.size(1);
  const torch::Tensor grid = z.view({b, b, latent});
  const torch::Tensor own = grid.narrow(2, first, kappa);
  const torch::Tensor rest = torch::cat({grid.narrow(2, 0, first), grid.narrow(2, first + kappa, latent - first - kappa)}, 2);
  const torch::Tensor lg = first_index_distances(own), dg = first_index_distances(own.transpose(0, 1));
  const torch::Tensor dr = first_index_distances(rest), lr = first_index_distances(rest.transpose(0, 1));
  const torch::Tensor pairs = torch::ones({b, b}, z.options()).triu(1).unsqueeze(2);  // a < b, every c
  const torch::Tensor loss = (torch::relu(lg - dg + margin_region) * pairs).sum() + (torch::relu(lr - dr + margin_rest) * pairs).sum();
  return loss / static_cast<double>(b * b * b - b * b);
}

}  // namespace ledvae
