#include "analysis/shape/code_agreement.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ledvae {

namespace {
double pearson(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::VectorXd x = a.array() - a.mean(), y = b.array() - b.mean();
  const double denominator = std::sqrt(x.squaredNorm() * y.squaredNorm());
  return denominator > 0 ? x.dot(y) / denominator : 0.0;
}
}  // namespace

std::vector<RegionAgreement> code_agreement(const Eigen::MatrixXd& mu, const Eigen::MatrixXd& zhat,
                                            const std::vector<std::string>& regions, int kappa) {
  const Eigen::Index latent = static_cast<Eigen::Index>(regions.size()) * kappa;
  if (mu.rows() != zhat.rows() || mu.cols() != zhat.cols() || mu.cols() != latent || mu.rows() < 2)
    throw std::invalid_argument("code_agreement: mu and zhat must both be M x (regions * kappa), M >= 2");
  std::vector<RegionAgreement> out;
  for (size_t r = 0; r < regions.size(); ++r) {
    RegionAgreement a{regions[r], 0, 0};
    for (int k = 0; k < kappa; ++k) {
      const Eigen::Index j = static_cast<Eigen::Index>(r) * kappa + k;
      a.correlation += pearson(mu.col(j), zhat.col(j)) / kappa;
      a.mean_abs_difference += (mu.col(j) - zhat.col(j)).cwiseAbs().mean() / kappa;
    }
    out.push_back(a);
  }
  return out;
}

double smallest_correlation(const std::vector<RegionAgreement>& agreement) {
  double smallest = std::numeric_limits<double>::infinity();
  for (const RegionAgreement& a : agreement) smallest = std::min(smallest, a.correlation);
  return smallest;
}

}  // namespace ledvae
