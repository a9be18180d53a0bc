"""Slow: do the sweep's intervals cover the exact quantiles at their stated rate? The design and the interval
code of the sweep (sweep/sampling.py, sweep/quantiles.py) over 200 seeds, on the closed-form loads of
tests/fmus/load_fmu.py computed here (the FMU itself is exercised by tests/test_montecarlo.py; 200 x 256 runs
through it would take hours): given an impact F = 1e6 (a - 0.25) ~ U(0, 750 kN), M_tot = 1e5 exp(b) lognormal.

The reported interval is the distribution-free order-statistic one: for k independent draws its coverage is
P(l <= B <= u - 1), B ~ Binomial(k, q), whatever the distribution, so with the number of struck samples
k ~ Binomial(256, 0.75) the exact coverage over seeds is that probability averaged over k — computed here
from scipy's binomial, independently of the sweep's code, and >= 0.90 by construction. The P99 of ~192
struck samples has no finite 90 % upper end (0.99^192 = 0.145 > 0.05): the interval is [X_(l), open), covering
with P(B >= l) >= 0.95. Scrambled Sobol points estimate quantiles with less variance than independent draws,
so there the intervals cover at least as often. The percentile bootstrap, reported beside, covers the P50s and
the unbounded M_tot's P95 at the stated rate (tested) but under-covers the bounded F's P95 and every P99
(docs/validation.md, "Monte Carlo": measured with benchmarks/interval_coverage.py).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import binom, norm

from orchestrator.sweep.quantiles import bootstrap_interval, order_statistic_interval
from orchestrator.sweep.sampling import Input, SampleDesign

SEEDS, N, LEVEL, P_IMPACT = 200, 256, 0.90, 0.75
EXACT = {("F", 0.50): 375e3, ("F", 0.95): 712.5e3, ("F", 0.99): 742.5e3, ("M_tot", 0.50): 1e5,
         ("M_tot", 0.95): 1e5 * math.exp(0.5 * norm.ppf(0.95)), ("M_tot", 0.99): 1e5 * math.exp(0.5 * norm.ppf(0.99))}
TOL = 3 * math.sqrt(LEVEL * (1 - LEVEL) / SEEDS)       # 3 binomial standard errors of a coverage: 0.064


def _loads(design: str, seed: int) -> dict:
    d = SampleDesign(N, seed, design, [Input("a", "uniform", [0.0, 1.0]), Input("b", "normal", [0.0, 0.5])])
    v = d.values()
    a, b = np.array([x["a"] for x in v]), np.array([x["b"] for x in v])
    return {"F": 1e6 * (a[a > 0.25] - 0.25), "M_tot": 1e5 * np.exp(b[a > 0.25])}


def _coverage(design: str, interval) -> tuple[dict, dict]:
    """({(load, q): covered fraction}, {(load, q): seeds with an open upper end})."""
    hits, open_hi = dict.fromkeys(EXACT, 0), dict.fromkeys(EXACT, 0)
    for seed in range(SEEDS):
        loads = _loads(design, seed)
        for (name, q), exact in EXACT.items():
            lo, hi = interval(loads[name], q, seed)
            open_hi[(name, q)] += math.isnan(hi)
            hits[(name, q)] += (math.isnan(lo) or lo <= exact) and (math.isnan(hi) or exact <= hi)
    return {k: h / SEEDS for k, h in hits.items()}, open_hi


def _order_statistic(x, q, seed):
    return order_statistic_interval(x, q, LEVEL)


def _bootstrap(x, q, seed):
    return bootstrap_interval(x, q, LEVEL, 1000, [seed, 7])


def _exact_rate(q: float, lower_only: bool = False) -> float:
    """The order-statistic interval's coverage averaged over k ~ Binomial(N, P_IMPACT) struck samples, from the
    equal-tailed rank rule (l largest with P(B <= l-1) <= a, u smallest with P(B >= u) <= a, B ~ Bin(k, q))."""
    a, rate = (1 - LEVEL) / 2, 0.0
    for k in range(1, N + 1):
        cdf = binom.cdf(np.arange(k + 1), k, q)
        ls, us = np.nonzero(cdf[:k] <= a)[0], np.nonzero(cdf[:k] >= 1 - a)[0]
        p_lo = cdf[ls[-1]] if ls.size else 0.0                         # P(B <= l - 1)
        p_hi = 1.0 if (lower_only or not us.size) else cdf[us[0]]      # P(B <= u - 1)
        rate += binom.pmf(k, N, P_IMPACT) * (p_hi - p_lo)
    return rate


@pytest.fixture(scope="module")
def random_order_statistic():
    return _coverage("random", _order_statistic)


@pytest.mark.slow
@pytest.mark.parametrize("q", [0.50, 0.95])
def test_order_statistic_intervals_cover_at_their_exact_rate(random_order_statistic, q):
    cov, open_hi = random_order_statistic
    rate = _exact_rate(q)
    assert rate >= LEVEL
    for name in ("F", "M_tot"):
        assert abs(cov[(name, q)] - rate) <= TOL, (name, q, cov[(name, q)], rate)
        assert open_hi[(name, q)] == 0


@pytest.mark.slow
def test_p99_interval_has_an_open_upper_end_and_its_lower_end_covers(random_order_statistic):
    cov, open_hi = random_order_statistic
    rate = _exact_rate(0.99, lower_only=True)
    assert rate >= 1 - (1 - LEVEL) / 2
    for name in ("F", "M_tot"):
        assert open_hi[(name, 0.99)] == SEEDS                     # ~192 struck samples < 299 needed
        assert abs(cov[(name, 0.99)] - rate) <= TOL, (name, cov[(name, 0.99)], rate)


@pytest.mark.slow
def test_sobol_order_statistic_intervals_cover_at_least_the_stated_rate():
    cov, _ = _coverage("sobol", _order_statistic)
    assert all(c >= LEVEL - TOL for c in cov.values()), cov


@pytest.mark.slow
def test_bootstrap_beside_covers_the_p50s_and_the_unbounded_p95():
    cov, _ = _coverage("random", _bootstrap)
    for key in (("F", 0.50), ("M_tot", 0.50), ("M_tot", 0.95)):
        assert abs(cov[key] - LEVEL) <= TOL, (key, cov)
