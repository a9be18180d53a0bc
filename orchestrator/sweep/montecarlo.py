"""The outputs of a Monte-Carlo sweep (a sweep file with ``samples:``, docs/scenario.md "Monte Carlo"):

- ``samples.csv``: one row per sample and layout — sample, layout, design, seed, the sampled inputs, status,
  F, M_tot, M*, struck, first impact time, point and lateral speed, error. SI values at full precision, no
  timing: the same file and seed give the same bytes on every backend, and a resumed sweep the same bytes as
  an uninterrupted one.
- ``design_loads.csv`` (long form: layout, quantity, estimate, low, high, boot_low, boot_high, n) and
  ``design_loads.md``: per layout the probability of an impact (Clopper-Pearson interval) and, *given an
  impact* (over the struck samples), P50 / P95 / P99 of F, M_tot and M* with the distribution-free
  order-statistic interval (low, high; empty at an open end) and, beside it, the percentile bootstrap's
  (boot_low, boot_high), which under-covers near a bound and in the tails (quantiles.py; docs/validation.md,
  "Monte Carlo"); the P95 of F against the number of samples (the first 16, 32, ... of the design); where the layout's ``reference`` values (the
  paper's) lie in those distributions; the inputs ranked by Spearman's rank correlation with each output
  (struck as 0/1, a load 0 where the wall was not struck; a choice input by its index in the list).
- ``design_loads.png`` (montecarlo_plot.py): CDFs per layout, F against the lateral impact speed, the ranking.
"""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from .quantiles import binomial_interval, bootstrap_interval, order_statistic_interval, quantile, rank_of, spearman
from .results_table import CaseRow, _csv_value
from .spec import SweepSpec

LOADS = (("peak_impact_force_N", "F", "kN", 1e-3), ("peak_M_tot_Nm", "M_tot", "kN·m", 1e-3),
         ("peak_M_star_Nm_per_m", "M*", "kN·m/m", 1e-3))
QUANTILES = (0.50, 0.95, 0.99)
OUTPUTS = ("peak_impact_force_N", "peak_M_tot_Nm", "peak_M_star_Nm_per_m", "struck", "first_impact_time_s",
           "first_impact_point", "first_impact_speed_m_s")


def samples_csv(spec: SweepSpec, rows: list[CaseRow]) -> str:
    d = spec.samples
    keys = [i.key for i in d.inputs]
    by_name = {r.case: r for r in rows}
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["sample", "layout", "design", "seed", *keys, "status", *OUTPUTS, "error"])
    for c in spec.cases:
        r = by_name[c.name]
        s = (r.summary or {}) if r.status == "completed" else {}
        err = " ".join(r.error.split()) if r.error else None
        w.writerow([c.sample, c.layout, d.design, d.seed, *[_csv_value(c.sampled[k]) for k in keys], r.status,
                    *[_csv_value(s.get(k)) for k in OUTPUTS], _csv_value(err)])
    return buf.getvalue()


def _layout_rows(spec: SweepSpec, rows: list[CaseRow]) -> dict[str, list[tuple]]:
    """{layout: [(case, row)]} in the file's order."""
    by_name = {r.case: r for r in rows}
    out: dict[str, list[tuple]] = {}
    for c in spec.cases:
        out.setdefault(c.layout, []).append((c, by_name[c.name]))
    return out


def _struck_loads(pairs, field: str) -> list[float]:
    return [float(r.summary[field]) for _, r in pairs if r.status == "completed" and (r.summary or {}).get("struck")
            and r.summary.get(field) is not None]


def layout_stats(spec: SweepSpec, li: int, layout: str, pairs) -> list[dict]:
    """The long-form statistics of one layout (module docstring)."""
    d = spec.samples
    done = [r for _, r in pairs if r.status == "completed"]
    k = sum(bool((r.summary or {}).get("struck")) for r in done)
    lo, hi = binomial_interval(k, len(done), d.confidence)
    out = [_row(layout, "P(impact)", k / len(done) if done else math.nan, (lo, hi), len(done)),
           _row(layout, "failed samples", len(pairs) - len(done), (None, None), len(pairs))]
    ref = pairs[0][0].reference if pairs else {}
    for fi, (field, name, _, _) in enumerate(LOADS):
        x = _struck_loads(pairs, field)
        for qi, q in enumerate(QUANTILES):
            boot = bootstrap_interval(x, q, d.confidence, d.bootstrap, [d.seed, li, fi, qi])
            out.append(_row(layout, f"{name} P{round(q * 100)}", quantile(x, q) if x else math.nan,
                            _open(order_statistic_interval(x, q, d.confidence)) if x else (math.nan, math.nan),
                            len(x), boot))
        if field in ref:
            out.append(_row(layout, f"{name} {spec.reference_label} rank", rank_of(x, ref[field]), (None, None), len(x)))
    return out


