"""The ``samples:`` block of a sweep file: a seeded quasi-random design over the inputs (docs/scenario.md,
"Monte Carlo").

    samples:
      n: 256                       # samples (per layout: every explicit case is a layout)
      seed: 17
      design: sobol                # sobol (scrambled, scipy.stats.qmc) | lhs (Latin hypercube) | random
      confidence: 0.90             # level of the bootstrap and binomial intervals (design_loads.md)
      bootstrap: 2000              # bootstrap resamples
      inputs:
        vehicle.initial.lateral_speed: {uniform: [0.2, 1.5]}
        vehicle.initial.yaw: {normal: [0.0, 0.004], within: [-0.01, 0.01]}
        event[1].set: {choice: [vehicle.failed.journal.ws2.left, vehicle.failed.journal.ws1.left]}
        curve_radius:                # a label (no dot): one sampled value written to several keys
          uniform: [5450.0, 7000.0]
          sets:                      # key: value (the sampled value) | {scale: s, offset: o} (s value + o)
            vehicle.track.curve_radius_m: value
            wall.curve_radius: value
            wall.curve_center_y: value      # the centre (0, +R) of the default left curve from the origin

A design point u in [0, 1)^d becomes the inputs by the inverse CDF of each input: uniform a + u (b - a);
normal mu + sd Phi^-1(u), truncated to ``within`` by mapping u into [Phi(lo), Phi(hi)]; choice the
floor(u k)-th of its k values. An input with ``sets`` is named by a label (its column in samples.csv) and
writes its value v to every key listed, as v or as scale v + offset (a number input only); no key is written by
two inputs. The same file and seed give the same values on every machine with the same
scipy (the values are computed on the client only).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

DESIGNS = ("sobol", "lhs", "random")
KINDS = ("uniform", "normal", "choice")


@dataclass
class Input:
    key: str
    kind: str                    # uniform | normal | choice
    params: list                 # [a, b] | [mu, sd] | [values...]
    within: tuple[float, float] | None = None
    line: int | None = None
    sets: dict[str, tuple[float, float]] | None = None    # key -> (scale, offset); None: the input's own key

    def assignments(self, v) -> dict[str, Any]:
        """The case values this input's sampled value ``v`` writes (module docstring)."""
        if self.sets is None:
            return {self.key: v}
        return {k: (v if (s, o) == (1.0, 0.0) else float(s * v + o)) for k, (s, o) in self.sets.items()}

    def value(self, u: float):
        if self.kind == "uniform":
            a, b = self.params
            return float(a + u * (b - a))
        if self.kind == "normal":
            from scipy.stats import norm
            mu, sd = self.params
            lo, hi = (norm.cdf((w - mu) / sd) for w in self.within) if self.within else (0.0, 1.0)
            return float(mu + sd * norm.ppf(lo + u * (hi - lo)))
        return self.params[min(int(u * len(self.params)), len(self.params) - 1)]


@dataclass
class SampleDesign:
    n: int
    seed: int
    design: str = "sobol"
    inputs: list[Input] = field(default_factory=list)
    confidence: float = 0.90
    bootstrap: int = 2000
    line: int | None = None

    def unit_points(self) -> np.ndarray:
        """(n, d) points in [0, 1): the first n of a scrambled Sobol sequence of 2^ceil(log2 n) points, a
        Latin hypercube, or plain pseudo-random numbers, all seeded."""
        from scipy.stats import qmc
        d = len(self.inputs)
        if self.design == "sobol":
            return qmc.Sobol(d, scramble=True, seed=self.seed).random_base2(max(0, math.ceil(math.log2(self.n))))[: self.n]
        if self.design == "lhs":
            return qmc.LatinHypercube(d, seed=self.seed).random(self.n)
        return np.random.default_rng(self.seed).random((self.n, d))

    def values(self) -> list[dict[str, Any]]:
        """One {input key or label: sampled value} per sample, in sample order."""
        return [{inp.key: inp.value(float(u)) for inp, u in zip(self.inputs, row)} for row in self.unit_points()]

    def assignments(self, sampled: dict[str, Any]) -> dict[str, Any]:
        """The case values {component.variable: value} of one sample's ``values()``."""
        out: dict[str, Any] = {}
        for inp in self.inputs:
            out.update(inp.assignments(sampled[inp.key]))
        return out

    def written_keys(self) -> dict[str, int | None]:
        """Every key the inputs write, with the line of the input that writes it."""
        return {k: inp.line for inp in self.inputs for k in (inp.sets or {inp.key: None})}


def _number_pair(v) -> bool:
    return (isinstance(v, list) and len(v) == 2
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v))


def _input(key: str, spec, line, add) -> Input | None:
    """One input's distribution, or None (a problem reported through ``add(line, message)``)."""
    if not hasattr(spec, "items") or not any(k in spec for k in KINDS):
        add(line, f"samples: input '{key}' needs one of {', '.join(KINDS)}, e.g. {{uniform: [0.2, 1.5]}}")
        return None
    unknown = [k for k in spec if k not in (*KINDS, "within", "sets")]
    kinds = [k for k in KINDS if k in spec]
    if unknown or len(kinds) != 1:
        add(line, f"samples: input '{key}': give exactly one of {', '.join(KINDS)} (and 'within' for normal, "
                  f"'sets' to write several keys); got {', '.join(map(str, spec))}")
        return None
    kind, params = kinds[0], list(spec[kinds[0]] or [])
    if kind == "choice":
        if not params or len({repr(p) for p in params}) != len(params):
            add(line, f"samples: input '{key}': choice needs a list of distinct values")
            return None
        return Input(key, kind, params, None, line)
    if not _number_pair(params) or (kind == "uniform" and not params[0] < params[1]) or \
            (kind == "normal" and not params[1] > 0):
        add(line, f"samples: input '{key}': {kind} needs [" + ("low, high] with low < high" if kind == "uniform"
                                                              else "mean, standard deviation > 0]"))
        return None
    within = spec.get("within")
    if within is not None and (kind != "normal" or not _number_pair(list(within)) or not within[0] < within[1]
                               or not within[0] <= params[0] <= within[1]):
        add(line, f"samples: input '{key}': 'within' is [low, high] around the mean of a normal input")
        return None
    return Input(key, kind, params, tuple(within) if within is not None else None, line)


