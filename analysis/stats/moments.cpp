#include "analysis/stats/moments.h"

#include <cmath>

#include "analysis/core/errors.h"

namespace ledvae {

Moments moments(const Eigen::Ref<const Eigen::VectorXd>& x) {
  Moments m;
  m.n = x.size();
  if (m.n == 0) return m;
  m.mean = x.mean();
  const Eigen::ArrayXd d = x.array() - m.mean;
  const double m2 = d.square().mean(), m3 = d.cube().mean(), m4 = d.square().square().mean();
  m.sd = m.n > 1 ? std::sqrt(d.square().sum() / static_cast<double>(m.n - 1)) : 0.0;
  m.skewness = m2 > 0 ? m3 / std::pow(m2, 1.5) : 0.0;
  m.excess_kurtosis = m2 > 0 ? m4 / (m2 * m2) - 3.0 : 0.0;
  return m;
}

void require_testable(const Eigen::Ref<const Eigen::VectorXd>& x, long min_n, const std::string& what) {
  if (x.size() < min_n)
    throw InputError(what + ": needs at least " + std::to_string(min_n) + " values, got " + std::to_string(x.size()));
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i])) throw InputError(what + ": value " + std::to_string(i + 1) + " is not a finite number");
  if (x.maxCoeff() == x.minCoeff()) throw InputError(what + ": all " + std::to_string(x.size()) + " values are equal (a constant column)");
}

}  // namespace ledvae