def _row(layout, quantity, estimate, ci, n, boot=(None, None)) -> dict:
    return dict(layout=layout, quantity=quantity, estimate=estimate, low=ci[0], high=ci[1], boot_low=boot[0],
                boot_high=boot[1], n=n)


def _open(ci):
    """An open end of an order-statistic interval (nan from quantiles.py) as None: empty in the csv."""
    return tuple(None if isinstance(v, float) and math.isnan(v) else v for v in ci)


def p95_convergence(spec: SweepSpec, pairs) -> list[tuple[int, int, float, float, float]]:
    """(samples, struck, P95 of F, low, high) over the first 16, 32, ... samples of the design and all of them;
    the order-statistic interval (None at an open end)."""
    d = spec.samples
    sizes = sorted({n for n in (2 ** m for m in range(4, 30)) if n < len(pairs)} | {len(pairs)})
    out = []
    for n in sizes:
        x = _struck_loads(pairs[:n], "peak_impact_force_N")
        lo, hi = _open(order_statistic_interval(x, 0.95, d.confidence)) if x else (math.nan, math.nan)
        out.append((n, len(x), quantile(x, 0.95) if x else math.nan, lo, hi))
    return out


def _numeric(inp, v) -> float:
    if inp.kind == "choice":
        return float(inp.params.index(v))
    return float(v)


def sensitivity(spec: SweepSpec, pairs) -> list[tuple[str, dict[str, float]]]:
    """[(input, {output: Spearman rho})], ranked by the largest |rho| over the outputs."""
    done = [(c, r) for c, r in pairs if r.status == "completed"]
    outs = {"struck": [float(bool(r.summary.get("struck"))) for _, r in done]}
    for field, name, _, _ in LOADS:
        outs[name] = [float(r.summary.get(field) or 0.0) for _, r in done]
    ranking = []
    for inp in spec.samples.inputs:
        u = [_numeric(inp, c.sampled[inp.key]) for c, _ in done]
        ranking.append((inp.key, {o: spearman(u, y) for o, y in outs.items()}))
    return sorted(ranking, key=lambda kv: -max((abs(v) for v in kv[1].values() if not math.isnan(v)), default=0.0))


def design_loads_csv(stats: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = ("estimate", "low", "high", "boot_low", "boot_high", "n")
    w.writerow(["layout", "quantity", *cols])
    for s in stats:
        w.writerow([s["layout"], s["quantity"], *[_csv_value(s[k]) for k in cols]])
    return buf.getvalue()


def write_montecarlo(spec: SweepSpec, rows: list[CaseRow], out: Path) -> list[Path]:
    """samples.csv, design_loads.csv / .md and (with matplotlib) design_loads.png."""
    from .montecarlo_report import design_loads_markdown

    layouts = _layout_rows(spec, rows)
    stats, conv, sens = [], {}, {}
    for li, (layout, pairs) in enumerate(layouts.items()):
        stats += layout_stats(spec, li, layout, pairs)
        conv[layout] = p95_convergence(spec, pairs)
        sens[layout] = sensitivity(spec, pairs)
    paths = [out / "samples.csv", out / "design_loads.csv", out / "design_loads.md"]
    paths[0].write_text(samples_csv(spec, rows))
    paths[1].write_text(design_loads_csv(stats))
    paths[2].write_text(design_loads_markdown(spec, stats, conv, sens))
    try:
        from .montecarlo_plot import write_design_loads_plot
        paths.append(write_design_loads_plot(spec, layouts, out / "design_loads.png"))
    except ImportError:
        pass
    return paths
