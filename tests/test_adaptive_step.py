"""The adaptive communication step (orchestrator/master/adaptive.py) on a closed-form impact: a point mass
m thrown at speed v0 at a linear spring wall k (tests/fmus/adaptive/). Contact starts at t_c = gap0 / v0,
lasts π·sqrt(m/k) and the mass rebounds at -v0 (no damping). The adaptive run is checked against the
fixed-step run (same grid, the contact on the same grid step) and both against the closed form."""
from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from fmus_src.build import FmuRecipe, build_fmu
from orchestrator import load_scenario, run
from orchestrator.log.reader import read_log

HERE = Path(__file__).resolve().parent
SRC = HERE / "fmus" / "adaptive"
M_KG, K_N_M, V0_M_S, X_WALL_M = 1.0, 1.0e4, 1.0, 0.1
H_S = 1.0e-4                   # the contact step: ω·h = 0.01
T_CONTACT_S = math.pi * math.sqrt(M_KG / K_N_M)      # half a period of the mass on the spring
T_ONSET_S = X_WALL_M / V0_M_S


@pytest.fixture(scope="module")
def fmus() -> dict[str, Path]:
    out = HERE / "_work" / "fmus_adaptive"
    ball, _ = build_fmu(FmuRecipe("Ball", SRC / "ball_fmu.py"), out)
    fixed, _ = build_fmu(FmuRecipe("BallFixedStep", SRC / "ball_fmu.py", options={
        "canGetAndSetFMUstate": True, "canHandleVariableCommunicationStepSize": False}), out)
    wall, _ = build_fmu(FmuRecipe("SpringWall", SRC / "spring_wall_fmu.py"), out)
    return {"ball": ball, "fixed": fixed, "wall": wall}


def _run(tmp_path, fmus, name, adaptive: str = "", ball="ball", ball_params="", stop=0.16):
    text = textwrap.dedent(f"""\
        name: {name}
        components:
          ball: {{fmu: {fmus[ball]}, parameters: {{mass: {M_KG}, v0: {V0_M_S}{ball_params}}}}}
          wall: {{fmu: {fmus['wall']}, parameters: {{k: {K_N_M}, x_wall: {X_WALL_M}}}}}
        connections:
          - {{from: ball.x, to: wall.x}}
          - {{from: ball.v, to: wall.v}}
          - {{from: wall.F, to: ball.F}}
        master:
          algorithm: gauss-seidel
          order: [ball, wall]
          step: {H_S}
          stop_time: {stop}
        """)
    if adaptive:
        text += f"  adaptive: {adaptive}\n"
    p = tmp_path / f"{name}.yaml"
    p.write_text(text)
    s, infos = load_scenario(p)
    res = run(s, infos, out_dir=tmp_path / name)
    assert res.ok, res.error
    log = read_log(res.log_path)
    ball_out, wall_out = log.signals("/ball/outputs"), log.signals("/wall/outputs")
    steps = log.signals("/master/step") if "/master/step" in log.channels else None
    return res, ball_out, wall_out, steps


RULE = "{gap: wall.gap, closing_speed: wall.closing_speed, max_step: 0.01, safety: 0.5, min_closing_speed: 0.1}"


def _impact(ball_out, wall_out):
    """(first contact time, contact duration, speed after the contact) from the logged samples."""
    F = wall_out["F"]
    t = wall_out.times
    hit = np.flatnonzero(F != 0.0)
    v = ball_out["v"]
    return t[hit[0]], t[hit[-1]] - t[hit[0]] + H_S, v[-1]


def test_adaptive_matches_fixed_step_and_closed_form(tmp_path, fmus):
    _, b_fix, w_fix, _ = _run(tmp_path, fmus, "fixed")
    res, b_ad, w_ad, steps = _run(tmp_path, fmus, "adaptive", RULE)
    t_fix, d_fix, v_fix = _impact(b_fix, w_fix)
    t_ad, d_ad, v_ad = _impact(b_ad, w_ad)
    # the same contact, on the same grid step: the pre-contact flight is exact in both
    assert t_ad == pytest.approx(t_fix, abs=1e-12)
    assert d_ad == pytest.approx(d_fix, abs=1e-12)
    assert v_ad == pytest.approx(v_fix, rel=1e-9)
    # both against the closed form: onset within one step, duration and rebound within the first-order
    # coupling error (the force is held over a step: a few ω·h = 1 %)
    assert T_ONSET_S <= t_ad <= T_ONSET_S + H_S * (1 + 1e-9)
    assert d_ad == pytest.approx(T_CONTACT_S, rel=0.02)
    assert v_ad == pytest.approx(-V0_M_S, rel=0.02)
    # the step did grow, up to max_step, and came back to the contact step
    h = steps["step_s"]
    assert h.max() == pytest.approx(0.01) and h.min() == pytest.approx(H_S)
    assert len(h) < 0.3 * len(w_fix.times)
    assert res.summary["master_step"]["adaptive"] is True


