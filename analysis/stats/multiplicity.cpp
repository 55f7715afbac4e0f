#include "analysis/stats/multiplicity.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "analysis/core/errors.h"

namespace ledvae {

Eigen::VectorXd adjust_p_values(const Eigen::VectorXd& p, Adjustment method) {
  const Eigen::Index m = p.size();
  for (Eigen::Index i = 0; i < m; ++i)
    if (!(p[i] >= 0 && p[i] <= 1)) throw InputError("p-value adjustment: p-value " + std::to_string(i + 1) + " is not in [0, 1]");
  Eigen::VectorXd q(m);
  if (m == 0) return q;
  std::vector<Eigen::Index> order(static_cast<size_t>(m));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return p[a] < p[b]; });
  const double dm = static_cast<double>(m);
  switch (method) {
    case Adjustment::Bonferroni:
      q = (p * dm).cwiseMin(1.0);
      break;
    case Adjustment::Holm: {
      double running = 0;
      for (Eigen::Index r = 0; r < m; ++r) {
        running = std::max(running, std::min(1.0, (dm - r) * p[order[r]]));
        q[order[r]] = running;
      }
      break;
    }
    case Adjustment::BenjaminiHochberg:
    case Adjustment::BenjaminiYekutieli: {
      double factor = 1.0;
      if (method == Adjustment::BenjaminiYekutieli) {
        factor = 0;
        for (Eigen::Index k = 1; k <= m; ++k) factor += 1.0 / static_cast<double>(k);
      }
      double running = 1.0;
      for (Eigen::Index r = m; r-- > 0;) {
        running = std::min(running, factor * dm * p[order[r]] / static_cast<double>(r + 1));
        q[order[r]] = std::min(1.0, running);
      }
      break;
    }
  }
  return q;
}

Adjustment parse_adjustment(const std::string& name) {
  if (name == "bh" || name == "fdr") return Adjustment::BenjaminiHochberg;
  if (name == "by") return Adjustment::BenjaminiYekutieli;
  if (name == "holm") return Adjustment::Holm;
  if (name == "bonferroni") return Adjustment::Bonferroni;
  throw UsageError("unknown p-value adjustment '" + name + "' (expected bh, by, holm or bonferroni)");
}

std::string adjustment_name(Adjustment method) {
  switch (method) {
    case Adjustment::BenjaminiHochberg: return "bh";
    case Adjustment::BenjaminiYekutieli: return "by";
    case Adjustment::Holm: return "holm";
    case Adjustment::Bonferroni: return "bonferroni";
  }
  return "?";
}

}  // namespace ledvae
