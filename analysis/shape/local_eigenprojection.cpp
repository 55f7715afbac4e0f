#include "analysis/shape/local_eigenprojection.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "analysis/core/errors.h"

namespace ledvae {

Eigen::VectorXd signed_distances(const Vertices& d, const Vertices& normals) {
  Eigen::VectorXd sd(d.rows());
  for (Eigen::Index i = 0; i < d.rows(); ++i) {
    const double along = d.row(i).dot(normals.row(i));
    const double sign = along > 0 ? 1.0 : (along < 0 ? -1.0 : 0.0);
    sd[i] = sign * d.row(i).norm();
  }
  return sd;
}

namespace {
Eigen::VectorXd gather(const Eigen::VectorXd& full, const std::vector<int>& vertices) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(vertices.size()));
  for (size_t i = 0; i < vertices.size(); ++i) out[static_cast<Eigen::Index>(i)] = full[vertices[i]];
  return out;
}
}  // namespace

Eigen::VectorXd project(const LocalEigenbasis& b, const Eigen::VectorXd& sd) {
  return ((b.basis.transpose() * gather(sd, b.vertices)) - b.mean).cwiseQuotient(b.scale);
}

LocalEigenbasisFitter::LocalEigenbasisFitter(std::vector<std::vector<int>> region_vertices,
                                             std::vector<Eigenbasis> bases, Vertices normals)
    : vertices_(std::move(region_vertices)), bases_(std::move(bases)), normals_(std::move(normals)) {
  for (size_t r = 0; r < vertices_.size(); ++r) {
    const Eigen::Index k = bases_[r].vectors.cols(), n = static_cast<Eigen::Index>(vertices_[r].size());
    sum_.push_back(Eigen::VectorXd::Zero(k));
    sum_sq_.push_back(Eigen::VectorXd::Zero(k));
    vertex_sum_.push_back(Eigen::VectorXd::Zero(n));
    vertex_sum_sq_.push_back(Eigen::VectorXd::Zero(n));
  }
}

// Sums of (x - first sample) are exact enough in double and cheap; the first sample is the shift.
void LocalEigenbasisFitter::add(const Vertices& displacement) {
  const Eigen::VectorXd sd = signed_distances(displacement, normals_);
  const bool first = count_ == 0;
  for (size_t r = 0; r < vertices_.size(); ++r) {
    const Eigen::VectorXd local = gather(sd, vertices_[r]);
    const Eigen::VectorXd p = bases_[r].vectors.transpose() * local;
    if (first) {
      shift_.push_back(p);
      vertex_shift_.push_back(local);
    }
    const Eigen::VectorXd dp = p - shift_[r], dl = local - vertex_shift_[r];
    sum_[r] += dp;
    sum_sq_[r] += dp.cwiseAbs2();
    vertex_sum_[r] += dl;
    vertex_sum_sq_[r] += dl.cwiseAbs2();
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
    std::vector<int> order(static_cast<size_t>(available));
    std::iota(order.begin(), order.end(), selection.remove_first);
    if (selection.max_variance)
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return stddev[a] > stddev[b]; });
    LocalEigenbasis b;
    b.vertices = vertices_[r];
    const int kappa = selection.kappa;
    b.basis.resize(full.vectors.rows(), kappa);
    b.mean.resize(kappa);
    b.scale.resize(kappa);
    b.eigenvalues.resize(kappa);
    for (int j = 0; j < kappa; ++j) {
      const int c = order[j];
      b.selected.push_back(c);
      b.basis.col(j) = full.vectors.col(c);
      b.eigenvalues[j] = full.eigenvalues[c];
      b.mean[j] = selection.standardise ? mean[c] : 0.0;
      b.scale[j] = selection.standardise ? (stddev[c] > 0 ? stddev[c] : 1.0) : 1.0;
    }
    if (reports) {
      RegionFitReport report;
      report.component_variance = variance;
      report.total_variance =
          ((vertex_sum_sq_[r] - vertex_sum_[r].cwiseAbs2() / n) / (n - 1)).cwiseMax(0.0).sum();
      for (int c : b.selected) report.selected_variance += variance[c];
      reports->push_back(report);
    }
    out.push_back(std::move(b));
  }
  return out;
}

}  // namespace ledvae
