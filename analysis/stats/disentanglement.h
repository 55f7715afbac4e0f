// Supervised disentanglement scores of codes (n x D, one row per subject) against known factors
// (n x K): MIG (Chen et al. 2018) and DCI (Eastwood & Williams 2018), and DCI on region blocks (the
// codes and the factors grouped by the region they belong to), which makes "each region's codes carry
// that region's factors and no other's" one number. All scores lie in [0, 1]; 1 is disentangled.
#pragma once
#include <Eigen/Core>
#include <vector>

namespace ledvae {

struct MigOptions {
  int bins = 20;  // equal-width bins per code and per factor (disentanglement_lib's default)
};
// Mutual information (nats) of every code with every factor (D x K), both binned into equal widths.
Eigen::MatrixXd binned_mutual_information(const Eigen::MatrixXd& codes, const Eigen::MatrixXd& factors, int bins);
// Mean over factors of (largest - second largest MI over codes) / H(factor). Needs D >= 2.
double mutual_information_gap(const Eigen::MatrixXd& codes, const Eigen::MatrixXd& factors, const MigOptions& options = {});

struct DciOptions {
  double lasso_alpha = 0.01;     // on standardised codes and factors
  double train_share = 0.8;      // first rows fit the importances, the rest score informativeness
};
struct DciScores {
  Eigen::MatrixXd importance;    // D x K: |lasso weight| of code d predicting factor k
  double disentanglement = 0;    // importance-weighted mean over codes of 1 - H_K(importance row)
  double completeness = 0;       // importance-weighted mean over factors of 1 - H_D(importance column)
  double informativeness = 0;    // mean held-out R^2 of the factors' linear prediction (can be < 0)
};
DciScores dci(const Eigen::MatrixXd& codes, const Eigen::MatrixXd& factors, const DciOptions& options = {});

// D and C of an importance matrix summed into blocks: code_group[d] and factor_group[k] name the block
// (0-based, e.g. region indices; -1 leaves a code or factor out). Block i of the codes and block i of
// the factors are meant to be the same region when both exist.
struct BlockDci {
  Eigen::MatrixXd importance;  // code groups x factor groups
  double disentanglement = 0, completeness = 0;
};
BlockDci block_dci(const Eigen::MatrixXd& importance, const std::vector<int>& code_group, const std::vector<int>& factor_group);

// The D and C of an importance matrix as DCI defines them (rows are codes, columns factors), weighted
// by importance as disentanglement_lib does; 1 for a single factor (D) or a single code (C).
double dci_disentanglement(const Eigen::MatrixXd& importance);
double dci_completeness(const Eigen::MatrixXd& importance);

// Lasso: argmin_w (1/2n)|y - Xw|^2 + alpha |w|_1 by cyclic coordinate descent, X's columns centred
// and scaled to unit variance (n rows); y centred.
Eigen::VectorXd lasso_standardised(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, double alpha);

}  // namespace ledvae
