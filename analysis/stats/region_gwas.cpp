#include "analysis/stats/region_gwas.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <boost/math/special_functions/beta.hpp>
#include <cmath>
#include <limits>

#include "analysis/core/errors.h"

namespace ledvae {

const char* missing_calls_name(MissingCalls m) { return m == MissingCalls::CompleteCase ? "complete-case" : "mean-imputation"; }

namespace {

Eigen::MatrixXd orthonormal_columns(const Eigen::MatrixXd& A, const std::string& what) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  qr.setThreshold(1e-10);
  if (qr.rank() < A.cols())
    throw InputError(what + ": the columns are collinear (rank " + std::to_string(qr.rank()) + " of " + std::to_string(A.cols()) + ")");
  return qr.householderQ() * Eigen::MatrixXd::Identity(A.rows(), A.cols());
}

// ln of the continued fraction of I_x(a, b) (modified Lentz; converges for x < (a + 1) / (a + b + 2)).
double log_beta_continued_fraction(double a, double b, double x) {
  const double tiny = 1e-300, eps = 1e-16;
  double c = 1, d = 1 - (a + b) * x / (a + 1);
  if (std::fabs(d) < tiny) d = tiny;
  d = 1 / d;
  double h = d;
  for (int m = 1; m <= 100000; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((a + m2 - 1) * (a + m2));
    d = 1 + aa * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1 + aa / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1 / d;
    h *= d * c;
    aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1));
    d = 1 + aa * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1 + aa / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1 / d;
    const double step = d * c;
    h *= step;
    if (std::fabs(step - 1) < eps) break;
  }
  return std::log(h);
}

}  // namespace

double minus_log10_p_of_r2(double r2, double df1, double df2) {
  if (!(r2 >= 0)) return std::nan("");
  if (r2 >= 1) return std::numeric_limits<double>::infinity();
  const double x = 1 - r2, a = df2 / 2, b = df1 / 2;
  const double p = boost::math::ibeta(a, b, x);
  if (p > 1e-280) return -std::log10(p);
  const double log_p = a * std::log(x) + b * std::log1p(-x) - (std::lgamma(a) + std::lgamma(b) - std::lgamma(a + b)) - std::log(a) +
                       log_beta_continued_fraction(a, b, x);
  return -log_p / std::log(10.0);
}

RegionGwas::RegionGwas(const std::vector<Eigen::MatrixXd>& region_codes, const std::vector<std::string>& names,
                       const Eigen::MatrixXd& covariates)
    : covariate_basis_(orthonormal_columns(covariates, "covariates")) {
  const Eigen::Index n = covariates.rows();
  int total = 0;
  for (const Eigen::MatrixXd& y : region_codes) {
    offset_.push_back(total);
    kappa_.push_back(static_cast<int>(y.cols()));
    total += static_cast<int>(y.cols());
  }
  latent_basis_.resize(n, total);
  for (size_t w = 0; w < region_codes.size(); ++w) {
    const Eigen::MatrixXd& y = region_codes[w];
    if (y.rows() != n) throw InputError("region '" + names[w] + "': codes for " + std::to_string(y.rows()) + " of " + std::to_string(n) + " subjects");
    const Eigen::MatrixXd residual = y - covariate_basis_ * (covariate_basis_.transpose() * y);
    latent_basis_.middleCols(offset_[w], kappa_[w]) = orthonormal_columns(residual, "region '" + names[w] + "' after the covariates");
  }
  latent_gram_ = latent_basis_.transpose() * latent_basis_;
  const Eigen::LLT<Eigen::MatrixXd> llt(latent_gram_);
  if (llt.info() != Eigen::Success) throw InputError("the latents of all regions together are collinear after the covariates");
  omnibus_whitener_ = llt.matrixL().solve(Eigen::MatrixXd::Identity(total, total));
}

