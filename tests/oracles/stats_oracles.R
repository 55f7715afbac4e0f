# Oracle values for tests/analysis/stats from R 4.2 (Debian r-base-core, r-cran-nortest). MVN is not
# packaged in Debian: mardia() and hz() below transcribe MVN 5.9's formulas (covariance divisor n).
library(nortest)
y <- log(1:30)
print(lillie.test(y), digits = 10)
x11 <- c(148, 154, 158, 160, 161, 162, 166, 170, 182, 195, 236)
print(lillie.test(x11), digits = 10)
print(ad.test(y), digits = 10)
p <- c(0.01, 0.04, 0.03, 0.005, 0.2, 0.5, 0.001, 0.049)
for (m in c("BH", "BY", "holm", "bonferroni")) { cat(m, format(p.adjust(p, m), digits = 10), "\n") }

# Multivariate data: i = 0..39, (sin i, cos 1.3 i + 0.2 sin i, ((7 i) mod 11)/11).
i <- 0:39
X <- cbind(sin(i), cos(1.3 * i) + 0.2 * sin(i), ((7 * i) %% 11) / 11)
n <- nrow(X); p <- ncol(X)
S <- ((n - 1) / n) * cov(X)
dif <- scale(X, scale = FALSE)
D <- dif %*% solve(S) %*% t(dif)
g1p <- sum(D^3) / n^2
g2p <- sum(diag(D^2)) / n
skew <- n * g1p / 6
# MVN applies a small-sample factor below n = 20 (not used here: n = 40; the n = 15 case is in
# stats_oracles.py): k <- ((p + 1) * (n + 1) * (n + 3)) / (n * ((n + 1) * (p + 1) - 6)); skew <- n * k * g1p / 6
df <- p * (p + 1) * (p + 2) / 6
kurt <- (g2p - p * (p + 2)) * sqrt(n / (8 * p * (p + 2)))
cat("mardia", format(c(g1p, skew, pchisq(skew, df, lower.tail = FALSE), g2p, kurt, 2 * (1 - pnorm(abs(kurt)))), digits = 12), "\n")
Dj <- diag(D)
Y <- X %*% solve(S) %*% t(X)
Djk <- -2 * t(Y) + matrix(diag(t(Y))) %*% matrix(rep(1, n), 1, n) + matrix(rep(1, n), n, 1) %*% diag(t(Y))
b <- 1 / (sqrt(2)) * ((2 * p + 1) / 4)^(1 / (p + 4)) * (n^(1 / (p + 4)))
HZ <- n * (1 / (n^2) * sum(sum(exp(-(b^2) / 2 * Djk))) - 2 * ((1 + (b^2))^(-p / 2)) * (1 / n) * (sum(exp(-((b^2) / (2 * (1 + (b^2)))) * Dj))) + ((1 + (2 * (b^2)))^(-p / 2)))
wb <- (1 + b^2) * (1 + 3 * b^2)
a <- 1 + 2 * b^2
mu <- 1 - a^(-p / 2) * (1 + p * b^2 / a + (p * (p + 2) * (b^4)) / (2 * a^2))
si2 <- 2 * (1 + 4 * b^2)^(-p / 2) + 2 * a^(-p) * (1 + (2 * p * b^4) / a^2 + (3 * p * (p + 2) * b^8) / (4 * a^4)) - 4 * wb^(-p / 2) * (1 + (3 * p * b^4) / (2 * wb) + (p * (p + 2) * b^8) / (2 * wb^2))
pmu <- log(sqrt(mu^4 / (si2 + mu^2)))
psi <- sqrt(log((si2 + mu^2) / mu^2))
cat("hz", format(c(HZ, 1 - plnorm(HZ, pmu, psi)), digits = 12), "\n")
