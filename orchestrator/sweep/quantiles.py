"""Statistics of a Monte-Carlo sweep (montecarlo.py): quantiles with percentile-bootstrap intervals, the
Clopper-Pearson interval of a probability, the rank of a published value in a sample, Spearman rank
correlations.

- ``quantile(x, q)``: the sample quantile, linear interpolation between order statistics (Hyndman & Fan
  definition 7, numpy's default).
- ``bootstrap_interval(x, q, level, resamples, seed)``: the percentile bootstrap (Efron & Tibshirani 1993,
  ch. 13): the quantile of ``resamples`` resamples with replacement, its (1 - level)/2 and (1 + level)/2
  quantiles. It treats the sample as independent draws; for scrambled Sobol and Latin-hypercube designs, whose
  estimates vary less than independent draws', the interval is conservative (covers at least ``level``,
  tests/test_montecarlo_coverage.py).
- ``binomial_interval(k, n, level)``: Clopper & Pearson (1934), exact: Beta(level quantiles).
"""
from __future__ import annotations

import numpy as np


def quantile(x, q: float) -> float:
    return float(np.quantile(np.asarray(x, dtype=float), q))


def bootstrap_interval(x, q: float, level: float, resamples: int, seed) -> tuple[float, float]:
    """Percentile-bootstrap interval of the q-quantile of ``x`` (module docstring)."""
    x = np.asarray(x, dtype=float)
    if x.size < 2:
        return (float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    est = np.empty(resamples)
    block = max(1, 2_000_000 // x.size)                # bounded memory: resamples in blocks
    for i in range(0, resamples, block):
        m = min(block, resamples - i)
        est[i:i + m] = np.quantile(x[rng.integers(0, x.size, size=(m, x.size))], q, axis=1)
    lo, hi = np.quantile(est, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def order_statistic_ranks(n: int, q: float, level: float) -> tuple[int | None, int | None]:
    """1-based ranks (l, u) of the distribution-free interval [X_(l), X_(u)] of the q-quantile from n
    independent draws (Hahn & Meeker 1991, sec. 5.2): with B ~ Binomial(n, q) the number of draws at or below
    the quantile, X_(l) <= x_q <= X_(u) whenever l <= B <= u - 1, so the coverage P(l <= B <= u - 1) >= level
    for every continuous distribution. l is the largest rank with P(B <= l - 1) <= (1 - level)/2, u the
    smallest with P(B >= u) <= (1 - level)/2; None where no rank in 1..n qualifies (that end is open)."""
    from scipy.stats import binom
    a = (1 - level) / 2
    k = np.arange(n + 1)
    cdf = binom.cdf(k, n, q)                           # cdf[j] = P(B <= j)
    lows = np.nonzero(cdf[:n] <= a)[0]                 # l - 1 = j with P(B <= j) <= a
    highs = np.nonzero(cdf[:n] >= 1 - a)[0]            # u - 1 = j with P(B >= j + 1) <= a
    return (int(lows[-1]) + 1 if lows.size else None, int(highs[0]) + 1 if highs.size else None)


def order_statistic_interval(x, q: float, level: float) -> tuple[float, float]:
    """The distribution-free interval of the q-quantile of ``x`` (order_statistic_ranks); nan at an open end
    (too few samples for that tail: the upper end of P99 needs n >= log((1 - level)/2) / log(0.99), 299 at
    90 %)."""
    x = np.sort(np.asarray(x, dtype=float))
    if x.size < 1:
        return (float("nan"), float("nan"))
    lo, hi = order_statistic_ranks(x.size, q, level)
    return (float(x[lo - 1]) if lo else float("nan"), float(x[hi - 1]) if hi else float("nan"))


def binomial_interval(k: int, n: int, level: float) -> tuple[float, float]:
    """Clopper-Pearson interval of a probability from k successes in n trials."""
    from scipy.stats import beta
    if n == 0:
        return (float("nan"), float("nan"))
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return lo, hi


def rank_of(x, value: float) -> float:
    """The fraction of the sample at or below ``value`` (its empirical CDF there)."""
    x = np.asarray(x, dtype=float)
    return float(np.mean(x <= value)) if x.size else float("nan")


def spearman(u, y) -> float:
    """Spearman's rank correlation of two equally long samples (nan when either is constant)."""
    from scipy.stats import spearmanr
    u, y = np.asarray(u, dtype=float), np.asarray(y, dtype=float)
    if u.size < 3 or np.ptp(u) == 0 or np.ptp(y) == 0:
        return float("nan")
    return float(spearmanr(u, y).statistic)
