// Generation metrics on sets of point clouds (each P x 3, rows are points): the Chamfer distance
// CD(A, B) = mean_a min_b |a - b|^2 + mean_b min_a |a - b|^2 (squared, symmetric: pytorch3d's, as the
// paper's code uses it) and, from CD matrices, MMD-CD, COV and 1-NNA (PointFlow, Yang et al. 2019;
// Achlioptas et al. 2018), and the JSD of occupancy histograms on a 28^3 grid. Matrices are indexed
// [reference, sample] unless named otherwise; the *_reference_protocol functions reproduce the
// authors' evaluation code with its role swap and transposition (evaluation_metrics.py: lgan_mmd_cov(M_sr^T), knn with M_sr as the cross block).
#pragma once
#include <Eigen/Core>
#include <functional>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

using PointCloud = Vertices;

// Exact, in single precision on the differences (the minima kept in float, the means summed in double):
// nearest neighbours through bucket grids (point_grid.h) in one frame shared by every cloud of a
// matrix, each built once and matched bucket against bucket. Throws UsageError for an empty cloud.
double chamfer_distance(const PointCloud& a, const PointCloud& b);

// CD(rows[i], cols[j]) for every pair, on `threads` threads; with `symmetric` (rows and cols the same
// set) only i < j is computed and the diagonal is 0. `tick` (optional) is called once per row done.
Eigen::MatrixXd chamfer_matrix(const std::vector<PointCloud>& rows, const std::vector<PointCloud>& cols, bool symmetric,
                               int threads, const std::function<void()>& tick = {});

// Standard definitions, from ref_by_sample (n_ref x n_sample) = CD(reference i, sample j):
double minimum_matching_distance(const Eigen::MatrixXd& ref_by_sample);  // mean over references of the nearest sample
double coverage(const Eigen::MatrixXd& ref_by_sample);  // share of references that are some sample's nearest
// Leave-one-out 1-nearest-neighbour accuracy of telling samples from references in their union
// (0.5 is ideal; 1 when the sets are told apart; 0 when each element's nearest is its copy in the other set).
double one_nearest_neighbour_accuracy(const Eigen::MatrixXd& ref_by_ref, const Eigen::MatrixXd& ref_by_sample,
                                      const Eigen::MatrixXd& sample_by_sample);

// The authors' code: lgan_mmd_cov(M_sr^T) on sample_by_ref = CD(sample i, reference j), which makes
// MMD the mean over samples of the nearest reference and COV the distinct samples that are some
// reference's nearest, over n_ref; and knn with the cross block M_sr where M_rs belongs (n_s = n_r).
struct ReferenceMmdCov {
  double mmd = 0, coverage = 0;
};
ReferenceMmdCov mmd_coverage_reference_protocol(const Eigen::MatrixXd& sample_by_ref);
double one_nearest_neighbour_accuracy_reference_protocol(const Eigen::MatrixXd& ref_by_ref, const Eigen::MatrixXd& sample_by_ref,
                                                         const Eigen::MatrixXd& sample_by_sample);

// Jensen-Shannon divergence (base 2, so in [0, 1]) between the occupancy of two sets of clouds on the
// centres of a resolution^3 grid over [-0.5, 0.5]^3 kept within radius 0.5; each point counts in its
// nearest kept cell. The points are used as given (normalise them first; see normalise_to_unit_sphere).
double jensen_shannon_divergence(const std::vector<PointCloud>& samples, const std::vector<PointCloud>& references,
                                 int resolution = 28);

// One similarity transform for both sets, fixed by the references: their centroid to the origin and
// their farthest point to radius 0.5 (the grid's sphere), so shapes keep their relative sizes.
void normalise_to_unit_sphere(std::vector<PointCloud>& samples, std::vector<PointCloud>& references);

}  // namespace ledvae
