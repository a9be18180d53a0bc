"""Sweep YAML -> ``SweepSpec``: a base scenario plus parameter grids and/or explicit cases (docs/scenario.md,
"Sweep files").

    spec = load_sweep_spec("scenarios/table1.yaml")
    for case in spec.cases: case.name, case.values     # {"wall.distance": 2.4, "master.step": 1e-3, ...}

A value key is ``component.variable`` (an FMU parameter or start value of the base scenario, wildcards as
in the scenario's ``parameters``) or one of the master settings ``master.step``, ``master.stop_time``,
``master.algorithm``, ``master.iterations``. Case values are applied in this order, later ones winning: the sweep's ``set``, the
grid point, the explicit case's ``set``. With both ``grid`` and ``cases``, every explicit case is combined
with every grid point (Cartesian product, explicit cases outermost); the grid's last key varies fastest.
Structural problems of the file (unknown key, empty grid, duplicate case names) raise ``ScenarioError``
naming the sweep file and line; whether a value suits its FMU is checked per case (sweep.py), so one bad
case is reported in the results table without stopping the others.
"""
from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import Problem, ScenarioError
from ..scenario import schema
from ..scenario.schema import is_number, show
from ..scenario.yaml_lines import YList, YMap, load_document, read_source
from .sampling import SampleDesign, parse_samples

# the master settings a sweep may vary -> MasterSpec attribute (schema.MASTER)
MASTER_KEYS = {f"master.{k}": schema.MASTER.by_name[k].attr for k in schema.SWEEP_MASTER}
DEFAULT_COLUMNS = ["peak_impact_force_N", "peak_M_tot_Nm", "peak_M_star_Nm_per_m", "first_impact_time_s",
                   "first_impact_xw_m", "derailed", "steps"]
_SAFE = re.compile(r"[^A-Za-z0-9._+-]+")


@dataclass
class SweepCase:
    """One run of a sweep: ``values`` maps ``comp.var`` / ``master.x`` to the value for this case."""
    name: str
    values: dict[str, Any]
    value_lines: dict[str, int]                   # sweep-file line of each value
    description: str = ""
    reference: dict[str, float] = field(default_factory=dict)   # summary field -> published value
    line: int | None = None
    sample: int | None = None                     # index in the Monte-Carlo design (samples:), else None
    layout: str = ""                              # the explicit case a sample runs on ("" without cases)
    sampled: dict[str, Any] = field(default_factory=dict)    # the design's values by input key or label

    @property
    def dir_name(self) -> str:
        return safe_name(self.name)


@dataclass
class SweepSpec:
    name: str
    path: Path | None
    text: str
    base_path: Path
    cases: list[SweepCase]
    varied: list[str]                              # keys that differ between cases (table columns)
    columns: list[str] = field(default_factory=lambda: list(DEFAULT_COLUMNS))
    reference_label: str = "reference"
    output_dir: str | None = None
    description: str = ""
    samples: SampleDesign | None = None            # the Monte-Carlo design (sweep/sampling.py)
    layouts: list[SweepCase] = field(default_factory=list)   # with samples: the explicit cases


def safe_name(name: str) -> str:
    """A file-system friendly folder name for a case."""
    s = _SAFE.sub("_", str(name)).strip("._")
    return s or "case"


def _fmt_value(v) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _short_keys(keys: list[str]) -> dict[str, str]:
    """``wall.distance`` -> ``distance`` where the last part is unique among the keys, else the full key."""
    last = [k.rsplit(".", 1)[-1] for k in keys]
    return {k: (s if last.count(s) == 1 else k) for k, s in zip(keys, last)}


def _valid_key(key) -> bool:
    if not isinstance(key, str) or "." not in key:
        return False
    comp, var = key.split(".", 1)
    return bool(comp) and bool(var)


def _is_scalar(v) -> bool:
    if isinstance(v, float):
        return math.isfinite(v)
    return isinstance(v, (int, str, bool))