BlockTests RegionGwas::test(const Eigen::MatrixXf& dosages, MissingCalls missing) const {
  const Eigen::Index n = dosages.rows(), m = dosages.cols(), c = covariate_basis_.cols(), K = latent_basis_.cols();
  const int R = regions(), tests = R + 1;
  if (n != covariate_basis_.rows()) throw InputError("dosages for " + std::to_string(n) + " subjects, codes for " + std::to_string(covariate_basis_.rows()));
  BlockTests out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (Eigen::MatrixXd* a : {&out.r2, &out.f, &out.df1, &out.df2, &out.p, &out.minus_log10_p}) a->setConstant(tests, m, nan);
  out.observed.resize(m);
  out.alt_frequency.resize(m);
  out.tested.assign(static_cast<size_t>(m), 0);

  // Missing calls become 0 (their indicator covariates absorb them) or the observed mean.
  Eigen::MatrixXd G(n, m);
  std::vector<std::vector<int>> absent(static_cast<size_t>(m));
  for (Eigen::Index v = 0; v < m; ++v) {
    double sum = 0;
    int present = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const float d = dosages(i, v);
      if (std::isnan(d)) {
        absent[static_cast<size_t>(v)].push_back(static_cast<int>(i));
      } else {
        sum += d;
        ++present;
      }
    }
    const double mean = present ? sum / present : 0.0;
    const double fill = missing == MissingCalls::MeanImputation ? mean : 0.0;
    for (Eigen::Index i = 0; i < n; ++i) G(i, v) = std::isnan(dosages(i, v)) ? fill : static_cast<double>(dosages(i, v));
    out.alt_frequency[v] = mean / 2;
    if (missing == MissingCalls::MeanImputation) absent[static_cast<size_t>(v)].clear();
    out.observed[v] = static_cast<int>(n - static_cast<Eigen::Index>(absent[static_cast<size_t>(v)].size()));
  }
  const Eigen::MatrixXd residual = G - covariate_basis_ * (covariate_basis_.transpose() * G);
  const Eigen::MatrixXd projected = latent_basis_.transpose() * residual;  // K x m
  const Eigen::RowVectorXd norms = residual.colwise().squaredNorm();
  const Eigen::RowVectorXd scale = G.colwise().squaredNorm();

  for (Eigen::Index v = 0; v < m; ++v) {
    const std::vector<int>& gone = absent[static_cast<size_t>(v)];
    const int k = static_cast<int>(gone.size());
    const int obs = static_cast<int>(n) - k;
    Eigen::VectorXd b = projected.col(v);
    double norm = norms[v];
    Eigen::MatrixXd gram = latent_gram_;
    Eigen::LDLT<Eigen::MatrixXd> w_ldlt;
    Eigen::MatrixXd s_missing;  // k x K
    if (k > 0) {
      if (obs <= c + K) continue;
      Eigen::MatrixXd qc(k, c);
      s_missing.resize(k, K);
      Eigen::VectorXd g_missing(k);
      for (int j = 0; j < k; ++j) {
        qc.row(j) = covariate_basis_.row(gone[static_cast<size_t>(j)]);
        s_missing.row(j) = latent_basis_.row(gone[static_cast<size_t>(j)]);
        g_missing[j] = residual(gone[static_cast<size_t>(j)], v);
      }
      const Eigen::MatrixXd w = Eigen::MatrixXd::Identity(k, k) - qc * qc.transpose();  // Gram of the residualised indicators
      w_ldlt.compute(w);
      if (w_ldlt.info() != Eigen::Success || w_ldlt.vectorD().minCoeff() < 1e-10) continue;  // a missing subject the covariates pin down
      const Eigen::VectorXd wg = w_ldlt.solve(g_missing);
      const Eigen::MatrixXd ws = w_ldlt.solve(s_missing);
      norm -= g_missing.dot(wg);
      b -= s_missing.transpose() * wg;
      gram -= s_missing.transpose() * ws;
    }
    if (!(norm > 1e-12 * std::max(scale[v], 1e-300))) continue;  // no variation left after the covariates
    bool ok = true;
    for (int t = 0; t < tests && ok; ++t) {
      const bool omnibus = t == R;
      const int first = omnibus ? 0 : offset_[static_cast<size_t>(t)], width = omnibus ? static_cast<int>(K) : kappa_[static_cast<size_t>(t)];
      double explained;
      if (k == 0) {
        explained = omnibus ? (omnibus_whitener_ * b).squaredNorm() : b.segment(first, width).squaredNorm();
      } else {
        const Eigen::LDLT<Eigen::MatrixXd> g_ldlt(gram.block(first, first, width, width));
        if (g_ldlt.info() != Eigen::Success || g_ldlt.vectorD().minCoeff() < 1e-10) {
          ok = false;
          break;
        }
        const Eigen::VectorXd bw = b.segment(first, width);
        explained = bw.dot(g_ldlt.solve(bw));
      }
      const double r2 = std::clamp(explained / norm, 0.0, 1.0);
      const double df1 = width, df2 = static_cast<double>(obs) - static_cast<double>(c) - df1;
      out.r2(t, v) = r2;
      out.df1(t, v) = df1;
      out.df2(t, v) = df2;
      out.f(t, v) = r2 < 1 ? (r2 / df1) / ((1 - r2) / df2) : std::numeric_limits<double>::infinity();
      out.minus_log10_p(t, v) = minus_log10_p_of_r2(r2, df1, df2);
      out.p(t, v) = std::pow(10.0, -out.minus_log10_p(t, v));
    }
    if (!ok) {
      for (int t = 0; t < tests; ++t)
        for (Eigen::MatrixXd* a : {&out.r2, &out.f, &out.df1, &out.df2, &out.p, &out.minus_log10_p}) (*a)(t, v) = nan;
      continue;
    }
    out.tested[static_cast<size_t>(v)] = 1;
  }
  return out;
}

}  // namespace ledvae
