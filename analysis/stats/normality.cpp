#include "analysis/stats/normality.h"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <vector>

#include "analysis/stats/moments.h"

namespace ledvae {

namespace {

const boost::math::normal standard_normal;

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
double normal_upper(double z) { return 0.5 * std::erfc(z / std::sqrt(2.0)); }

// log Phi(z) without underflow: directly down to z = -20 (erfc is then about 1e-89, still full
// precision), below that log phi(z) + log of Mills' ratio, Phi(z) / phi(z) = 1 / (x + 1 / (x + 2 / (x + ...)))
// with x = -z, by the modified Lentz continued fraction (it converges in a few terms for x >= 20).
double log_normal_cdf(double z) {
  if (z >= -20) return std::log(normal_cdf(z));
  const double x = -z, tiny = 1e-300;
  double f = x, c = x, d = 0;
  for (int k = 1; k < 200; ++k) {
    d = x + k * d;
    d = 1 / (std::fabs(d) < tiny ? tiny : d);
    c = x + k / c;
    const double delta = c * d;
    f *= delta;
    if (std::fabs(delta - 1) < 1e-16) break;
  }
  return -0.5 * z * z - 0.5 * std::log(2 * M_PI) - std::log(f);
}
double normal_quantile(double p) { return boost::math::quantile(standard_normal, p); }

// c[0] + c[1] x + c[2] x^2 + ...
template <size_t K>
double polynomial(const double (&c)[K], double x) {
  double value = 0;
  for (size_t k = K; k-- > 0;) value = value * x + c[k];
  return value;
}

std::vector<double> sorted_values(const Eigen::Ref<const Eigen::VectorXd>& x) {
  std::vector<double> v(x.data(), x.data() + x.size());
  if (x.innerStride() != 1) for (Eigen::Index i = 0; i < x.size(); ++i) v[i] = x[i];
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

TestResult shapiro_wilk(const Eigen::Ref<const Eigen::VectorXd>& x) {
  require_testable(x, 3, "Shapiro-Wilk test");
  const std::vector<double> v = sorted_values(x);
  const long n = static_cast<long>(v.size());
  const double an = static_cast<double>(n);
  const long half = n / 2;
  // Royston's coefficients a_1..a_half for the upper half (a_{n+1-i} = -a_i), positive.
  std::vector<double> a(half + 1, 0.0);
  if (n == 3) {
    a[1] = std::sqrt(0.5);
  } else {
    std::vector<double> m(half + 1);
    double summ2 = 0;
    for (long i = 1; i <= half; ++i) {
      m[i] = -normal_quantile((i - 0.375) / (an + 0.25));
      summ2 += m[i] * m[i];
    }
    summ2 *= 2.0;
    const double ssumm2 = std::sqrt(summ2), rsn = 1.0 / std::sqrt(an);
    static const double c1[] = {0.0, 0.221157, -0.147981, -2.07119, 4.434685, -2.706056};
    static const double c2[] = {0.0, 0.042981, -0.293762, -1.752461, 5.682633, -3.582633};
    const double a1 = polynomial(c1, rsn) + m[1] / ssumm2;
    long first_scaled;
    double fac;
    if (n > 5) {
      const double a2 = m[2] / ssumm2 + polynomial(c2, rsn);
      fac = std::sqrt((summ2 - 2.0 * m[1] * m[1] - 2.0 * m[2] * m[2]) / (1.0 - 2.0 * a1 * a1 - 2.0 * a2 * a2));
      a[2] = a2;
      first_scaled = 3;
    } else {
      fac = std::sqrt((summ2 - 2.0 * m[1] * m[1]) / (1.0 - 2.0 * a1 * a1));
      first_scaled = 2;
    }
    a[1] = a1;
    for (long i = first_scaled; i <= half; ++i) a[i] = m[i] / fac;
  }
  // W as the squared correlation of the data with the coefficients; 1 - W computed directly so that
  // W close to 1 keeps its precision (as AS R94 does).
  const double range = v.back() - v.front();
  std::vector<double> coef(n, 0.0);
  for (long i = 0; i < half; ++i) {
    coef[i] = -a[i + 1];
    coef[n - 1 - i] = a[i + 1];
  }
  double mean_coef = 0, mean_x = 0;
  for (long i = 0; i < n; ++i) {
    mean_coef += coef[i];
    mean_x += v[i] / range;
  }
  mean_coef /= an;
  mean_x /= an;
  double ssa = 0, ssx = 0, sax = 0;
  for (long i = 0; i < n; ++i) {
    const double da = coef[i] - mean_coef, dx = v[i] / range - mean_x;
    ssa += da * da;
    ssx += dx * dx;
    sax += da * dx;
  }
  const double root = std::sqrt(ssa * ssx);
  const double w1 = (root - sax) * (root + sax) / (ssa * ssx);
  TestResult r;
  r.statistic = 1.0 - w1;
  if (n == 3) {
    const double pi6 = 6.0 / M_PI, stqr = M_PI / 3.0;
    r.p_value = std::max(0.0, pi6 * (std::asin(std::sqrt(r.statistic)) - stqr));
    return r;
  }
  double y = std::log(w1), mu, sigma;
  if (n <= 11) {
    const double gamma = -2.273 + 0.459 * an;
    if (y >= gamma) {
      r.p_value = 1e-99;
      return r;
    }
    y = -std::log(gamma - y);
    static const double c3[] = {0.544, -0.39978, 0.025054, -6.714e-4};
    static const double c4[] = {1.3822, -0.77857, 0.062767, -0.0020322};
    mu = polynomial(c3, an);
    sigma = std::exp(polynomial(c4, an));
  } else {
    const double ln_n = std::log(an);
    static const double c5[] = {-1.5861, -0.31082, -0.083751, 0.0038915};
    static const double c6[] = {-0.4803, -0.082676, 0.0030302};
    mu = polynomial(c5, ln_n);
    sigma = std::exp(polynomial(c6, ln_n));
  }
  r.p_value = normal_upper((y - mu) / sigma);
  if (n > 5000) r.note = "n > 5000: Royston's p-value approximation is extrapolated beyond its range";
  return r;
}

AndersonDarlingResult anderson_darling(const Eigen::Ref<const Eigen::VectorXd>& x) {
  require_testable(x, 8, "Anderson-Darling test");
  const std::vector<double> v = sorted_values(x);
  const long n = static_cast<long>(v.size());
  const double an = static_cast<double>(n);
  const Moments mom = moments(x);
  double h = 0;
  for (long i = 0; i < n; ++i) {
    const double lower = (v[i] - mom.mean) / mom.sd, upper = (v[n - 1 - i] - mom.mean) / mom.sd;
    h += (2.0 * (i + 1) - 1.0) * (log_normal_cdf(lower) + log_normal_cdf(-upper));
  }
  AndersonDarlingResult r;
  r.a2 = -an - h / an;
  r.z = r.a2 * (1.0 + 0.75 / an + 2.25 / (an * an));
  const double z = r.z;
  if (z < 0.2) r.p_value = 1.0 - std::exp(-13.436 + 101.14 * z - 223.73 * z * z);
  else if (z < 0.34) r.p_value = 1.0 - std::exp(-8.318 + 42.796 * z - 59.938 * z * z);
  else if (z < 0.6) r.p_value = std::exp(0.9177 - 4.279 * z - 1.38 * z * z);
  else if (z < 10) r.p_value = std::exp(1.2937 - 5.709 * z + 0.0186 * z * z);
  else r.p_value = 3.7e-24;
  return r;
}

TestResult dagostino_pearson(const Eigen::Ref<const Eigen::VectorXd>& x) {
  require_testable(x, 8, "D'Agostino-Pearson test");
  const double n = static_cast<double>(x.size());
  const Moments m = moments(x);
  // Skewness test (D'Agostino 1970).
  double y = m.skewness * std::sqrt((n + 1) * (n + 3) / (6.0 * (n - 2)));
  const double beta2 = 3.0 * (n * n + 27 * n - 70) * (n + 1) * (n + 3) / ((n - 2) * (n + 5) * (n + 7) * (n + 9));
  const double w2 = -1 + std::sqrt(2 * (beta2 - 1));
  const double delta = 1 / std::sqrt(0.5 * std::log(w2));
  const double alpha = std::sqrt(2.0 / (w2 - 1));
  if (y == 0) y = 1;
  const double z_skew = delta * std::log(y / alpha + std::sqrt((y / alpha) * (y / alpha) + 1));
  // Kurtosis test (Anscombe & Glynn 1983).
  const double b2 = m.excess_kurtosis + 3.0;
  const double expected = 3.0 * (n - 1) / (n + 1);
  const double variance = 24.0 * n * (n - 2) * (n - 3) / ((n + 1) * (n + 1) * (n + 3) * (n + 5));
  const double xk = (b2 - expected) / std::sqrt(variance);
  const double sqrt_beta1 = 6.0 * (n * n - 5 * n + 2) / ((n + 7) * (n + 9)) * std::sqrt(6.0 * (n + 3) * (n + 5) / (n * (n - 2) * (n - 3)));
  const double a = 6.0 + 8.0 / sqrt_beta1 * (2.0 / sqrt_beta1 + std::sqrt(1 + 4.0 / (sqrt_beta1 * sqrt_beta1)));
  const double term1 = 1 - 2 / (9.0 * a);
  const double denom = 1 + xk * std::sqrt(2 / (a - 4.0));
  const double term2 = (denom > 0 ? 1.0 : -1.0) * std::cbrt((1 - 2.0 / a) / std::fabs(denom));
  const double z_kurt = (term1 - term2) / std::sqrt(2 / (9.0 * a));
  TestResult r;
  r.statistic = z_skew * z_skew + z_kurt * z_kurt;
  r.p_value = std::exp(-0.5 * r.statistic);  // chi^2(2) upper tail
  if (x.size() < 20) r.note = "n < 20: the kurtosis test's normal approximation is unreliable";
  return r;
}

namespace {
double ks_distance_sorted(const std::vector<double>& z) {
  const double n = static_cast<double>(z.size());
  double d = 0;
  for (size_t i = 0; i < z.size(); ++i) {
    const double p = normal_cdf(z[i]);
    d = std::max({d, (i + 1) / n - p, p - i / n});
  }
  return d;
}
}  // namespace

TestResult lilliefors(const Eigen::Ref<const Eigen::VectorXd>& x) {
  require_testable(x, 5, "Lilliefors test");
  const Moments mom = moments(x);
  std::vector<double> z = sorted_values(x);
  for (double& value : z) value = (value - mom.mean) / mom.sd;
  const double k = ks_distance_sorted(z);
  const double n = static_cast<double>(z.size());
  const double kd = n <= 100 ? k : k * std::pow(n / 100.0, 0.49);
  const double nd = n <= 100 ? n : 100.0;
  double p = std::exp(-7.01256 * kd * kd * (nd + 2.78019) + 2.99587 * kd * std::sqrt(nd + 2.78019) - 0.122119 +
                      0.974598 / std::sqrt(nd) + 1.67997 / nd);
  if (p > 0.1) {
    const double kk = (std::sqrt(n) - 0.01 + 0.85 / std::sqrt(n)) * k;
    if (kk <= 0.302) p = 1.0;
    else if (kk <= 0.5) p = 2.76773 - 19.828315 * kk + 80.709644 * kk * kk - 138.55152 * std::pow(kk, 3) + 81.218052 * std::pow(kk, 4);
    else if (kk <= 0.9) p = -4.901232 + 40.662806 * kk - 97.490286 * kk * kk + 94.029866 * std::pow(kk, 3) - 32.355711 * std::pow(kk, 4);
    else if (kk <= 1.31) p = 6.198765 - 19.558097 * kk + 23.186922 * kk * kk - 12.234627 * std::pow(kk, 3) + 2.423045 * std::pow(kk, 4);
    else p = 0.0;
  }
  TestResult r;
  r.statistic = k;
  r.p_value = std::clamp(p, 0.0, 1.0);
  return r;
}

double ks_distance_to_standard_normal(const Eigen::Ref<const Eigen::VectorXd>& z) {
  return z.size() == 0 ? 0.0 : ks_distance_sorted(sorted_values(z));
}

}  // namespace ledvae
