#include "analysis/geometry/alignment.h"

#include <Eigen/Geometry>
#include <cmath>

#include "analysis/core/errors.h"

namespace ledvae {

Alignment procrustes(const Vertices& source, const Vertices& reference, bool with_scale) {
  // Eigen::umeyama is Umeyama (1991): the least-squares similarity (or, without scale, the Kabsch
  // rotation) with the reflection case handled; it takes points as columns.
  const Eigen::Matrix4d T = Eigen::umeyama(source.transpose(), reference.transpose(), with_scale);
  Alignment a;
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  a.scale = with_scale ? std::cbrt(sR.determinant()) : 1.0;
  a.rotation = sR / a.scale;
  a.translation = T.topRightCorner<3, 1>().transpose();
  a.rms_before = std::sqrt((source - reference).rowwise().squaredNorm().mean());
  a.rms_after = std::sqrt((apply_alignment(a, source) - reference).rowwise().squaredNorm().mean());
  return a;
}

AlignMode parse_align_mode(const std::string& text) {
  if (text == "none") return AlignMode::None;
  if (text == "rigid") return AlignMode::Rigid;
  if (text == "similarity") return AlignMode::Similarity;
  throw UsageError("--align '" + text + "': expected none, rigid or similarity");
}

const char* align_mode_name(AlignMode mode) {
  switch (mode) {
    case AlignMode::Rigid: return "rigid";
    case AlignMode::Similarity: return "similarity";
    default: return "none";
  }
}

Vertices apply_alignment(const Alignment& a, const Vertices& source) {
  return ((a.scale * (source * a.rotation.transpose())).rowwise() + a.translation);
}

}  // namespace ledvae
