#include "analysis/shape/signed_distance.h"

#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"

namespace ledvae {

constexpr EnumName<SignedDistance> kSignedDistanceNames[] = {
    {SignedDistance::Norm, "norm"}, {SignedDistance::Normal, "normal"}, {SignedDistance::Xyz, "xyz"}};

SignedDistance parse_signed_distance(const std::string& name) { return parse_enum(kSignedDistanceNames, name, "--signed-distance"); }
const char* signed_distance_name(SignedDistance variant) { return enum_name(kSignedDistanceNames, variant); }

int channel_count(SignedDistance variant) { return variant == SignedDistance::Xyz ? 3 : 1; }

Eigen::VectorXd signed_distances(const Vertices& d, const Vertices& normals) {
  Eigen::VectorXd sd(d.rows());
  for (Eigen::Index i = 0; i < d.rows(); ++i) {
    const double along = d.row(i).dot(normals.row(i));
    const double sign = along > 0 ? 1.0 : (along < 0 ? -1.0 : 0.0);
    sd[i] = sign * d.row(i).norm();
  }
  return sd;
}

Eigen::MatrixXd displacement_field(const Vertices& d, const Vertices& normals, SignedDistance variant) {
  switch (variant) {
    case SignedDistance::Norm: return signed_distances(d, normals);
    case SignedDistance::Normal: return d.cwiseProduct(normals).rowwise().sum();
    case SignedDistance::Xyz: return d;
  }
  return signed_distances(d, normals);
}

}  // namespace ledvae
