// How closely learned codes mu follow their targets, the exact local eigenprojections zhat (both
// M x F*kappa, regions in latent order): per region the mean over its kappa components of the Pearson
// correlation corr(mu_wk, zhat_wk) across the M meshes, and the mean |mu - zhat| in zhat's units.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

namespace ledvae {

struct RegionAgreement {
  std::string region;
  double correlation = 0;        // mean over components; a constant column counts as 0
  double mean_abs_difference = 0;
};

// std::invalid_argument when the shapes differ or do not fit regions x kappa, or M < 2.
std::vector<RegionAgreement> code_agreement(const Eigen::MatrixXd& mu, const Eigen::MatrixXd& zhat,
                                            const std::vector<std::string>& regions, int kappa);
double smallest_correlation(const std::vector<RegionAgreement>& agreement);

}  // namespace ledvae
