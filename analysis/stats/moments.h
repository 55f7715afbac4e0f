// Sample moments of one variable: mean, sd (divisor n - 1), skewness g1 = m3 / m2^1.5 and excess
// kurtosis g2 = m4 / m2^2 - 3 with central moments m_k of divisor n (the biased forms SciPy's skew and
// kurtosis return by default).
#pragma once
#include <Eigen/Core>
#include <string>

namespace ledvae {

struct Moments {
  long n = 0;
  double mean = 0, sd = 0, skewness = 0, excess_kurtosis = 0;
};

Moments moments(const Eigen::Ref<const Eigen::VectorXd>& x);

// InputError naming `what` unless x has at least `min_n` finite values and is not constant.
void require_testable(const Eigen::Ref<const Eigen::VectorXd>& x, long min_n, const std::string& what);

}  // namespace ledvae
