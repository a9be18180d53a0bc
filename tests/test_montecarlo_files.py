"""The shipped Monte-Carlo sweep files (scenarios/design_loads*.yaml) parse, every sampled input stays inside
its stated range, and their first samples are valid cases for the real Vehicle.fmu and Wall.fmu (every key
names a settable parameter, event keys name the base scenario's journal-fracture event)."""
from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.sweep.runner import _base_fmus, _plan_cases
from orchestrator.sweep.spec import parse_sweep

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("name, n", [("design_loads", 256), ("design_loads_fracture", 64)])
def test_shipped_design_is_valid_for_the_real_fmus(name, n, tmp_path, builtin_fmus):
    from orchestrator.fmi.builtin import BuiltinResolver

    spec = parse_sweep(ROOT / "scenarios" / f"{name}.yaml")
    assert spec.samples.n == n and len(spec.cases) == n and [c.layout for c in spec.cases[:1]] == ["0"]
    for inp in spec.samples.inputs:
        vals = [c.sampled[inp.key] for c in spec.cases]
        for c in spec.cases:                       # every key the input writes holds its (scaled) value
            assert inp.assignments(c.sampled[inp.key]).items() <= c.values.items(), inp.key
        if inp.kind == "uniform":
            assert inp.params[0] <= min(vals) and max(vals) <= inp.params[1], inp.key
        else:
            assert set(vals) == set(inp.params), inp.key        # every choice drawn
    if name == "design_loads_fracture":            # the wall's curve follows the sampled track radius
        for c in spec.cases:
            R = c.values["vehicle.track.curve_radius_m"]
            assert 5450.0 <= R <= 7000.0 and c.values["wall.curve_radius"] == c.values["wall.curve_center_y"] == R
        assert {"vehicle.contact.ground_friction", "vehicle.track.cant_m"} <= set(spec.varied)
    spec.cases = spec.cases[:3]
    text = spec.base_path.read_text()
    fmus = _base_fmus(spec, text, BuiltinResolver(builtin_fmus["vehicle"].parent))
    rows, jobs = _plan_cases(spec, tmp_path, text, fmus, remote=False, isolate=True, force=True)
    assert not rows, {k: r.error for k, r in rows.items()}
    assert len(jobs) == 3
