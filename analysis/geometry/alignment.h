// Procrustes alignment of a mesh onto a reference with the same vertex order (Kabsch for rigid,
// Umeyama for similarity): x' = s R x + t minimising sum_i |x'_i - y_i|^2, det R = +1.
#pragma once
#include <Eigen/Core>
#include <string>

#include "analysis/geometry/mesh.h"

namespace ledvae {

struct Alignment {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::RowVector3d translation = Eigen::RowVector3d::Zero();
  double scale = 1.0;
  double rms_before = 0, rms_after = 0;  // root mean square vertex distance to the reference
};

// How a scan is brought onto the model's mean shape before encoding.
enum class AlignMode { None, Rigid, Similarity };
// "none", "rigid", "similarity"; UsageError naming --align otherwise.
AlignMode parse_align_mode(const std::string& text);
const char* align_mode_name(AlignMode mode);

Alignment procrustes(const Vertices& source, const Vertices& reference, bool with_scale);
// The same with a non-negative weight per pair (sum_i w_i |x'_i - y_i|^2); rms_* are weighted.
// InputError when the weights sum to zero.
Alignment weighted_procrustes(const Vertices& source, const Vertices& reference, const Eigen::VectorXd& weights,
                              bool with_scale);
Vertices apply_alignment(const Alignment& a, const Vertices& source);

// The size of a point set: the RMS distance of its points to their centroid.
double vertex_spread(const Vertices& v);
// outer(inner(x)); the inverse x = (x' - t) R / s. rms_* are not carried.
Alignment compose(const Alignment& outer, const Alignment& inner);
Alignment inverse(const Alignment& a);

}  // namespace ledvae
