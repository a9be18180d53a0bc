"""Coverage of the quantile intervals a Monte-Carlo sweep could report (docs/validation.md, "Monte Carlo":
interval coverage). Not a test: it measures each candidate over many seeds on the closed-form loads of
tests/fmus/load_fmu.py (a ~ U(0, 1), b ~ N(0, 0.5); impact when a > 0.25; F = 1e6 (a - 0.25) ~ U(0, 750 kN)
and M_tot = 1e5 exp(b) given an impact) with the sweep's own designs (sweep/sampling.py).

    python benchmarks/interval_coverage.py [--seeds 400] [--n 256] [--level 0.90]

Candidates: ``percentile`` bootstrap (Efron & Tibshirani 1993, ch. 13), ``smoothed`` bootstrap (a Gaussian
kernel of Silverman's bandwidth added to each resample; Hall, DiCiccio & Romano 1989), ``BCa``
(scipy.stats.bootstrap) and the distribution-free ``order-statistic`` interval (sweep/quantiles.py).
Prints the fraction of seeds whose interval covers the exact quantile, and the median width / exact value.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.stats import bootstrap, norm

from orchestrator.sweep.quantiles import bootstrap_interval, order_statistic_interval
from orchestrator.sweep.sampling import Input, SampleDesign

Q = (0.50, 0.95, 0.99)


def exact(name: str, q: float) -> float:
    return 750e3 * q if name == "F" else 1e5 * math.exp(0.5 * norm.ppf(q))


def smoothed_interval(x, q, level, resamples, seed):
    rng = np.random.default_rng(seed)
    h = 0.9 * min(np.std(x), (np.quantile(x, 0.75) - np.quantile(x, 0.25)) / 1.34) * x.size ** -0.2
    r = x[rng.integers(0, x.size, size=(resamples, x.size))] + h * rng.standard_normal((resamples, x.size))
    return tuple(np.quantile(np.quantile(r, q, axis=1), [(1 - level) / 2, (1 + level) / 2]))


def bca_interval(x, q, level, resamples, seed):
    ci = bootstrap((x,), lambda s, axis: np.quantile(s, q, axis=axis), confidence_level=level,
                   n_resamples=resamples, method="BCa", random_state=np.random.default_rng(seed)).confidence_interval
    return ci.low, ci.high


METHODS = {
    "percentile": lambda x, q, lv, s: bootstrap_interval(x, q, lv, 1000, s),
    "smoothed": lambda x, q, lv, s: smoothed_interval(x, q, lv, 1000, s),
    "BCa": lambda x, q, lv, s: bca_interval(x, q, lv, 1000, s),
    "order-statistic": lambda x, q, lv, s: order_statistic_interval(x, q, lv),
}


def measure(design: str, seeds: int, n: int, level: float) -> dict:
    out = {}
    for seed in range(seeds):
        d = SampleDesign(n, seed, design, [Input("a", "uniform", [0.0, 1.0]), Input("b", "normal", [0.0, 0.5])])
        v = d.values()
        a, b = np.array([x["a"] for x in v]), np.array([x["b"] for x in v])
        loads = {"F": 1e6 * (a[a > 0.25] - 0.25), "M_tot": 1e5 * np.exp(b[a > 0.25])}
        for name, x in loads.items():
            for q in Q:
                e = exact(name, q)
                for m, f in METHODS.items():
                    lo, hi = f(x, q, level, [seed, 7])
                    lo = -math.inf if math.isnan(lo) else lo
                    hi = math.inf if math.isnan(hi) else hi
                    rec = out.setdefault((name, q, m), [0, [], 0])
                    rec[0] += lo <= e <= hi
                    rec[1].append((hi - lo) / e)
                    rec[2] += math.isinf(hi) or math.isinf(lo)
    return {k: (h / seeds, float(np.median(w)), unb) for k, (h, w, unb) in out.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=400)
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--level", type=float, default=0.90)
    ap.add_argument("--designs", default="random,sobol")
    a = ap.parse_args()
    se = math.sqrt(a.level * (1 - a.level) / a.seeds)
    print(f"{a.seeds} seeds, n = {a.n}, level {a.level}; one binomial s.e. of a coverage {se:.3f}")
    for design in a.designs.split(","):
        t = time.perf_counter()
        res = measure(design, a.seeds, a.n, a.level)
        print(f"\n{design} ({time.perf_counter() - t:.0f} s)\n| load | q | method | coverage | median width/exact | "
              "seeds with an open end |\n|---|---|---|---|---|---|")
        for (name, q, m), (c, w, unb) in res.items():
            print(f"| {name} | P{round(q * 100)} | {m} | {c:.3f} | {w:.3f} | {unb} |")


if __name__ == "__main__":
    main()