_LABEL = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _affine(key: str, target: str, v, numeric: bool, line, add) -> tuple[float, float] | None:
    """One ``sets`` entry: ``value`` -> (1, 0); ``{scale: s, offset: o}`` -> (s, o) for a number input."""
    if v == "value":
        return (1.0, 0.0)
    ok = hasattr(v, "items") and v and all(k in ("scale", "offset") for k in v) and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v.values())
    if not ok or float(v.get("scale", 1.0)) == 0.0:
        add(line, f"samples: input '{key}': sets '{target}' must be 'value' or {{scale: s, offset: o}} with finite "
                  f"numbers, s != 0; got {v!r}")
        return None
    if not numeric:
        add(line, f"samples: input '{key}': a choice input writes its values as they are ('{target}: value'); "
                  "scale and offset need a uniform or normal input")
        return None
    return (float(v.get("scale", 1.0)), float(v.get("offset", 0.0)))


def _sets(key: str, node, numeric: bool, line, add, valid_key) -> dict[str, tuple[float, float]] | None:
    """The ``sets`` mapping of a labelled input: key -> (scale, offset)."""
    if not _LABEL.match(str(key)):
        add(line, f"samples: input '{key}' has 'sets', so it is named by a label without a dot (e.g. curve_radius): "
                  "it writes only the keys under 'sets'")
        return None
    if not hasattr(node, "items") or not node:
        add(line, f"samples: input '{key}': 'sets' must map component.variable keys to 'value' or "
                  "{scale: s, offset: o}")
        return None
    out = {}
    for target, v in node.items():
        tline = node.line_of(target) if hasattr(node, "line_of") else line
        if not valid_key(target):
            add(tline, f"samples: input '{key}': sets key '{target}' must be component.variable or a master setting")
        elif (a := _affine(key, target, v, numeric, tline, add)) is not None:
            out[str(target)] = a
    return out if len(out) == len(node) else None


def _check_written(inputs: list[Input], add) -> None:
    """No key is written by two inputs (a plain input writes its own key)."""
    seen: dict[str, Input] = {}
    for inp in inputs:
        for k in (inp.sets or {inp.key: None}):
            if k in seen:
                add(inp.line, f"samples: '{k}' is written by input '{seen[k].key}' (line {seen[k].line}) and by "
                              f"input '{inp.key}'; give each key one input")
            seen.setdefault(k, inp)


def parse_samples(node, line: int | None, add, valid_key) -> SampleDesign | None:
    """The ``samples`` mapping (module docstring); problems go to ``add(line, message)``."""
    if not hasattr(node, "items"):
        add(line, "'samples' must be a mapping with n, seed and inputs")
        return None
    known = ("n", "seed", "design", "inputs", "confidence", "bootstrap")
    for k in node:
        if k not in known:
            add(node.line_of(k), f"samples: unknown key '{k}' (use {', '.join(known)})")
    n, seed = node.get("n"), node.get("seed")
    if not isinstance(n, int) or isinstance(n, bool) or n < 2:
        add(node.line_of("n") if "n" in node else line, "samples: 'n' must be an integer >= 2")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        add(node.line_of("seed") if "seed" in node else line, "samples: 'seed' must be an integer >= 0")
    design = node.get("design", "sobol")
    if design not in DESIGNS:
        add(node.line_of("design"), f"samples: design '{design}': use {', '.join(DESIGNS)}")
    conf = node.get("confidence", 0.90)
    if not isinstance(conf, float) or not 0.5 <= conf < 1:
        add(node.line_of("confidence"), "samples: 'confidence' must be a number in [0.5, 1), e.g. 0.90")
    boot = node.get("bootstrap", 2000)
    if not isinstance(boot, int) or isinstance(boot, bool) or boot < 100:
        add(node.line_of("bootstrap"), "samples: 'bootstrap' must be an integer >= 100")
    ins = node.get("inputs")
    inputs = []
    if not hasattr(ins, "items") or not ins:
        add(node.line_of("inputs") if "inputs" in node else line, "samples: 'inputs' must map keys to distributions")
    else:
        for k, spec in ins.items():
            labelled = hasattr(spec, "items") and "sets" in spec
            if not labelled and not valid_key(k):
                add(ins.line_of(k), f"samples: input key '{k}' must be component.variable, a master setting or "
                                    "event[i].time / event[i].set (or a label with 'sets')")
            elif (inp := _input(k, spec, ins.line_of(k), add)) is not None:
                if labelled:
                    inp.sets = _sets(k, spec["sets"], inp.kind != "choice", ins.line_of(k), add, valid_key)
                    if inp.sets is None:
                        continue
                inputs.append(inp)
        _check_written(inputs, add)
    if not inputs or not isinstance(n, int) or not isinstance(seed, int):
        return None
    return SampleDesign(n, seed, design, inputs, conf, boot, line)
