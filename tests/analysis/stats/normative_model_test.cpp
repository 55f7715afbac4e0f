// The normative model over age: its predictive p-values are exact for a new draw under the model (a
// small reference, constant spread), calibrated at every age decile, the ends included, when the mean
// grows non-linearly and the spread grows with age (where an age band of the reference is not), its
// degrees of freedom follow the data, and it refuses ages the reference does not cover.
#include <gtest/gtest.h>

#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/non_central_f.hpp>
#include <cmath>
#include <string>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/stats/mahalanobis.h"
#include "analysis/stats/normative_model.h"

namespace ledvae {
namespace {

// A growing head: the mean of latent j rises like sqrt(age) (fast early growth), the spread by a factor
// 1 + age / 9 over 0..18, the three latents correlated; `sex` shifts latent 0.
struct Population {
  Eigen::VectorXd age;
  Eigen::MatrixXd sex;  // n x 1, 0/1
  Eigen::MatrixXd codes;
};

Eigen::Vector3d true_mean(double age, double sex) {
  return Eigen::Vector3d(2.0 * std::sqrt(age) + 0.8 * sex, 0.5 * age - 0.02 * age * age, 1.5 * std::log1p(age));
}
double true_sd(double age) { return 0.3 * (1 + age / 9); }

Population draw(int n, Rng& rng, double max_age = 18) {
  Population p{Eigen::VectorXd(n), Eigen::MatrixXd(n, 1), Eigen::MatrixXd(n, 3)};
  for (int i = 0; i < n; ++i) {
    p.age(i) = max_age * rng.uniform();
    p.sex(i, 0) = rng.uniform() < 0.5 ? 0 : 1;
    const double a = rng.normal(), b = rng.normal(), c = rng.normal();
    const Eigen::Vector3d e(a, 0.6 * a + 0.8 * b, 0.3 * a - 0.2 * b + 0.93 * c);
    p.codes.row(i) = (true_mean(p.age(i), p.sex(i, 0)) + true_sd(p.age(i)) * e).transpose();
  }
  return p;
}

// Under the model the model states (mean linear in age, constant spread) the predictive F is exact even
// for a reference of 30: over 4,000 references and new draws the rejections at 5 % and 1 % are at their
// nominal rates (the chi-square limit would reject at about 9 % here).
TEST(NormativeModel, PredictivePercentilesAreExactForANewDrawFromASmallReference) {
  Rng rng(7);
  int below_5 = 0, below_1 = 0;
  const int replications = 4000;
  NormativeFitOptions o;
  o.max_age_df = 1;
  o.spread_df = 0;
  for (int r = 0; r < replications; ++r) {
    Eigen::VectorXd age(31);
    Eigen::MatrixXd codes(31, 3);
    for (int i = 0; i < 31; ++i) {
      age(i) = 10 * rng.uniform();
      codes.row(i) << 1 + 0.3 * age(i) + rng.normal(), -0.2 * age(i) + rng.normal(), rng.normal() + 0.5 * codes(i, 0);
    }
    const NormativeModel m = NormativeModel::fit(age.head(30), Eigen::MatrixXd(30, 0), codes.topRows(30), o);
    const double new_age = std::clamp(age(30), m.age_min(), m.age_max());
    Eigen::Vector3d y = codes.row(30).transpose();
    y(0) += 0.3 * (new_age - age(30));  // moved to an age the reference covers, along the model
    y(2) += 0.5 * 0.3 * (new_age - age(30));
    const double p = m.deviation(new_age, Eigen::RowVectorXd(0), y).p_value;
    below_5 += p < 0.05;
    below_1 += p < 0.01;
  }
  const double rate_5 = static_cast<double>(below_5) / replications, rate_1 = static_cast<double>(below_1) / replications;
  EXPECT_NEAR(rate_5, 0.05, 3 * std::sqrt(0.05 * 0.95 / replications)) << rate_5;
  EXPECT_NEAR(rate_1, 0.01, 3.5 * std::sqrt(0.01 * 0.99 / replications)) << rate_1;
}

// Several thousand reference subjects with a non-linear mean and a spread that doubles over the ages:
// new subjects are flagged (p < 0.05) at the nominal rate in every age decile, the first and last
// included. Beside it, what `study profile --match` does today: the reference restricted to a two-year
// band around the subject's age with one mean and covariance; at the band edges, where the mean moves
// fastest, its rate is far above the nominal.
TEST(NormativeModel, FlagsAtTheNominalRateAtEveryAgeDecileWhereAnAgeBandDoesNot) {
  Rng rng(11);
  const Population reference = draw(4000, rng);
  const NormativeModel m = NormativeModel::fit(reference.age, reference.sex, reference.codes);
  EXPECT_GE(m.age_df(), 3) << "a sqrt-shaped growth needs curvature";
  EXPECT_EQ(m.spread_df(), 2);
  EXPECT_GT(m.spread(17.5) / m.spread(0.5), 2.5);  // the variance grows (1 + 17.5/9)^2 / (1 + 0.5/9)^2 = 7.8 times; fitted on a log-linear-ish spline
  const int per_decile = 600;
  for (int decile = 0; decile < 10; ++decile) {
    int flagged = 0, band_flagged = 0;
    for (int i = 0; i < per_decile; ++i) {
      const double age = std::clamp(1.8 * (decile + rng.uniform()), m.age_min(), m.age_max());
      const double sex = rng.uniform() < 0.5 ? 0 : 1;
      const double a = rng.normal(), b = rng.normal(), c = rng.normal();
      const Eigen::Vector3d y = true_mean(age, sex) + true_sd(age) * Eigen::Vector3d(a, 0.6 * a + 0.8 * b, 0.3 * a - 0.2 * b + 0.93 * c);
      flagged += m.deviation(age, Eigen::RowVectorXd::Constant(1, sex), y).p_value < 0.05;
      if (decile == 0 && i < 200) {  // the exact-match band [0, 2) years, same sex, for a subject at its lower edge
        std::vector<Eigen::Index> rows;
        for (Eigen::Index r = 0; r < reference.age.size(); ++r)
          if (reference.age(r) < 2 && reference.sex(r, 0) == sex) rows.push_back(r);
        const double edge_age = 0.05;
        const Eigen::Vector3d y_edge = true_mean(edge_age, sex) + true_sd(edge_age) * Eigen::Vector3d(a, 0.6 * a + 0.8 * b, 0.3 * a - 0.2 * b + 0.93 * c);
        band_flagged += ReferenceCohort(reference.codes(rows, Eigen::all)).deviation(y_edge).p_value < 0.05;
      }
    }
    const double rate = static_cast<double>(flagged) / per_decile;
    EXPECT_NEAR(rate, 0.05, 3.5 * std::sqrt(0.05 * 0.95 / per_decile)) << "age decile " << decile << ": " << rate;
    if (decile == 0) EXPECT_GT(band_flagged / 200.0, 0.15) << "the two-year band at its lower edge: " << band_flagged / 200.0;
  }
}

// A growth anomaly planted in one of four regions (its first latent 1.5 sd from the norm at the child's
// age): with Holm across the regions at 5 %, that region is flagged at the rate the non-central F predicts
// (non-centrality 1.5^2 / (1 + h0), the level alpha / 4 when it is the smallest p), and the other three
// together at most at the familywise 5 %.
TEST(NormativeModel, APlantedRegionalAnomalyIsFlaggedAtThePredictedPowerAndNoOtherRegionIs) {
  Rng rng(21);
  const int regions = 4, n = 2000;
  Eigen::VectorXd age(n);
  Eigen::MatrixXd none(n, 0);
  std::vector<Eigen::MatrixXd> codes(regions, Eigen::MatrixXd(n, 3));
  auto mean = [](int region, double a) { return Eigen::Vector3d(std::sqrt(a) + region, 0.2 * a, -0.1 * a * region); };
  auto sd = [](double a) { return 0.5 * (1 + a / 18); };
  for (int i = 0; i < n; ++i) {
    age(i) = 18 * rng.uniform();
    for (int r = 0; r < regions; ++r)
      codes[static_cast<size_t>(r)].row(i) = (mean(r, age(i)) + sd(age(i)) * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())).transpose();
  }
  std::vector<NormativeModel> models;
  for (int r = 0; r < regions; ++r) models.push_back(NormativeModel::fit(age, none, codes[static_cast<size_t>(r)]));
  const int subjects = 3000;
  int planted_flagged = 0, other_flagged = 0;
  double predicted = 0;
  for (int s = 0; s < subjects; ++s) {
    const double a = 1 + 16 * rng.uniform();
    Eigen::VectorXd p(regions);
    for (int r = 0; r < regions; ++r) {
      Eigen::Vector3d y = mean(r, a) + sd(a) * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
      if (r == 0) y(0) += 1.5 * sd(a);
      p(r) = models[static_cast<size_t>(r)].deviation(a, Eigen::RowVectorXd(0), y).p_value;
    }
    const RegionFlags flags = flag_deviating_regions(p);
    planted_flagged += flags.deviates[0];
    for (int r = 1; r < regions; ++r) other_flagged += flags.deviates[static_cast<size_t>(r)];
    const double nu = models[0].error_df(), df2 = nu - 3 + 1;
    const double critical = boost::math::quantile(boost::math::complement(boost::math::fisher_f_distribution<double>(3, df2), 0.05 / regions));
    // The band's sd^2 is S_00 g (1 + h0): the shift of 1.5 sd is 1.5 / sqrt(1 + h0) predictive sd.
    const double one_plus_h0 = std::pow(models[0].band(a, Eigen::RowVectorXd(0)).sd(0), 2) /
                               (models[0].parameters().residual_covariance(0, 0) * models[0].spread(a));
    const boost::math::non_central_f_distribution<double> shifted(3, df2, 1.5 * 1.5 / one_plus_h0);
    predicted += boost::math::cdf(boost::math::complement(shifted, critical));
  }
  predicted /= subjects;
  const double rate = static_cast<double>(planted_flagged) / subjects;
  EXPECT_NEAR(rate, predicted, 3.5 * std::sqrt(predicted * (1 - predicted) / subjects)) << "measured " << rate << ", predicted " << predicted;
  EXPECT_LE(static_cast<double>(other_flagged) / subjects, 0.05 + 3 * std::sqrt(0.05 * 0.95 / subjects)) << other_flagged;
}

TEST(NormativeModel, CrossValidationChoosesTheCurvatureTheDataHave) {
  Rng rng(3);
  Eigen::VectorXd age(1500);
  Eigen::MatrixXd codes(1500, 2);
  for (int i = 0; i < 1500; ++i) {
    age(i) = 18 * rng.uniform();
    codes.row(i) << 0.2 * age(i) + 0.5 * rng.normal(), -0.1 * age(i) + 0.5 * rng.normal();
  }
  NormativeFitOptions constant;
  constant.spread_df = 0;
  EXPECT_LE(NormativeModel::fit(age, Eigen::MatrixXd(1500, 0), codes, constant).age_df(), 2);  // a straight line
  for (int i = 0; i < 1500; ++i) codes(i, 0) += 3 * std::sin(age(i) / 3);
  EXPECT_GE(NormativeModel::fit(age, Eigen::MatrixXd(1500, 0), codes, constant).age_df(), 4);  // a wave
}

TEST(NormativeModel, RefusesAgesOutsideTheReferenceAndReferencesTooSmall) {
  Rng rng(5);
  const Population p = draw(300, rng, 10);
  const NormativeModel m = NormativeModel::fit(p.age, p.sex, p.codes);
  try {
    m.deviation(12.5, Eigen::RowVectorXd::Constant(1, 0), Eigen::Vector3d::Zero());
    ADD_FAILURE() << "extrapolated";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("age 12.5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("outside the reference's range"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(m.deviation(5, Eigen::RowVectorXd::Constant(1, 1), Eigen::Vector3d::Zero()));
  EXPECT_THROW(NormativeModel::fit(p.age.head(4), p.sex.topRows(4), p.codes.topRows(4)), InputError);
}

}  // namespace
}  // namespace ledvae
