#include "analysis/stats/disentanglement.h"

#include <algorithm>
#include <cmath>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {

std::vector<int> equal_width_bins(const Eigen::VectorXd& x, int bins) {
  const double lo = x.minCoeff(), hi = x.maxCoeff();
  std::vector<int> out(static_cast<size_t>(x.size()), 0);
  if (!(hi > lo)) return out;
  for (Eigen::Index i = 0; i < x.size(); ++i)
    out[static_cast<size_t>(i)] = std::min(bins - 1, static_cast<int>(std::floor((x[i] - lo) / (hi - lo) * bins)));
  return out;
}

double discrete_mutual_information(const std::vector<int>& a, const std::vector<int>& b, int bins) {
  const double n = static_cast<double>(a.size());
  Eigen::MatrixXd joint = Eigen::MatrixXd::Zero(bins, bins);
  for (size_t i = 0; i < a.size(); ++i) joint(a[i], b[i]) += 1;
  joint /= n;
  const Eigen::VectorXd pa = joint.rowwise().sum(), pb = joint.colwise().sum().transpose();
  double mi = 0;
  for (int i = 0; i < bins; ++i)
    for (int j = 0; j < bins; ++j)
      if (joint(i, j) > 0) mi += joint(i, j) * std::log(joint(i, j) / (pa[i] * pb[j]));
  return std::max(0.0, mi);
}

// Entropy of a distribution (non-negative weights, normalised here) in log base `base`.
double normalised_entropy(const Eigen::VectorXd& weights, double base) {
  const double total = weights.sum();
  if (total <= 0) return 1.0;
  double h = 0;
  for (Eigen::Index i = 0; i < weights.size(); ++i)
    if (weights[i] > 0) {
      const double p = weights[i] / total;
      h -= p * std::log(p);
    }
  return h / std::log(base);
}

void require_rows(const Eigen::MatrixXd& codes, const Eigen::MatrixXd& factors, Eigen::Index minimum) {
  if (codes.rows() != factors.rows())
    throw UsageError("disentanglement scores: " + std::to_string(codes.rows()) + " codes but " + std::to_string(factors.rows()) + " factor rows");
  if (codes.rows() < minimum)
    throw UsageError("disentanglement scores need at least " + std::to_string(minimum) + " subjects, not " + std::to_string(codes.rows()));
}

struct Standardised {
  Eigen::RowVectorXd mean, sd;
  Eigen::MatrixXd apply(const Eigen::MatrixXd& x) const {
    return (x.rowwise() - mean).array().rowwise() / sd.array();
  }
};

Standardised standardise(const Eigen::MatrixXd& x) {
  Standardised s;
  s.mean = x.colwise().mean();
  s.sd = ((x.rowwise() - s.mean).cwiseAbs2().colwise().sum() / static_cast<double>(x.rows())).cwiseSqrt();
  for (Eigen::Index j = 0; j < s.sd.size(); ++j)
    if (!(s.sd[j] > 0)) s.sd[j] = 1;  // a constant column: standardised to zeros, never chosen
  return s;
}

}  // namespace

Eigen::MatrixXd binned_mutual_information(const Eigen::MatrixXd& codes, const Eigen::MatrixXd& factors, int bins) {
  require_rows(codes, factors, 2);
  if (bins < 2) throw UsageError("MIG needs at least 2 bins");
  std::vector<std::vector<int>> code_bins, factor_bins;
  for (Eigen::Index d = 0; d < codes.cols(); ++d) code_bins.push_back(equal_width_bins(codes.col(d), bins));
  for (Eigen::Index k = 0; k < factors.cols(); ++k) factor_bins.push_back(equal_width_bins(factors.col(k), bins));
  Eigen::MatrixXd mi(codes.cols(), factors.cols());
  for (Eigen::Index d = 0; d < codes.cols(); ++d)
    for (Eigen::Index k = 0; k < factors.cols(); ++k)
      mi(d, k) = discrete_mutual_information(code_bins[static_cast<size_t>(d)], factor_bins[static_cast<size_t>(k)], bins);
  return mi;
}

double mutual_information_gap(const Eigen::MatrixXd& codes, const Eigen::MatrixXd& factors, const MigOptions& o) {
  if (codes.cols() < 2) throw UsageError("MIG needs at least two codes");
  const Eigen::MatrixXd mi = binned_mutual_information(codes, factors, o.bins);
  double total = 0;
  int used = 0;
  for (Eigen::Index k = 0; k < factors.cols(); ++k) {
    const std::vector<int> b = equal_width_bins(factors.col(k), o.bins);
    const double entropy = discrete_mutual_information(b, b, o.bins);
    if (entropy <= 0) continue;  // a constant factor carries nothing to find
    std::vector<double> column(mi.col(k).data(), mi.col(k).data() + mi.rows());
    std::partial_sort(column.begin(), column.begin() + 2, column.end(), std::greater<double>());
    total += (column[0] - column[1]) / entropy;
    ++used;
  }
  if (used == 0) throw UsageError("MIG: every factor is constant");
  return total / used;
}

