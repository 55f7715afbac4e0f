// Signed distances, local eigenprojections and their fit on a training split (Foti et al. 2023).
// sd_i = sign(<d_i, n_i>) * |d_i| with d = X - M in raw units and n the template normals (sign(0) = 0);
// z_w = (U*_w^T sd[w] - m*_w) / s*_w, U*_w of shape N_w x kappa, m* and s* of length kappa.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "analysis/geometry/eigenbasis.h"
#include "analysis/geometry/mesh.h"

namespace ledvae {

Eigen::VectorXd signed_distances(const Vertices& displacement, const Vertices& normals);

struct LocalEigenbasis {
  std::vector<int> vertices;      // the region's vertices, ascending global indices
  Eigen::MatrixXd basis;          // U*, N_w x kappa
  Eigen::VectorXd mean;           // m*, kappa
  Eigen::VectorXd scale;          // s*, kappa (unbiased std of the training projections)
  std::vector<int> selected;      // kappa column indices into the ascending-eigenvalue basis
  Eigen::VectorXd eigenvalues;    // kappa eigenvalues of the selected columns
};

// Standardised local eigenprojection of one region from a full-length (N) signed-distance vector.
Eigen::VectorXd project(const LocalEigenbasis& basis, const Eigen::VectorXd& signed_distance);

struct ComponentSelection {
  int kappa = 5;
  bool max_variance = true;  // false: the first kappa in ascending eigenvalue order ("No max var")
  bool standardise = true;   // false: m* = 0, s* = 1 ("No LE stand")
  int remove_first = 0;      // drop this many lowest eigenvectors before ranking
};

// Per-region statistics of the training projections on all K eigenvectors, for the summary.
struct RegionFitReport {
  Eigen::VectorXd component_variance;  // K, unbiased
  double total_variance = 0;           // sum over the region's vertices of var(sd_i)
  double selected_variance = 0;        // sum over the kappa selected components
};

// Streams training displacements (X - M) and accumulates projections on every region's full basis.
class LocalEigenbasisFitter {
 public:
  LocalEigenbasisFitter(std::vector<std::vector<int>> region_vertices, std::vector<Eigenbasis> bases,
                        Vertices normals);
  void add(const Vertices& displacement);
  long long count() const { return count_; }
  // InputError if fewer than two training meshes or kappa exceeds a region's K.
  std::vector<LocalEigenbasis> finish(const ComponentSelection& selection, const std::vector<std::string>& names,
                                      std::vector<RegionFitReport>* reports = nullptr) const;

 private:
  std::vector<std::vector<int>> vertices_;
  std::vector<Eigenbasis> bases_;
  Vertices normals_;
  long long count_ = 0;
  std::vector<Eigen::VectorXd> sum_, sum_sq_;            // per region, K: projections (shifted)
  std::vector<Eigen::VectorXd> vertex_sum_, vertex_sum_sq_;  // per region, N_w: signed distances
  std::vector<Eigen::VectorXd> shift_, vertex_shift_;    // first sample, for numerically stable sums
};

}  // namespace ledvae
