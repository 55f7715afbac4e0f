#include "encoder/torch_io.h"

namespace ledvae {

torch::Tensor vertices_to_tensor(const Vertices& v) {
  const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> f = v.cast<float>();
  return torch::from_blob(const_cast<float*>(f.data()), {f.rows(), 3}, torch::kFloat).clone();
}

Vertices tensor_to_vertices(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kCPU).to(torch::kDouble).contiguous();
  return Eigen::Map<const Vertices>(c.data_ptr<double>(), c.size(0), 3);
}

}  // namespace ledvae
