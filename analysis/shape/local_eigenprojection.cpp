#include "analysis/shape/local_eigenprojection.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {
Eigen::MatrixXd gather(const Eigen::MatrixXd& full, const std::vector<int>& vertices) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(vertices.size()), full.cols());
  for (size_t i = 0; i < vertices.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = full.row(vertices[i]);
  return out;
}
// Greedy selection by residual variance (a pivoted Cholesky factorisation of the candidates'
// covariance): each step takes the candidate whose variance is least explained by those already taken
// (ties: the earlier candidate). For a multi-channel field the x, y and z projections on one eigenvector
// often carry the same signal (a flat patch moving along its normal moves x, y and z in proportion);
// ranking by plain variance would take all three, giving collinear components.
std::vector<int> greedy_by_residual_variance(const Eigen::MatrixXd& covariance, const std::vector<int>& candidates, int kappa) {
  Eigen::VectorXd residual = covariance.diagonal();
  std::vector<Eigen::VectorXd> factors;
  std::vector<int> chosen;
  std::vector<char> taken(static_cast<size_t>(covariance.rows()), 0);
  for (int step = 0; step < kappa; ++step) {
    int best = -1;
    for (int c : candidates)
      if (!taken[static_cast<size_t>(c)] && (best < 0 || residual[c] > residual[best])) best = c;
    taken[static_cast<size_t>(best)] = 1;
    chosen.push_back(best);
    if (!(residual[best] > 0)) continue;  // nothing left to explain: the remaining picks keep candidate order
    Eigen::VectorXd column = covariance.col(best);
    for (const Eigen::VectorXd& f : factors) column -= f[best] * f;
    column /= std::sqrt(residual[best]);
    residual -= column.cwiseAbs2();
    residual[best] = 0;
    factors.push_back(column);
  }
  return chosen;
}

}  // namespace

Eigen::VectorXd project(const LocalEigenbasis& b, const Eigen::MatrixXd& field) {
  const Eigen::MatrixXd local = gather(field, b.vertices);
  Eigen::VectorXd p(b.basis.cols());
  for (Eigen::Index j = 0; j < p.size(); ++j) {
    p[j] = b.basis.col(j).dot(local.col(component_channel(b, static_cast<int>(j))));
  }
  return (p - b.mean).cwiseQuotient(b.scale);
}

Eigen::VectorXd project_all(const std::vector<LocalEigenbasis>& bases, const Eigen::MatrixXd& field) {
  Eigen::Index size = 0;
  for (const LocalEigenbasis& b : bases) size += b.basis.cols();
  Eigen::VectorXd z(size);
  Eigen::Index at = 0;
  for (const LocalEigenbasis& b : bases) {
    z.segment(at, b.basis.cols()) = project(b, field);
    at += b.basis.cols();
  }
  return z;
}

LocalEigenbasisFitter::LocalEigenbasisFitter(std::vector<std::vector<int>> region_vertices,
                                             std::vector<Eigenbasis> bases, Vertices normals, SignedDistance variant)
    : vertices_(std::move(region_vertices)), bases_(std::move(bases)), normals_(std::move(normals)), variant_(variant) {
  const Eigen::Index c = channel_count(variant_);
  for (size_t r = 0; r < vertices_.size(); ++r) {
    const Eigen::Index k = bases_[r].vectors.cols(), n = static_cast<Eigen::Index>(vertices_[r].size());
    sum_.push_back(Eigen::VectorXd::Zero(k * c));
    sum_sq_.push_back(Eigen::VectorXd::Zero(k * c));
    vertex_sum_.push_back(Eigen::MatrixXd::Zero(n, c));
    vertex_sum_sq_.push_back(Eigen::MatrixXd::Zero(n, c));
    if (c > 1) cross_.push_back(Eigen::MatrixXd::Zero(k * c, k * c));
  }
}