Eigen::VectorXd lasso_standardised(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, double alpha) {
  const double n = static_cast<double>(X.rows());
  Eigen::VectorXd w = Eigen::VectorXd::Zero(X.cols());
  Eigen::VectorXd residual = y;
  const Eigen::VectorXd column_norm = X.colwise().squaredNorm().transpose() / n;
  for (int sweep = 0; sweep < 2000; ++sweep) {
    double largest_change = 0;
    for (Eigen::Index j = 0; j < X.cols(); ++j) {
      if (column_norm[j] <= 0) continue;
      const double rho = X.col(j).dot(residual) / n + column_norm[j] * w[j];
      const double updated = (rho > alpha ? rho - alpha : rho < -alpha ? rho + alpha : 0.0) / column_norm[j];
      const double change = updated - w[j];
      if (change != 0) {
        residual -= change * X.col(j);
        w[j] = updated;
        largest_change = std::max(largest_change, std::abs(change));
      }
    }
    if (largest_change < 1e-9) break;
  }
  return w;
}

double dci_disentanglement(const Eigen::MatrixXd& importance) {
  if (importance.cols() < 2) return 1.0;
  const double total = importance.sum();
  if (total <= 0) return 0.0;
  double d = 0;
  for (Eigen::Index i = 0; i < importance.rows(); ++i) {
    const double weight = importance.row(i).sum() / total;
    if (weight > 0) d += weight * (1 - normalised_entropy(importance.row(i).transpose(), static_cast<double>(importance.cols())));
  }
  return d;
}

double dci_completeness(const Eigen::MatrixXd& importance) {
  if (importance.rows() < 2) return 1.0;
  return dci_disentanglement(importance.transpose());
}

DciScores dci(const Eigen::MatrixXd& codes, const Eigen::MatrixXd& factors, const DciOptions& o) {
  require_rows(codes, factors, 10);
  if (!(o.train_share > 0 && o.train_share < 1)) throw UsageError("DCI's train share must lie in (0, 1)");
  const Eigen::Index train = std::max<Eigen::Index>(2, static_cast<Eigen::Index>(std::floor(o.train_share * codes.rows())));
  const Eigen::Index test = codes.rows() - train;
  if (test < 2) throw UsageError("DCI needs at least two held-out subjects");
  const Standardised cs = standardise(codes.topRows(train)), fs = standardise(factors.topRows(train));
  const Eigen::MatrixXd x_train = cs.apply(codes.topRows(train)), x_test = cs.apply(codes.bottomRows(test));
  const Eigen::MatrixXd y_train = fs.apply(factors.topRows(train)), y_test = fs.apply(factors.bottomRows(test));
  DciScores s;
  s.importance.resize(codes.cols(), factors.cols());
  double r2 = 0;
  for (Eigen::Index k = 0; k < factors.cols(); ++k) {
    const Eigen::VectorXd w = lasso_standardised(x_train, y_train.col(k), o.lasso_alpha);
    s.importance.col(k) = w.cwiseAbs();
    const Eigen::VectorXd truth = y_test.col(k);
    const double total = (truth.array() - truth.mean()).square().sum();
    r2 += total > 0 ? 1 - (truth - x_test * w).squaredNorm() / total : 0.0;
  }
  s.informativeness = r2 / static_cast<double>(factors.cols());
  s.disentanglement = dci_disentanglement(s.importance);
  s.completeness = dci_completeness(s.importance);
  return s;
}

BlockDci block_dci(const Eigen::MatrixXd& importance, const std::vector<int>& code_group, const std::vector<int>& factor_group) {
  if (code_group.size() != static_cast<size_t>(importance.rows()) || factor_group.size() != static_cast<size_t>(importance.cols()))
    throw UsageError("block DCI: one group per code and per factor");
  int code_groups = 0, factor_groups = 0;
  for (int g : code_group) code_groups = std::max(code_groups, g + 1);
  for (int g : factor_group) factor_groups = std::max(factor_groups, g + 1);
  BlockDci b;
  b.importance = Eigen::MatrixXd::Zero(code_groups, factor_groups);
  for (Eigen::Index d = 0; d < importance.rows(); ++d)
    for (Eigen::Index k = 0; k < importance.cols(); ++k)
      if (code_group[static_cast<size_t>(d)] >= 0 && factor_group[static_cast<size_t>(k)] >= 0)
        b.importance(code_group[static_cast<size_t>(d)], factor_group[static_cast<size_t>(k)]) += importance(d, k);
  b.disentanglement = dci_disentanglement(b.importance);
  b.completeness = dci_completeness(b.importance);
  return b;
}

}  // namespace ledvae
