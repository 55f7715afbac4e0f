#include "analysis/stats/group_tests.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <memory>
#include <numeric>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"
#include "analysis/core/progress.h"
#include "analysis/core/random.h"
#include "analysis/stats/f_tests.h"
#include "analysis/stats/moments.h"

namespace ledvae {

namespace {

std::string count_text(Eigen::Index n, const char* what) { return std::to_string(n) + " " + what; }

void require_finite(const Eigen::MatrixXd& m, const char* what) {
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      if (!std::isfinite(m(r, c)))
        throw InputError(std::string(what) + ": row " + std::to_string(r + 1) + ", variable " + std::to_string(c + 1) + " is not a finite number");
}

Eigen::MatrixXd centred(const Eigen::MatrixXd& m) { return m.rowwise() - m.colwise().mean(); }

// The pooled within-group covariance of two groups (divisor n_a + n_b - 2) or its shrunk version.
ShrunkCovariance pooled_covariance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, CovarianceMethod method) {
  Eigen::MatrixXd within(a.rows() + b.rows(), a.cols());
  within << centred(a), centred(b);
  const double dof = static_cast<double>(a.rows() + b.rows() - 2);
  if (method == CovarianceMethod::Shrinkage) {
    ShrunkCovariance s = ledoit_wolf(within);
    s.covariance *= static_cast<double>(within.rows()) / dof;
    return s;
  }
  return {within.transpose() * within / dof, 0.0};
}

void require_positive_definite(const Eigen::MatrixXd& S, const std::string& what, const std::string& advice) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S, Eigen::EigenvaluesOnly);
  const Eigen::VectorXd l = eig.eigenvalues();
  const double tolerance = 1e-10 * std::max(l.cwiseAbs().maxCoeff(), 1e-300);
  if (l.minCoeff() <= tolerance) {
    long rank = 0;
    for (Eigen::Index i = 0; i < l.size(); ++i) rank += l[i] > tolerance;
    throw InputError(what + " is singular (rank " + std::to_string(rank) + " of " + std::to_string(S.rows()) +
                     ": collinear variables or too few subjects)" + advice);
  }
}

double hotelling_t2(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Eigen::MatrixXd& S) {
  const Eigen::VectorXd d = (a.colwise().mean() - b.colwise().mean()).transpose();
  const double na = static_cast<double>(a.rows()), nb = static_cast<double>(b.rows());
  return na * nb / (na + nb) * d.dot(S.llt().solve(d));
}

// Orthonormal basis of the column space of X (n x rank).
Eigen::MatrixXd column_space(const Eigen::MatrixXd& X) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  qr.setThreshold(1e-10);
  return qr.householderQ() * Eigen::MatrixXd::Identity(X.rows(), qr.rank());
}

Eigen::MatrixXd residuals(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& Y) { return Y - Q * (Q.transpose() * Y); }

double pillai_from_scatter(const Eigen::MatrixXd& E_full, const Eigen::MatrixXd& E_reduced) {
  Eigen::LLT<Eigen::MatrixXd> llt(E_reduced);
  return static_cast<double>(E_full.rows()) - llt.solve(E_full).trace();
}

}  // namespace

ShrunkCovariance ledoit_wolf(const Eigen::MatrixXd& C) {
  const double n = static_cast<double>(C.rows()), p = static_cast<double>(C.cols());
  const Eigen::MatrixXd S = C.transpose() * C / n;
  const double mu = S.trace() / p;
  const Eigen::MatrixXd target = mu * Eigen::MatrixXd::Identity(C.cols(), C.cols());
  const double d2 = (S - target).squaredNorm();
  double b2 = 0;
  for (Eigen::Index k = 0; k < C.rows(); ++k) b2 += (C.row(k).transpose() * C.row(k) - S).squaredNorm();
  b2 /= n * n;
  ShrunkCovariance r;
  r.intensity = d2 > 0 ? std::min(1.0, b2 / d2) : 1.0;
  r.covariance = r.intensity * target + (1 - r.intensity) * S;
  return r;
}

