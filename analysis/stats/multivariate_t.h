// The centred multivariate t: x = z / sqrt(g / nu) with z ~ N(0, Sigma) (p x p scale, not the covariance,
// which is Sigma nu / (nu - 2)) and g ~ chi2_nu; nu = infinity is N(0, Sigma). Rows of X (n x p) are draws.
// Fitted by maximum likelihood: Sigma by EM at each nu of a grid, nu by the profile likelihood.
#pragma once
#include <Eigen/Core>
#include <array>
#include <limits>

#include "analysis/core/random.h"

namespace ledvae {

// Integer degrees of freedom (so a chi2_nu draw is a sum of nu squared normals), heaviest tail first.
inline constexpr std::array<double, 8> kTailDegreesOfFreedom{1, 2, 3, 5, 8, 15, 30, std::numeric_limits<double>::infinity()};

struct CentredTFit {
  double nu = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd scale;  // Sigma
  double log_likelihood = -std::numeric_limits<double>::infinity();
};

// Sigma at a given nu (EM from X'X / n, the Gaussian maximum; weights (nu + p) / (nu + x' Sigma^-1 x)).
// log_likelihood is -infinity when Sigma turns singular.
CentredTFit fit_centred_t(const Eigen::MatrixXd& x, double nu);
// The grid's nu with the largest likelihood, and its Sigma. X'X must be positive definite.
CentredTFit fit_centred_t(const Eigen::MatrixXd& x);

// n draws of the p-dimensional t_nu(0, I), nu from the grid.
Eigen::MatrixXd draw_centred_t(Rng& rng, Eigen::Index n, Eigen::Index p, double nu);

}  // namespace ledvae
