// Multiplicity adjustments of a family of p-values, returned in the input order (as R p.adjust):
// BH q_(i) = min_{j>=i} m p_(j) / j; BY multiplies that by sum_{k<=m} 1/k; Holm max_{j<=i} (m-j+1) p_(j);
// Bonferroni m p; all capped at 1. NaN p-values are InputError.
#pragma once
#include <Eigen/Core>
#include <string>

namespace ledvae {

enum class Adjustment { BenjaminiHochberg, BenjaminiYekutieli, Holm, Bonferroni };

Eigen::VectorXd adjust_p_values(const Eigen::VectorXd& p, Adjustment method);
Adjustment parse_adjustment(const std::string& name);  // bh | by | holm | bonferroni, else UsageError
std::string adjustment_name(Adjustment method);

}  // namespace ledvae
