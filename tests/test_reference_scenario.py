"""The paper's reference case end to end (slow: a minute each)."""
import json
from pathlib import Path

import pytest

from orchestrator import load_scenario, run
from orchestrator.fmi.builtin import BuiltinResolver
from orchestrator.log.reader import read_messages

ROOT = Path(__file__).resolve().parents[1]


def test_reference_runs_share_the_constants_frozen_on_config0():
    """reference.yaml (journal fracture, the Table-1 base) and reference_derailed.yaml (the impact study) must carry the same wall
    constants calibrated on config #0 (docs/validation.md, "Table 1 of the paper") and the same wall layout."""
    import yaml
    walls = [yaml.safe_load((ROOT / "scenarios" / n).read_text())["components"]["wall"]["parameters"]
             for n in ("reference.yaml", "reference_derailed.yaml")]
    for key in ("H_c", "restitution", "friction", "base_height", "distance", "height", "thickness"):
        assert float(walls[0][key]) == float(walls[1][key]), key


def _run(name, tmp_path, builtin_fmus, **kw):
    s, infos = load_scenario(ROOT / "scenarios" / name, builtin=BuiltinResolver(builtin_fmus["wall"].parent), **kw)
    r = run(s, infos, out_dir=tmp_path)
    assert r.ok, r.error
    return r, json.loads((tmp_path / "summary.json").read_text())


@pytest.mark.slow
def test_reference_derailed_start_hits_the_wall(tmp_path, builtin_fmus):
    r, summary = _run("reference_derailed.yaml", tmp_path, builtin_fmus, stop_time=0.5)
    assert summary["derailed"] is True
    assert summary["first_impact_time_s"] is not None and 0.0 < summary["first_impact_time_s"] < 0.5
    assert summary["first_impact_xw_m"] == pytest.approx(10.0, abs=0.5)     # the wall frame anchors at x_w0
    assert summary["peak_impact_force_N"] > 0 and summary["peak_M_tot_Nm"] > 0 and summary["peak_M_star_Nm_per_m"] > 0


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory, builtin_fmus):
    return _run("reference.yaml", tmp_path_factory.mktemp("reference"), builtin_fmus)


@pytest.mark.slow
def test_reference_journal_fracture_derails_but_never_reaches_the_wall(reference_run):
    """The paper's sequence as this vehicle now runs it (docs/validation.md, Vehicle, "Journal fracture"): the
    event fires at 0.2 s and wheelset 2 derails (the summary's `derailed`), but with the free axle end held in
    the frame opening and the bogie held by the carbody the front bogie never swings out to the wall: no
    point strikes it in 6 s (peaks 0)."""
    r, summary = reference_run
    events = [m for _, _, m in read_messages(r.log_path, {"/events"})]
    assert events[0]["variable"] == "failed.journal.ws2.left" and events[0]["t"] == pytest.approx(0.2)
    assert summary["status"] == "completed" and summary["sim_time_s"] == pytest.approx(6.0)
    assert summary["derailed"] is True
    assert summary["first_impact_time_s"] is None and summary["peak_impact_force_N"] == 0.0


@pytest.mark.slow
def test_reference_run_keeps_the_invariants_at_every_step(reference_run):
    """At every logged step of the reference run: diag.max_interpenetration_m <= 0.02 m,
    diag.contact_out_of_domain = 0, bogie yaw against the carbody within its rotation stop plus the stop's
    compliance (issue 13's invariants; docs/validation.md, Vehicle, "Invariants")."""
    import numpy as np
    from orchestrator.log.reader import read_signals
    from test_vehicle_invariants import OVERLAP_MAX_M, yaw_limit_rad
    from vehicle_component import load_vehicle_parameters

    r, summary = reference_run
    if summary["status"] != "completed":
        raise RuntimeError(f"the reference run did not complete: {summary['status']}")
    t, names, values = read_signals(r.log_path, "/vehicle/outputs")
    col = {n: values[:, i] for i, n in enumerate(names)}
    assert len(t) >= 6.0 / 2e-3                  # master.adaptive: steps of 0.4-2 ms, every one logged
    limit = yaw_limit_rad(load_vehicle_parameters(ROOT / "scenarios" / "vehicles" / "etr500.yaml").values)
    assert np.all(np.abs(col["bogie1.yaw_rel_carbody"]) <= limit)
    assert np.all(np.abs(col["bogie2.yaw_rel_carbody"]) <= limit)
    assert np.all(col["diag.contact_out_of_domain"] == 0.0)
    assert np.all(col["diag.max_interpenetration_m"] <= OVERLAP_MAX_M)