class _Reader:
    """Problems of one sweep file, each at its line."""

    def __init__(self, file: str, path):
        self.file, self.path = file, path
        self.problems: list[Problem] = []

    def add(self, line, msg):
        self.problems.append(Problem(self.file, line, msg))

    def values(self, node, what: str) -> tuple[dict, dict]:
        """A ``set`` mapping: component.variable / master.x -> one scalar, with their lines."""
        vals, lines = {}, {}
        for k, v in node.items():
            line = node.line_of(k)
            if not _valid_key(k):
                self.add(line, f"{what}: key {show(k)} must be component.variable or one of {', '.join(MASTER_KEYS)}")
            elif k.startswith("master.") and k not in MASTER_KEYS:
                self.add(line, f"{what}: unknown master setting '{k}' (a sweep can vary {', '.join(MASTER_KEYS)})")
            elif not _is_scalar(v):
                self.add(line, f"{what}: '{k}' must be a single number, string or boolean, got {show(v)}")
            else:
                vals[k], lines[k] = v, line
        return vals, lines


def parse_sweep(path: str | Path | None = None, text: str | None = None) -> SweepSpec:
    """Read and structurally check a sweep file (no FMU needed) against the declared schema
    (orchestrator/scenario/schema.py: SWEEP, CASE)."""
    text, file = read_source(path, text, "sweep file")
    r = _Reader(file, path)
    doc = load_document(text, file, "sweep file", "a mapping with 'base' and 'grid' or 'cases'")
    top = schema.read_section(schema.SWEEP, doc, r.add, prefix="", line=doc.line or 1)
    name = top.get("name") or (safe_name(Path(path).stem) if path is not None else "sweep")
    base_path = _base_path(r, doc, top.get("base"))
    common, common_lines = r.values(top.get("set", YMap()), "set")
    grid_keys, grid_points = _grid(r, doc, top.get("grid"))
    explicit = _explicit_cases(r, doc, top.get("cases", YList()))
    design = None
    if "samples" in doc:
        design = parse_samples(top.get("samples"), doc.line_of("samples"), r.add, _valid_key)
        if "grid" in doc:
            r.add(doc.line_of("grid"), "'grid' and 'samples' exclude each other (layouts are explicit 'cases')")
    elif "grid" not in doc and "cases" not in doc:
        r.add(doc.line, "a sweep needs a 'grid' or a list of 'cases' (or both), or 'samples'")
    cases = (_sampled(r, explicit, design, common, common_lines) if design is not None
             else _combine(explicit, grid_keys, grid_points, common, common_lines))
    seen: dict[str, SweepCase] = {}
    for c in cases:
        if c.dir_name in seen:
            r.add(c.line, f"two cases share the name '{c.name}' (folder '{c.dir_name}'); give each a distinct name")
        seen[c.dir_name] = c
    if r.problems:
        raise ScenarioError(r.problems)
    keys = list(dict.fromkeys(k for c in cases for k in c.values))
    varied = [k for k in keys if len({repr(x.values.get(k)) for x in cases}) > 1]
    return SweepSpec(name=name, path=Path(path) if path is not None else None, text=text, base_path=base_path,
                     cases=cases, varied=varied, columns=top.get("columns", list(DEFAULT_COLUMNS)),
                     reference_label=top.get("reference_label", "reference"), output_dir=top.get("output"),
                     description=top.get("description", ""), samples=design,
                     layouts=explicit if design is not None else [])


def _base_path(r: _Reader, doc: YMap, base: str | None) -> Path:
    """The base scenario, relative to the sweep file (it must exist)."""
    if base is None:
        return Path()
    p = Path(base).expanduser()
    base_path = p if p.is_absolute() else ((Path(r.path).parent if r.path is not None else Path.cwd()) / p)
    if not base_path.is_file():
        r.add(doc.line_of("base"), f"base scenario not found: {base_path}")
    return base_path


