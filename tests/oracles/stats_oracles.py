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