HotellingResult hotelling_two_sample(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, CovarianceMethod method) {
  if (a.cols() != b.cols()) throw std::invalid_argument("hotelling_two_sample: column counts differ");
  require_finite(a, "Hotelling test, group A");
  require_finite(b, "Hotelling test, group B");
  const Eigen::Index p = a.cols();
  const Eigen::Index minimum = method == CovarianceMethod::Pooled ? p + 1 : 2;
  for (const auto* g : {&a, &b})
    if (g->rows() < minimum)
      throw InputError("Hotelling test: a group has " + count_text(g->rows(), "subjects") + "; each needs at least " +
                       std::to_string(minimum) + (method == CovarianceMethod::Pooled ? " (variables + 1; or use shrinkage)" : ""));
  const ShrunkCovariance S = pooled_covariance(a, b, method);
  require_positive_definite(S.covariance, "Hotelling test: the pooled covariance",
                            method == CovarianceMethod::Pooled ? "; shrinkage (--shrinkage) regularises it" : "");
  HotellingResult r;
  r.shrinkage = S.intensity;
  r.t2 = hotelling_t2(a, b, S.covariance);
  const double n = static_cast<double>(a.rows() + b.rows()), dp = static_cast<double>(p);
  r.df1 = dp;
  r.df2 = n - dp - 1;
  if (r.df2 < 1) {
    r.f = std::nan("");
    r.p_value = std::nan("");
    return r;
  }
  r.f = (n - dp - 1) / (dp * (n - 2)) * r.t2;
  r.p_value = f_upper_tail(r.f, r.df1, r.df2);
  return r;
}

LinearHypothesisResult multivariate_linear_hypothesis(const Eigen::MatrixXd& Y, const Eigen::MatrixXd& X_reduced,
                                                      const Eigen::MatrixXd& X_full) {
  require_finite(Y, "linear model test");
  const Eigen::MatrixXd Q0 = column_space(X_reduced), Q1 = column_space(X_full);
  LinearHypothesisResult r;
  r.hypothesis_df = static_cast<int>(Q1.cols() - Q0.cols());
  r.error_df = static_cast<int>(Y.rows() - Q1.cols());
  const int p = static_cast<int>(Y.cols()), q = r.hypothesis_df, v = r.error_df;
  if (q < 1) throw InputError("linear model test: the group term adds no columns to the design (one group only, or confounded with the covariates)");
  if (v < p) throw InputError("linear model test: " + count_text(Y.rows(), "subjects") + " leave " + std::to_string(v) +
                              " error degrees of freedom for " + std::to_string(p) + " variables");
  const Eigen::MatrixXd R1 = residuals(Q1, Y), R0 = residuals(Q0, Y);
  const Eigen::MatrixXd E = R1.transpose() * R1, H = R0.transpose() * R0 - E;
  require_positive_definite(E, "linear model test: the residual covariance", "; drop collinear variables or add subjects");
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(H, E, Eigen::EigenvaluesOnly);
  const Eigen::VectorXd l = eig.eigenvalues().cwiseMax(0.0);
  r.pillai = (l.array() / (1 + l.array())).sum();
  r.wilks = (1 / (1 + l.array())).prod();
  const double s = std::min(p, q), m = (std::abs(p - q) - 1) / 2.0, N = (v - p - 1) / 2.0;
  r.pillai_df1 = s * (2 * m + s + 1);
  r.pillai_df2 = s * (2 * N + s + 1);
  r.pillai_f = (2 * N + s + 1) / (2 * m + s + 1) * r.pillai / (s - r.pillai);
  r.pillai_p = r.pillai_df2 > 0 ? f_upper_tail(r.pillai_f, r.pillai_df1, r.pillai_df2) : std::nan("");
  const RaoF rao = rao_f(r.wilks, p, q, v);
  r.wilks_f = rao.f;
  r.wilks_df1 = rao.df1;
  r.wilks_df2 = rao.df2;
  r.wilks_p = rao.p_value;
  return r;
}

