// Local eigenprojections and their fit on a training split (Foti et al. 2023), of a displacement field
// F (N x C, signed_distance.h) in raw units: component j of region w projects channel c_j of F,
// z_wj = (u_wj^T F[w, c_j] - m*_wj) / s*_wj, with u_wj a column of U*_w (N_w x kappa), m*, s* of length kappa.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "analysis/geometry/eigenbasis.h"
#include "analysis/geometry/mesh.h"
#include "analysis/shape/signed_distance.h"

namespace ledvae {

struct LocalEigenbasis {
  std::vector<int> vertices;      // the region's vertices, ascending global indices
  Eigen::MatrixXd basis;          // U*, N_w x kappa
  Eigen::VectorXd mean;           // m*, kappa
  Eigen::VectorXd scale;          // s*, kappa (unbiased std of the training projections)
  std::vector<int> selected;      // kappa column indices into the ascending-eigenvalue basis
  std::vector<int> channels;      // kappa channels of the field (all 0 for a one-channel field)
  Eigen::VectorXd eigenvalues;    // kappa eigenvalues of the selected columns
};

// The field channel of component j (0 where channels is empty: a one-channel field).
inline int component_channel(const LocalEigenbasis& b, int j) { return b.channels.empty() ? 0 : b.channels[static_cast<size_t>(j)]; }

// Standardised local eigenprojection of one region from a full-length (N x C) displacement field.
Eigen::VectorXd project(const LocalEigenbasis& basis, const Eigen::MatrixXd& field);

// All regions' projections, concatenated in region order (F * kappa).
Eigen::VectorXd project_all(const std::vector<LocalEigenbasis>& bases, const Eigen::MatrixXd& field);

struct ComponentSelection {
  int kappa = 5;
  // false: the first kappa in ascending eigenvalue order ("No max var"). For a multi-channel field
  // (xyz) max variance is greedy by residual variance, so that no two components repeat one signal.
  bool max_variance = true;
  bool standardise = true;   // false: m* = 0, s* = 1 ("No LE stand")
  int remove_first = 0;      // drop this many lowest eigenvectors before ranking
};

// Per-region statistics of the training projections on all K eigenvectors, for the summary.
struct RegionFitReport {
  Eigen::VectorXd component_variance;  // K * C (channel-major), unbiased
  double total_variance = 0;           // sum over the region's vertices and channels of var(F_ic)
  double selected_variance = 0;        // sum over the kappa selected components
};

// Streams training displacements (X - M) and accumulates projections on every region's full basis.
class LocalEigenbasisFitter {
 public:
  LocalEigenbasisFitter(std::vector<std::vector<int>> region_vertices, std::vector<Eigenbasis> bases,
                        Vertices normals, SignedDistance variant = SignedDistance::Norm);
  void add(const Vertices& displacement);
  long long count() const { return count_; }
  // InputError if fewer than two training meshes or kappa exceeds a region's K.
  std::vector<LocalEigenbasis> finish(const ComponentSelection& selection, const std::vector<std::string>& names,
                                      std::vector<RegionFitReport>* reports = nullptr) const;

 private:
  std::vector<std::vector<int>> vertices_;
  std::vector<Eigenbasis> bases_;
  Vertices normals_;
  SignedDistance variant_;
  long long count_ = 0;
  std::vector<Eigen::VectorXd> sum_, sum_sq_;                // per region, K * C: projections (shifted)
  std::vector<Eigen::MatrixXd> vertex_sum_, vertex_sum_sq_;  // per region, N_w x C: the field
  std::vector<Eigen::VectorXd> shift_;                       // first sample, for numerically stable sums
  std::vector<Eigen::MatrixXd> vertex_shift_;
  std::vector<Eigen::MatrixXd> cross_;  // per region, (K C)^2 lower triangle of sum dp dp^T (multi-channel only)
};

}  // namespace ledvae
