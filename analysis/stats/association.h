// Region x variant association by canonical correlation with one dosage column: after regressing the
// covariates C (n x c, with the intercept) out of both sides, r^2 = |Q_w' g|^2 / |g|^2 with Q_w an
// orthonormal basis of region w's residualised codes and g the residualised dosage (the squared
// canonical correlation when one side has a single column), so a block of variants costs one product.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

namespace ledvae {

class RegionAssociation {
 public:
  // region_codes[w]: n x kappa_w. InputError naming `names[w]` when a region's codes are collinear.
  RegionAssociation(const std::vector<Eigen::MatrixXd>& region_codes, const std::vector<std::string>& names,
                    const Eigen::MatrixXd& covariates);
  // dosages: n x m, NaN = missing (replaced by the variant's mean). Returns regions x m values of r^2,
  // NaN for a variant without variation after the covariates.
  Eigen::MatrixXd r2(Eigen::MatrixXd dosages) const;
  int covariate_columns() const { return static_cast<int>(covariate_basis_.cols()); }

 private:
  Eigen::MatrixXd residualise(const Eigen::MatrixXd& A) const;
  Eigen::MatrixXd covariate_basis_;
  std::vector<Eigen::MatrixXd> bases_;
};

}  // namespace ledvae
