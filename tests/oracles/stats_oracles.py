#!/usr/bin/python3
# Oracle values for tests/analysis/stats (run on a development machine with Debian's python3-scipy,
# python3-statsmodels and python3-sklearn; the tests themselves never need Python). The data sets are
# the deterministic formulas the GoogleTest fixtures rebuild.
import numpy as np
from scipy import stats
from statsmodels.multivariate.manova import MANOVA
import pandas as pd

np.set_printoptions(precision=12)

def show(name, *values):
    print(name, " ".join(repr(float(v)) for v in values))

# Shapiro-Wilk small-sample branches.
for n in (3, 5, 7, 20):
    x = [np.sin(1.7 * i) + 0.1 * i for i in range(n)]
    r = stats.shapiro(x)
    show(f"shapiro n={n}", r.statistic, r.pvalue)

# Welch t and Cohen's d: a_i = sin(i) + 0.5, i = 0..11; b_i = cos(1.3 i), i = 0..16.
a = np.array([np.sin(i) + 0.5 for i in range(12)])
b = np.array([np.cos(1.3 * i) for i in range(17)])
r = stats.ttest_ind(a, b, equal_var=False)
na, nb = len(a), len(b)
sp = np.sqrt(((na - 1) * a.var(ddof=1) + (nb - 1) * b.var(ddof=1)) / (na + nb - 2))
va, vb = a.var(ddof=1) / na, b.var(ddof=1) / nb
show("welch t p df d", r.statistic, r.pvalue, (va + vb) ** 2 / (va**2 / (na - 1) + vb**2 / (nb - 1)), (a.mean() - b.mean()) / sp)

# One-way MANOVA and MANCOVA: i = 0..35, group g = i mod 3, age = (11 i) mod 13, sex = (i // 2) mod 2,
# y1 = sin(i) + 0.3 g, y2 = cos(1.7 i) + 0.05 age, y3 = ((5 i) mod 7) / 7 + 0.1 g^2 + 0.2 sex.
rows = []
for i in range(36):
    g, age, sex = i % 3, (11 * i) % 13, (i // 2) % 2
    rows.append(dict(g=g, age=age, sex=sex, y1=np.sin(i) + 0.3 * g, y2=np.cos(1.7 * i) + 0.05 * age,
                     y3=((5 * i) % 7) / 7 + 0.1 * g * g + 0.2 * sex))
df = pd.DataFrame(rows)
for formula, label in (("y1 + y2 + y3 ~ C(g)", "manova"), ("y1 + y2 + y3 ~ C(g) + age + C(sex)", "mancova")):
    res = MANOVA.from_formula(formula, data=df).mv_test()
    t = res["C(g)"]["stat"]
    for stat in ("Pillai's trace", "Wilks' lambda"):
        row = t.loc[stat]
        show(f"{label} {stat}", row["Value"], row["F Value"], row["Num DF"], row["Den DF"], row["Pr > F"])

# Mahalanobis percentile: reference rows (sin i, cos 2i, ((3 i) mod 7)/7), i = 0..24; subject (0.9, -0.4, 0.8).
R = np.array([[np.sin(i), np.cos(2 * i), ((3 * i) % 7) / 7] for i in range(25)])
x = np.array([0.9, -0.4, 0.8])
S = np.cov(R, rowvar=False)
d2 = (x - R.mean(0)) @ np.linalg.solve(S, x - R.mean(0))
n, p = R.shape
show("mahalanobis d2 chi2pct fpct", d2, 100 * stats.chi2.cdf(d2, p), 100 * stats.f.cdf(d2 * n * (n - p) / (p * (n * n - 1)), p, n - p))

# Ledoit-Wolf shrinkage intensity of the same reference rows (sklearn, assume_centered after centring).
from sklearn.covariance import ledoit_wolf
C = R - R.mean(0)
cov, shrink = ledoit_wolf(C, assume_centered=True)
show("ledoit-wolf intensity cov00 cov01", shrink, cov[0, 0], cov[0, 1])

# Mardia's skewness with MVN's small-sample factor (n < 20): rows i = 0..14 of the multivariate data.
i = np.arange(15)
X15 = np.column_stack([np.sin(i), np.cos(1.3 * i) + 0.2 * np.sin(i), ((7 * i) % 11) / 11])
n15, p15 = X15.shape
S15 = np.cov(X15, rowvar=False) * (n15 - 1) / n15
dif15 = X15 - X15.mean(axis=0)
D15 = dif15 @ np.linalg.solve(S15, dif15.T)
g1p15 = (D15 ** 3).sum() / n15 ** 2
k15 = ((p15 + 1) * (n15 + 1) * (n15 + 3)) / (n15 * ((n15 + 1) * (p15 + 1) - 6))
small15 = n15 * k15 * g1p15 / 6
print("mardia n=15: g1p %.12g small-sample skew %.12g p %.12g" % (g1p15, small15, stats.chi2.sf(small15, p15 * (p15 + 1) * (p15 + 2) / 6)))

# Anderson-Darling with a value about 40 sd out (log-space CDF terms).
x_extreme = np.concatenate([np.log(np.arange(1, 1601)), [1000.0]])
print("anderson extreme A2 %.12g" % stats.anderson(x_extreme, "norm").statistic)
