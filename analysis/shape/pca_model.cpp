#include "analysis/shape/pca_model.h"

#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "analysis/io/npy.h"
#include "analysis/core/random.h"

namespace ledvae {

PcaModel load_pca_model(const std::filesystem::path& folder) {
  if (!std::filesystem::is_directory(folder)) throw InputError(folder.string() + ": no such PCA model folder");
  PcaModel m;
  m.mean = read_mesh(folder / "mean.ply");
  m.components = read_npy_matrix(folder / "components.npy");
  const Eigen::MatrixXd variances = read_npy_matrix(folder / "variances.npy");
  const std::string where = (folder / "components.npy").string();
  if (m.components.cols() != 3 * m.mean.V.rows())
    throw InputError(where + ": has " + std::to_string(m.components.cols()) + " columns, expected 3 x " +
                     std::to_string(m.mean.V.rows()) + " (the vertices of mean.ply, interleaved xyz)");
  if (variances.cols() != 1 || variances.rows() != m.components.rows())
    throw InputError((folder / "variances.npy").string() + ": expected " + std::to_string(m.components.rows()) +
                     " values (one per component)");
  m.variances = variances.col(0);
  for (Eigen::Index c = 0; c < m.variances.size(); ++c)
    if (!(m.variances[c] >= 0))
      throw InputError((folder / "variances.npy").string() + ": variance " + std::to_string(c) + " is negative or NaN");
  if (!m.components.allFinite()) throw InputError(where + ": contains non-finite values");
  return m;
}

Vertices sample_pca_model(const PcaModel& m, std::uint64_t seed, std::uint64_t subject, double std_scale) {
  Rng rng = Rng::stream(seed, subject);
  Eigen::VectorXd w(m.variances.size());
  for (Eigen::Index c = 0; c < w.size(); ++c) w[c] = rng.normal() * std::sqrt(m.variances[c]) * std_scale;
  const Eigen::VectorXd offset = m.components.transpose() * w;
  return m.mean.V + Eigen::Map<const Vertices>(offset.data(), m.mean.V.rows(), 3);
}

}  // namespace ledvae