def test_the_step_never_jumps_over_the_contact_onset(tmp_path, fmus):
    """Every step that ends after the closed-form onset and starts before it is the contact step; with a
    constant force accelerating the mass (the rule's speed is too low: safety 1) verification re-takes the
    enlarged steps that end in contact, and the contact still starts on the fixed-step run's grid step."""
    _, b_fix, w_fix, _ = _run(tmp_path, fmus, "fixed_acc", ball_params=", F_ext: 200.0", stop=0.1)
    res, b_ad, w_ad, steps = _run(tmp_path, fmus, "adaptive_acc",
                                  RULE.replace("safety: 0.5", "safety: 1.0"), ball_params=", F_ext: 200.0", stop=0.1)
    t_end, h = steps.times, steps["step_s"]
    t_start = t_end - h
    onset = _impact(b_fix, w_fix)[0]
    across = (t_start < onset - 1e-12) & (t_end > onset - H_S + 1e-12)
    assert np.all(h[across] == pytest.approx(H_S))
    assert res.summary["master_step"]["retaken_steps"] >= 1
    assert _impact(b_ad, w_ad)[0] == pytest.approx(onset, abs=1e-12)
    assert _impact(b_ad, w_ad)[2] == pytest.approx(_impact(b_fix, w_fix)[2], rel=1e-9)


def test_a_fixed_step_fmu_keeps_the_step_fixed(tmp_path, fmus):
    res, _, w_ad, steps = _run(tmp_path, fmus, "fixed_fmu", RULE, ball="fixed", stop=0.02)
    assert np.all(steps["step_s"] == H_S)
    assert len(steps.times) == len(w_ad.times) - 1 == round(0.02 / H_S)
    info = res.summary["master_step"]
    assert info["adaptive"] is False and "canHandleVariableCommunicationStepSize=false" in info["reason"]
    log = read_log(res.log_path)
    assert any(m.get("kind") == "adaptive_step" and m["adaptive"] is False for _, m in log.messages["/events"])


def test_reference_run_vehicle_is_bit_identical_with_the_adaptive_step(tmp_path, builtin_fmus):
    """scenarios/reference.yaml to 0.36 s (the journal fracture at 0.2 s inside), with its master.adaptive and
    without: the vehicle integrates on the same internal RK4 grid whatever the communication step, so each of
    its outputs is bit for bit the fixed-step value at every point both runs log (docs/model.md, "Time
    integration"); the adaptive run takes fewer, larger steps while no point can reach the wall."""
    from orchestrator.fmi.builtin import BuiltinResolver
    from orchestrator.log.reader import read_signals

    logs, steps = {}, {}
    for variant in ("fixed", "adaptive"):
        s, infos = load_scenario(HERE.parent / "scenarios" / "reference.yaml",
                                 builtin=BuiltinResolver(builtin_fmus["vehicle"].parent))
        s.master.stop_time_s = 0.36
        if variant == "fixed":
            s.master.adaptive = None
        r = run(s, infos, out_dir=tmp_path / variant)
        assert r.ok, r.error
        logs[variant], steps[variant] = r.log_path, r.steps
    assert steps["fixed"] == 900 and steps["adaptive"] < steps["fixed"] / 3, steps
    ta, names, va = read_signals(logs["fixed"], "/vehicle/outputs")
    tb, names_b, vb = read_signals(logs["adaptive"], "/vehicle/outputs")
    assert names == names_b
    ka, kb = np.round(ta / 4e-4).astype(int), np.round(tb / 4e-4).astype(int)
    common, ia, ib = np.intersect1d(ka, kb, return_indices=True)
    assert common.size == tb.size and 0.2 / 4e-4 in common              # every adaptive point, the event's too
    keep = [j for j, n in enumerate(names) if n != "time"]               # the FMU's clock: t + h, to rounding
    x, y = va[ia][:, keep], vb[ib][:, keep]
    same = (x == y) | (np.isnan(x) & np.isnan(y))
    bad = np.argwhere(~same)
    assert bad.size == 0, [(float(ta[ia][i]), names[keep[j]], x[i, j], y[i, j]) for i, j in bad[:5]]
    assert np.ptp(x[:, keep.index(names.index("bogie1.y"))]) > 0           # the state moves: not a trivial match
