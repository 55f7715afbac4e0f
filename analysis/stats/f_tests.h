// F-distribution tail and Rao's F approximation for Wilks' Lambda with p response variables,
// q hypothesis df and v error df: t = sqrt((p^2 q^2 - 4) / (p^2 + q^2 - 5)) (1 if that is not > 0),
// df1 = p q, df2 = (v - (p - q + 1)/2) t - (p q - 2)/2, F = (1 - L^(1/t)) / L^(1/t) * df2 / df1 (Rao 1951).
#pragma once

namespace ledvae {

double f_upper_tail(double f, double df1, double df2);  // P(F(df1, df2) >= f)

struct RaoF {
  double f = 0, df1 = 0, df2 = 0, p_value = 1;
};
RaoF rao_f(double wilks, double p, double q, double error_df);

}  // namespace ledvae
