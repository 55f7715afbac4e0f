// Per-region GWAS test, at matrix-product speed. For region w with codes Y_w (n x kappa_w), covariates C
// (n x c, the intercept among them) and a variant's dosage g: the squared canonical correlation of g and
// Y_w after regressing C out of both, r^2 = |Q_w' g_r|^2 / |g_r|^2 (Q_w an orthonormal basis of the
// residualised codes, g_r the residualised dosage), tested by Wilks' Lambda = 1 - r^2, whose Rao F is
// exact for one variant: F = (r^2 / df1) / ((1 - r^2) / df2), df1 = kappa_w, df2 = OBS_CT - c - kappa_w.
// The omnibus test is the same with all latents at once (df1 = their number). A block of variants costs
// two products; a variant with missing calls is analysed on its complete cases exactly, by adding an
// indicator covariate per missing sample (equivalent to dropping it) through a rank-k update.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

namespace ledvae {

enum class MissingCalls { CompleteCase, MeanImputation };  // per variant, as plink2 --glm; or the mean dosage
const char* missing_calls_name(MissingCalls m);               // "complete-case", "mean-imputation"

// One block's results: tests (regions, then the omnibus) x variants; a variant that is not `tested`
// (monomorphic in its observed subjects, or collinear with the covariates there) has NaN statistics.
struct BlockTests {
  Eigen::MatrixXd r2, f, df1, df2, p, minus_log10_p;
  Eigen::VectorXi observed;   // OBS_CT
  Eigen::VectorXd alt_frequency;  // A1_FREQ over the observed subjects
  std::vector<char> tested;
};

class RegionGwas {
 public:
  // region_codes[w]: n x kappa_w; covariates: n x c with the intercept. InputError naming `names[w]`
  // when a region's codes are collinear after the covariates, or when the covariates are.
  RegionGwas(const std::vector<Eigen::MatrixXd>& region_codes, const std::vector<std::string>& names, const Eigen::MatrixXd& covariates);
  int regions() const { return static_cast<int>(kappa_.size()); }
  int latents() const { return static_cast<int>(latent_basis_.cols()); }
  int covariate_columns() const { return static_cast<int>(covariate_basis_.cols()); }
  int kappa(int w) const { return kappa_[static_cast<size_t>(w)]; }
  // dosages: n x m (NaN missing).
  BlockTests test(const Eigen::MatrixXf& dosages, MissingCalls missing) const;

 private:
  Eigen::MatrixXd covariate_basis_;  // n x c, orthonormal
  Eigen::MatrixXd latent_basis_;     // n x K: [Q_1 ... Q_R], each orthonormal and orthogonal to C
  Eigen::MatrixXd latent_gram_;      // K x K: latent_basis_' latent_basis_
  Eigen::MatrixXd omnibus_whitener_; // K x K: L^-1 with L L' = latent_gram_
  std::vector<int> kappa_, offset_;
};

// -log10 of P(F(df1, df2) >= F) for the F of a squared canonical correlation r2 (P = I_{1-r2}(df2/2,
// df1/2)), accurate far below the smallest double (a continued fraction in logarithms).
double minus_log10_p_of_r2(double r2, double df1, double df2);

}  // namespace ledvae
