#include "analysis/stats/f_tests.h"

#include <boost/math/distributions/fisher_f.hpp>
#include <cmath>

namespace ledvae {

double f_upper_tail(double f, double df1, double df2) {
  if (!(f > 0)) return 1.0;
  return boost::math::cdf(boost::math::complement(boost::math::fisher_f(df1, df2), f));
}

RaoF rao_f(double wilks, double p, double q, double error_df) {
  RaoF r;
  const double denominator = p * p + q * q - 5;
  const double t = denominator > 0 ? std::sqrt((p * p * q * q - 4) / denominator) : 1.0;
  r.df1 = p * q;
  r.df2 = (error_df - (p - q + 1) / 2) * t - (p * q - 2) / 2;
  const double root = std::pow(wilks, 1 / t);
  r.f = (1 - root) / root * r.df2 / r.df1;
  r.p_value = r.df2 > 0 ? f_upper_tail(r.f, r.df1, r.df2) : std::nan("");
  return r;
}

}  // namespace ledvae
