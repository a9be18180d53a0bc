"""``design_loads.md`` of a Monte-Carlo sweep (montecarlo.py computes the numbers; this lays them out)."""
from __future__ import annotations

import math

from .montecarlo import LOADS, QUANTILES
from .spec import SweepSpec


def _num(v, scale=1.0, fmt="{:.1f}") -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return fmt.format(v * scale)


def _end(v, scale, open_text) -> str:
    return open_text if v is None else _num(v, scale)


def _layout_table(spec: SweepSpec, stats: list[dict], layout: str) -> list[str]:
    s = {x["quantity"]: x for x in stats if x["layout"] == layout}
    pct = int(round(spec.samples.confidence * 100))
    p = s["P(impact)"]
    lines = [f"P(impact) = {_num(p['estimate'], 1, '{:.3f}')} ({pct} % interval {_num(p['low'], 1, '{:.3f}')}–"
             f"{_num(p['high'], 1, '{:.3f}')}, Clopper-Pearson) from {p['n']} completed samples; "
             f"{s['failed samples']['estimate']} failed.", "",
             f"Given an impact (over the struck samples), with {pct} % distribution-free order-statistic intervals "
             "(\"open\": too few struck samples for that end at this level) and, in the second table, the "
             "percentile bootstrap's (it under-covers near a bound and in the tails):", "",
             "| quantity | n | " + " | ".join(f"P{round(q * 100)} [{pct} % CI]" for q in QUANTILES)
             + f" | {spec.reference_label} | {spec.reference_label}'s rank |",
             "|---|---|" + "---|" * len(QUANTILES) + "---|---|"]
    boot = ["", "| quantity | " + " | ".join(f"P{round(q * 100)} bootstrap [{pct} %]" for q in QUANTILES) + " |",
            "|---|" + "---|" * len(QUANTILES)]
    ref = next((c.reference for c in spec.cases if c.layout == layout), {})
    for field, name, unit, scale in LOADS:
        xs = [s[f"{name} P{round(q * 100)}"] for q in QUANTILES]
        cells = [f"{_num(x['estimate'], scale)} [{_end(x['low'], scale, 'open')}, {_end(x['high'], scale, 'open')}]"
                 for x in xs]
        rank = s.get(f"{name} {spec.reference_label} rank")
        lines.append(f"| {name} [{unit}] | {s[f'{name} P50']['n']} | " + " | ".join(cells) + f" | "
                     f"{_num(ref.get(field), scale)} | {_num(rank['estimate'] * 100, 1, '{:.0f} %') if rank else '–'} |")
        boot.append(f"| {name} [{unit}] | " + " | ".join(f"[{_num(x['boot_low'], scale)}, {_num(x['boot_high'], scale)}]"
                                                        for x in xs) + " |")
    return lines + boot


def _convergence(spec: SweepSpec, conv) -> list[str]:
    pct = int(round(spec.samples.confidence * 100))
    lines = ["", f"P95 of F against the number of samples (the first n of the design; {pct} % order-statistic "
             "interval):", "", "| samples | struck | P95 F [kN] | interval [kN] |", "|---|---|---|---|"]
    for n, k, p, lo, hi in conv:
        lines.append(f"| {n} | {k} | {_num(p, 1e-3)} | {_end(lo, 1e-3, 'open')}–{_end(hi, 1e-3, 'open')} |")
    return lines


def _sensitivity(sens) -> list[str]:
    outs = list(sens[0][1]) if sens else []
    lines = ["", "Inputs ranked by Spearman's rank correlation ρ with the outputs (a load is 0 where the wall was "
             "not struck):", "", "| input | " + " | ".join(f"ρ {o}" for o in outs) + " |",
             "|---|" + "---|" * len(outs)]
    for key, rho in sens:
        lines.append(f"| {key} | " + " | ".join(_num(rho[o], 1, "{:+.2f}") for o in outs) + " |")
    return lines


def design_loads_markdown(spec: SweepSpec, stats, conv, sens) -> str:
    d = spec.samples
    inputs = "; ".join(f"`{i.key}` {i.kind} {i.params}" + (f" within {list(i.within)}" if i.within else "")
                       + (" written to " + ", ".join(f"`{k}`" for k in i.sets) if i.sets else "") for i in d.inputs)
    out = [f"# Design loads: {spec.name}", "", *( [spec.description.strip(), ""] if spec.description else []),
           f"{d.n} samples per layout, {d.design} design, seed {d.seed}; inputs: {inputs}.", ""]
    for layout in conv:
        out += [f"## Layout {layout or '(base)'}", ""] + _layout_table(spec, stats, layout)
        out += _convergence(spec, conv[layout]) + _sensitivity(sens[layout]) + [""]
    return "\n".join(out) + "\n"
