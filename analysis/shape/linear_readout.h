// How much of a shape a set of features can carry: the best linear read-out D ~ [1 Z] B (least squares
// on a training set), scored on a test set as the mean per-mesh mean vertex distance between read-out
// and shape, divided by the mean per-mesh mean vertex distance to the mean shape (evaluate's ratio).
// Shapes are displacements from the training mean, one row per mesh, xyz interleaved (n x 3N).
#pragma once
#include <Eigen/Core>

namespace ledvae {

struct ReadoutError {
  double mean_vertex_error = 0;      // template units
  double mean_distance_to_mean = 0;  // of the test shapes
  double relative = 0;               // the ratio
};

// InputError when the training set has fewer meshes than features + 1 or the sizes disagree.
ReadoutError linear_readout(const Eigen::MatrixXd& features_train, const Eigen::MatrixXd& shapes_train,
                            const Eigen::MatrixXd& features_test, const Eigen::MatrixXd& shapes_test);

// Scores on the first `components` principal components of the (centred) training shapes, for train
// and test: the read-out of these is the PCA reconstruction, the linear optimum for that many features.
struct PrincipalScores {
  Eigen::MatrixXd train, test;  // n x components
};
PrincipalScores principal_scores(const Eigen::MatrixXd& shapes_train, const Eigen::MatrixXd& shapes_test, int components);

}  // namespace ledvae