// Sums of (x - first sample) are exact enough in double and cheap; the first sample is the shift.
void LocalEigenbasisFitter::add(const Vertices& displacement) {
  const Eigen::MatrixXd field = displacement_field(displacement, normals_, variant_);
  const bool first = count_ == 0;
  for (size_t r = 0; r < vertices_.size(); ++r) {
    const Eigen::MatrixXd local = gather(field, vertices_[r]);
    const Eigen::MatrixXd by_channel = bases_[r].vectors.transpose() * local;  // K x C
    const Eigen::VectorXd p = Eigen::Map<const Eigen::VectorXd>(by_channel.data(), by_channel.size());  // channel-major
    if (first) {
      shift_.push_back(p);
      vertex_shift_.push_back(local);
    }
    const Eigen::VectorXd dp = p - shift_[r];
    const Eigen::MatrixXd dl = local - vertex_shift_[r];
    sum_[r] += dp;
    sum_sq_[r] += dp.cwiseAbs2();
    vertex_sum_[r] += dl;
    vertex_sum_sq_[r] += dl.cwiseAbs2();
    if (!cross_.empty()) cross_[r].selfadjointView<Eigen::Lower>().rankUpdate(dp);
  }
  ++count_;
}

std::vector<LocalEigenbasis> LocalEigenbasisFitter::finish(const ComponentSelection& selection,
                                                           const std::vector<std::string>& names,
                                                           std::vector<RegionFitReport>* reports) const {
  if (count_ < 2)
    throw InputError("the training split has " + std::to_string(count_) +
                     " meshes; fitting the local eigenprojections needs at least 2");
  const double n = static_cast<double>(count_);
  std::vector<LocalEigenbasis> out;
  if (reports) reports->clear();
  for (size_t r = 0; r < vertices_.size(); ++r) {
    const Eigenbasis& full = bases_[r];
    const int K = static_cast<int>(full.vectors.cols());
    const int available = K - selection.remove_first;
    if (selection.kappa > available)
      throw InputError("region '" + names[r] + "' has " + std::to_string(K) + " eigenvectors (" +
                       std::to_string(vertices_[r].size()) + " vertices); kappa = " + std::to_string(selection.kappa) +
                       " needs at least " + std::to_string(selection.kappa + selection.remove_first) +
                       " (lower --kappa, or include contour vertices)");
    const Eigen::VectorXd mean = shift_[r] + sum_[r] / n;
    const Eigen::VectorXd variance =
        ((sum_sq_[r] - sum_[r].cwiseAbs2() / n) / (n - 1)).cwiseMax(0.0);
    const Eigen::VectorXd stddev = variance.cwiseSqrt();
    // Candidates c * K + k (channel c, eigenvector k >= remove_first), in ascending eigenvalue order and
    // x, y, z within one eigenvalue; max variance ranks them by the std of their training projections.
    const int channels = channel_count(variant_);
    std::vector<int> order;
    for (int k = selection.remove_first; k < K; ++k)
      for (int c = 0; c < channels; ++c) order.push_back(c * K + k);
    if (selection.max_variance && channels > 1) {
      const Eigen::MatrixXd cross = cross_[r].selfadjointView<Eigen::Lower>();
      const Eigen::MatrixXd covariance = (cross - sum_[r] * sum_[r].transpose() / n) / (n - 1);
      order = greedy_by_residual_variance(covariance, order, std::min(selection.kappa, static_cast<int>(order.size())));
    } else if (selection.max_variance) {
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return stddev[a] > stddev[b]; });
    }
    LocalEigenbasis b;
    b.vertices = vertices_[r];
    const int kappa = selection.kappa;
    b.basis.resize(full.vectors.rows(), kappa);
    b.mean.resize(kappa);
    b.scale.resize(kappa);
    b.eigenvalues.resize(kappa);
    for (int j = 0; j < kappa; ++j) {
      const int c = order[j], k = c % K;
      b.selected.push_back(k);
      b.channels.push_back(c / K);
      b.basis.col(j) = full.vectors.col(k);
      b.eigenvalues[j] = full.eigenvalues[k];
      b.mean[j] = selection.standardise ? mean[c] : 0.0;
      b.scale[j] = selection.standardise ? (stddev[c] > 0 ? stddev[c] : 1.0) : 1.0;
    }
    if (reports) {
      RegionFitReport report;
      report.component_variance = variance;
      report.total_variance =
          ((vertex_sum_sq_[r] - vertex_sum_[r].cwiseAbs2() / n) / (n - 1)).cwiseMax(0.0).sum();
      for (int j = 0; j < kappa; ++j) report.selected_variance += variance[b.channels[j] * K + b.selected[j]];
      reports->push_back(report);
    }
    out.push_back(std::move(b));
  }
  return out;
}

}  // namespace ledvae