def _grid(r: _Reader, doc: YMap, g: YMap | None) -> tuple[list[str], list[tuple[dict, dict]]]:
    """The grid's keys and its points (Cartesian product, the last key fastest), each with value lines."""
    if g is None:
        return [], [({}, {})]
    if not g:
        r.add(doc.line_of("grid"), "'grid' must be a mapping component.variable -> [values, ...]")
        return [], [({}, {})]
    axes = []
    for k, vs in g.items():
        line = g.line_of(k)
        if not _valid_key(k) or (k.startswith("master.") and k not in MASTER_KEYS):
            r.add(line, f"grid: key {show(k)} must be component.variable or one of {', '.join(MASTER_KEYS)}")
        elif not isinstance(vs, YList) or not vs:
            r.add(line, f"grid: '{k}' must be a non-empty list of values")
        elif not all(_is_scalar(v) for v in vs):
            r.add(line, f"grid: every value of '{k}' must be a single number, string or boolean")
        elif len({repr(v) for v in vs}) != len(vs):
            r.add(line, f"grid: '{k}' lists a value twice")
        else:
            axes.append((k, list(vs), line))
    if not axes:
        return [], [({}, {})]
    points = [({a[0]: v for a, v in zip(axes, combo)}, {a[0]: a[2] for a in axes})
              for combo in itertools.product(*[a[1] for a in axes])]
    return [a[0] for a in axes], points


def _explicit_cases(r: _Reader, doc: YMap, cs: YList) -> list[SweepCase]:
    """The ``cases`` list: name, description, set and published reference values of each."""
    explicit = []
    if "cases" in doc and not cs:
        r.add(doc.line_of("cases"), "'cases' must be a non-empty list of {name: ..., set: {...}}")
    for i, item in enumerate(cs):
        line = cs.line_of(i)
        if not isinstance(item, YMap):
            r.add(line, "a case must be a mapping {name: ..., set: {component.variable: value}}")
            continue
        got = schema.read_section(schema.CASE, item, r.add, prefix=f"case {i + 1}: ", where="a case", line=line)
        cname = got.get("name", f"case{i + 1}")
        vals, lines = r.values(got.get("set", YMap()), f"case '{cname}' set")
        ref = {}
        refs = got.get("reference", YMap())
        for k, v in refs.items():
            if not is_number(v):
                r.add(refs.line_of(k), f"case '{cname}': reference {show(k)} must be a finite number")
            else:
                ref[str(k)] = float(v)
        explicit.append(SweepCase(cname, vals, lines, got.get("description", ""), ref, line))
    return explicit


def _combine(explicit, grid_keys, grid_points, common, common_lines) -> list[SweepCase]:
    """Every explicit case with every grid point; later values win: set, grid point, case set."""
    cases: list[SweepCase] = []
    short = _short_keys(grid_keys)
    for ex in explicit or [SweepCase("", {}, {})]:
        for gvals, glines in grid_points:
            gname = "_".join(f"{short[k]}-{_fmt_value(v)}" for k, v in gvals.items())
            cname = "_".join(x for x in (ex.name, gname) if x) or "case"
            cases.append(SweepCase(cname, {**common, **gvals, **ex.values}, {**common_lines, **glines, **ex.value_lines},
                                   ex.description, dict(ex.reference), ex.line or next(iter(glines.values()), None)))
    return cases


def _sampled(r: _Reader, explicit, design: SampleDesign | None, common, common_lines) -> list[SweepCase]:
    """Every explicit case (a wall layout) with every sample; later values win: set, sample, layout."""
    if design is None:
        return []
    lines = design.written_keys()
    for ex in explicit:
        for k in sorted(set(lines) & set(ex.values)):
            r.add(ex.value_lines.get(k), f"case '{ex.name}' sets '{k}', which an input of the samples writes")
    width = max(4, len(str(design.n - 1)))
    cases = []
    for ex in explicit or [SweepCase("", {}, {})]:
        for i, vals in enumerate(design.values()):
            name = "_".join(x for x in (ex.name, f"s{i:0{width}d}") if x)
            cases.append(SweepCase(name, {**common, **design.assignments(vals), **ex.values},
                                   {**common_lines, **lines, **ex.value_lines}, ex.description, dict(ex.reference),
                                   ex.line or design.line, i, ex.name, dict(vals)))
    return cases


load_sweep_spec = parse_sweep