PermutationResult permutation_test(long rows, const std::function<double(const std::vector<int>& order)>& statistic,
                                   const PermutationOptions& options) {
  if (options.permutations < 1) throw UsageError("the number of permutations must be at least 1");
  std::vector<int> identity(static_cast<size_t>(rows));
  std::iota(identity.begin(), identity.end(), 0);
  PermutationResult r;
  r.observed = statistic(identity);
  r.permutations = options.permutations;
  const double threshold = r.observed - 1e-12 * std::fabs(r.observed);
  std::vector<char> extreme(static_cast<size_t>(options.permutations), 0);
  std::unique_ptr<ProgressBar> progress;
  if (!options.progress_label.empty()) progress = std::make_unique<ProgressBar>(options.progress_label, options.permutations);
  parallel_for(options.permutations, options.threads, [&](long long i) {
    Rng rng = Rng::stream(options.seed, static_cast<std::uint64_t>(i));
    std::vector<int> order = identity;
    for (size_t k = order.size(); k > 1; --k) std::swap(order[k - 1], order[rng.below(k)]);
    extreme[static_cast<size_t>(i)] = statistic(order) >= threshold;
    if (progress) progress->advance();
  });
  if (progress) progress->finish();
  r.at_least_as_extreme = std::count(extreme.begin(), extreme.end(), 1);
  r.p_value = static_cast<double>(r.at_least_as_extreme + 1) / static_cast<double>(r.permutations + 1);
  return r;
}

PermutationResult hotelling_permutation(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, CovarianceMethod method,
                                        const PermutationOptions& options) {
  const HotellingResult checked = hotelling_two_sample(a, b, method);  // validates the inputs once
  (void)checked;
  Eigen::MatrixXd all(a.rows() + b.rows(), a.cols());
  all << a, b;
  const Eigen::Index na = a.rows();
  return permutation_test(static_cast<long>(all.rows()), [&](const std::vector<int>& order) {
    Eigen::MatrixXd pa(na, all.cols()), pb(all.rows() - na, all.cols());
    for (Eigen::Index i = 0; i < all.rows(); ++i) (i < na ? pa.row(i) : pb.row(i - na)) = all.row(order[static_cast<size_t>(i)]);
    return hotelling_t2(pa, pb, pooled_covariance(pa, pb, method).covariance);
  }, options);
}

PermutationResult linear_hypothesis_permutation(const Eigen::MatrixXd& Y, const Eigen::MatrixXd& X_reduced,
                                                const Eigen::MatrixXd& X_full, const PermutationOptions& options) {
  multivariate_linear_hypothesis(Y, X_reduced, X_full);  // validates the inputs once
  const Eigen::MatrixXd Q0 = column_space(X_reduced), Q1 = column_space(X_full);
  const Eigen::MatrixXd fitted = Y - residuals(Q0, Y), reduced_residuals = residuals(Q0, Y);
  return permutation_test(static_cast<long>(Y.rows()), [&](const std::vector<int>& order) {
    Eigen::MatrixXd permuted(Y.rows(), Y.cols());
    for (Eigen::Index i = 0; i < Y.rows(); ++i) permuted.row(i) = reduced_residuals.row(order[static_cast<size_t>(i)]);
    const Eigen::MatrixXd R0 = residuals(Q0, permuted), R1 = residuals(Q1, fitted + permuted);
    return pillai_from_scatter(R1.transpose() * R1, R0.transpose() * R0);
  }, options);
}

WelchResult welch_t(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  require_testable(a, 2, "Welch t test, group A");
  require_testable(b, 2, "Welch t test, group B");
  const Moments ma = moments(a), mb = moments(b);
  const double na = static_cast<double>(ma.n), nb = static_cast<double>(mb.n);
  const double va = ma.sd * ma.sd / na, vb = mb.sd * mb.sd / nb;
  WelchResult r;
  r.mean_difference = ma.mean - mb.mean;
  r.t = r.mean_difference / std::sqrt(va + vb);
  r.df = (va + vb) * (va + vb) / (va * va / (na - 1) + vb * vb / (nb - 1));
  r.p_value = 2 * boost::math::cdf(boost::math::complement(boost::math::students_t(r.df), std::fabs(r.t)));
  const double pooled = std::sqrt(((na - 1) * ma.sd * ma.sd + (nb - 1) * mb.sd * mb.sd) / (na + nb - 2));
  r.cohens_d = r.mean_difference / pooled;
  return r;
}

}  // namespace ledvae
