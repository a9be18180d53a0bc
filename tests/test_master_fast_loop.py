"""The master's fast loop (orchestrator/master/fast_loop.py) against the general step path of the same
master (``macro_step`` + ``Jacobi.step``): the same logged signals bit for bit, the same events, the same
errors at the same step — on plain all-Real FMUs (benchmarks/fmus: FMU functions called directly) and on
the test oscillator (Integer outputs and an unconnected input: the general read and transfer inside the
loop). The general path is forced by making the fast loop ineligible."""
from pathlib import Path

import numpy as np
import pytest

from fmus_src.build import FmuRecipe, build_fmu
from orchestrator import load_scenario, run
from orchestrator.log.reader import read_messages, read_signals
from orchestrator.master import fast_loop
from tests.segfault_fmu import segfault_fmu  # noqa: F401  (fixture)
from tests.test_bad_input_run import _assert_crash_reported, cosim, env  # noqa: F401  (env: fixture)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def plain_pair() -> tuple[Path, Path]:
    out = ROOT / "tests" / "_work" / "fmus"
    here = ROOT / "benchmarks" / "fmus"
    osc, _ = build_fmu(FmuRecipe("TrivialOscillator", here / "trivial_oscillator_fmu.py"), out)
    spring, _ = build_fmu(FmuRecipe("FeedbackSpring", here / "feedback_spring_fmu.py"), out)
    return osc, spring


def _pair_scenario(tmp_path, plain_pair, kc: float, stop: float, extra: str = "") -> Path:
    osc, spring = plain_pair
    p = tmp_path / f"pair_{kc:g}.yaml"
    p.write_text(f"name: pair\ncomponents:\n  osc: {{fmu: {osc}, parameters: {{x0: 1.0}}}}\n"
                 f"  spring: {{fmu: {spring}, parameters: {{kc: {kc}}}}}\n"
                 "connections:\n  - {from: osc.x, to: spring.x}\n  - {from: spring.F, to: osc.F}\n"
                 f"master: {{algorithm: jacobi, step: 1.0e-3, stop_time: {stop}}}\n{extra}")
    return p


def _both(path: Path, tmp_path: Path, monkeypatch):
    """The run through the fast loop and through the general path; asserts the fast loop ran in the first."""
    calls = []
    real_run = fast_loop.run

    def counting(ex, n0, n1):
        calls.append((n0, n1))
        return real_run(ex, n0, n1)

    monkeypatch.setattr(fast_loop, "run", counting)
    s, infos = load_scenario(path)
    fast = run(s, infos, out_dir=tmp_path / "fast")
    assert calls, "the fast loop was not used"
    monkeypatch.setattr(fast_loop, "eligible", lambda ex: False)
    s, infos = load_scenario(path)
    general = run(s, infos, out_dir=tmp_path / "general")
    assert len(calls) == 1
    return fast, general


def _same_logs(a: Path, b: Path, topics: list[str]) -> None:
    for topic in topics:
        ta, na, va = read_signals(a, topic)
        tb, nb, vb = read_signals(b, topic)
        assert na == nb and np.array_equal(ta, tb) and len(ta) > 1
        assert va.tobytes() == vb.tobytes(), topic          # bit for bit
    other = {"/events", "/errors", "/run_status"}
    assert [m for _, _, m in read_messages(a, other)] == [m for _, _, m in read_messages(b, other)]


PAIR_TOPICS = ["/osc/outputs", "/osc/inputs", "/spring/outputs", "/spring/inputs"]


def test_plain_pair_logs_bit_identical(tmp_path, plain_pair, monkeypatch):
    fast, general = _both(_pair_scenario(tmp_path, plain_pair, 0.5, 0.5), tmp_path, monkeypatch)
    assert fast.ok and general.ok
    _same_logs(fast.log_path, general.log_path, PAIR_TOPICS)
    t, _, f = read_signals(fast.log_path, "/spring/outputs")
    _, _, x_in = read_signals(fast.log_path, "/spring/inputs")
    _, _, x_out = read_signals(fast.log_path, "/osc/outputs")
    assert len(t) == 501 and t[-1] == pytest.approx(0.5)
    assert np.array_equal(f[1:, 0], -0.5 * x_in[:-1, 0])       # F = -kc x of the x given a step before
    assert np.array_equal(x_in[:, 0], x_out[:, 0])              # Jacobi: given the position of the same step


def test_plain_pair_non_finite_stops_at_the_same_step(tmp_path, plain_pair, monkeypatch):
    # kc < 0 pushes the mass away: x grows ~1.5x a step until the spring's F = -kc x overflows to -inf
    fast, general = _both(_pair_scenario(tmp_path, plain_pair, -1.0e6, 3.0), tmp_path, monkeypatch)
    assert fast.status == general.status == "error"
    assert fast.error == general.error
    assert "FMU 'spring'" in fast.error and "output 'F'" in fast.error and "non-finite" in fast.error
    _same_logs(fast.log_path, general.log_path, PAIR_TOPICS)
    t, _, x = read_signals(fast.log_path, "/osc/outputs")
    assert np.isfinite(x).all() and t[-1] < 3.0
    with np.errstate(over="ignore"):        # the step after the last logged one read F = -kc x(last): inf
        assert np.isinf(1.0e6 * x[-1, 0]) and np.isfinite(1.0e6 * x[-2, 0])
    status = [m for _, _, m in read_messages(fast.log_path, {"/run_status"})]
    assert status[-1]["steps"] == len(t) - 1


def test_oscillators_general_reads_inside_the_loop(tmp_path, osc_scenario, monkeypatch):
    path = osc_scenario(algorithm="jacobi", step=0.01, stop=1.0, a_params="{x0: 1.0, nan_at: 0.3}", name="nanj",
                        extra="events:\n  - {time: 0.2, set: a.mode, value: 2}\n")
    fast, general = _both(path, tmp_path, monkeypatch)
    sets = [m for _, _, m in read_messages(fast.log_path, {"/events"}) if m["kind"] == "set"]
    assert len(sets) == 1 and sets[0]["t"] == pytest.approx(0.2)
    assert fast.status == general.status == "error" and fast.error == general.error
    assert "FMU 'a'" in fast.error and "output 'x'" in fast.error and "t = 0.3 s" in fast.error
    _same_logs(fast.log_path, general.log_path, ["/a/outputs", "/b/outputs", "/a/inputs", "/b/inputs"])


def test_fmu_error_mid_run_is_the_same_error(tmp_path, osc_scenario, monkeypatch):
    path = osc_scenario(algorithm="jacobi", step=0.01, stop=1.0, b_params="{fail_at: 0.5}", name="failj")
    fast, general = _both(path, tmp_path, monkeypatch)
    assert fast.status == general.status == "error" and fast.error == general.error
    assert "FMU 'b'" in fast.error and "fmi2DoStep" in fast.error and "t = 0.5 s" in fast.error
    _same_logs(fast.log_path, general.log_path, ["/a/outputs", "/b/outputs"])


def test_gauss_seidel_does_not_take_the_fast_loop(tmp_path, osc_scenario, monkeypatch):
    calls = []
    monkeypatch.setattr(fast_loop, "run", lambda *a: calls.append(a))
    s, infos = load_scenario(osc_scenario(algorithm="gauss-seidel", stop=0.1, name="gs"))
    r = run(s, infos, out_dir=tmp_path / "gs")
    assert r.ok and not calls


def test_segfault_in_the_fast_loop_is_reported_as_in_a_step(segfault_fmu, tmp_path, env):  # noqa: F811
    """A supervised run (``cosim run``) steps through the crash guard's breadcrumb: a crash inside fmi2DoStep
    in the fast loop is named as one, with the time and the advice (as on the general path)."""
    p = tmp_path / "seg.yaml"
    p.write_text(f"name: seg\ncomponents:\n  crash:\n    fmu: {segfault_fmu}\n    isolation: none\n"
                 "    parameters: {crash_time: 0.05}\nmaster: {algorithm: jacobi, step: 0.001, stop_time: 0.2}\n"
                 "logging: {flush_interval: 0.01}\n")
    out = tmp_path / "o"
    r = cosim(env, "run", p, "--out", out, "-q")
    outputs = _assert_crash_reported(r, out)
    assert outputs and outputs[0]["t"] == 0.0


def test_supervised_run_writes_the_breadcrumb_in_the_loop(tmp_path, plain_pair, monkeypatch):
    """With the crash guard's breadcrumb active (the child of ``cosim run``), the fast loop calls the raw
    fmi2DoStep of the guarded FMUs (not the guard's wrapper) with their breadcrumb indexes, leaves no call
    marked as under way, and logs the same values bit for bit as an unsupervised run."""
    from orchestrator.master import crash_guard

    path = _pair_scenario(tmp_path, plain_pair, 0.5, 0.2)
    s, infos = load_scenario(path)
    plain = run(s, infos, out_dir=tmp_path / "plain")
    crumb = memoryview(bytearray(8 * 5)).cast("d")
    monkeypatch.setattr(crash_guard, "_crumb", crumb)
    steppers = []
    make = fast_loop._stepper
    monkeypatch.setattr(fast_loop, "_stepper", lambda sim: steppers.append(make(sim)) or steppers[-1])
    s, infos = load_scenario(path)
    guarded = run(s, infos, out_dir=tmp_path / "guarded")
    assert plain.ok and guarded.ok
    assert [st[1] is not None for st in steppers] == [True, True]       # raw calls, not adapter.do_step
    assert sorted(st[4] for st in steppers) == [0, 1]
    assert crumb[crash_guard._SLOT_COMPONENT] == -1 and crumb[crash_guard._SLOT_STEPS] == 200
    _same_logs(plain.log_path, guarded.log_path, PAIR_TOPICS)


def test_supervised_fast_loop_marks_every_step_in_the_breadcrumb(tmp_path, plain_pair, monkeypatch):
    """The crash guard's ``StepMarker`` (the last observer of a supervised run) is done by the fast loop
    itself: during every fmi2DoStep of step n the breadcrumb holds the steps done (n) and the component's
    index; the marker's own method runs only for the general path's last step; at the end the breadcrumb
    holds the last step's count and time, and no call under way."""
    from orchestrator.master import crash_guard

    crumb = memoryview(bytearray(8 * 5)).cast("d")
    monkeypatch.setattr(crash_guard, "_crumb", crumb)
    marked = []
    real_mark = crash_guard.StepMarker.step_complete
    monkeypatch.setattr(crash_guard.StepMarker, "step_complete",
                        lambda self, ex, t: marked.append(ex.steps) or real_mark(self, ex, t))
    seen = []
    make = fast_loop._stepper

    def spying(sim):
        adapter, do, comp, name, index = make(sim)

        def do_step(c, t, h, flag):
            seen.append((name, crumb[crash_guard._SLOT_STEPS], crumb[crash_guard._SLOT_COMPONENT], t))
            return do(c, t, h, flag)
        return adapter, do_step, comp, name, index
    monkeypatch.setattr(fast_loop, "_stepper", spying)
    s, infos = load_scenario(_pair_scenario(tmp_path, plain_pair, 0.5, 0.05))
    from orchestrator.master import run as master_run
    r = master_run.run_scenario(s, infos, tmp_path / "o", log=True)
    assert r.ok
    osc = [(steps, t) for name, steps, comp, t in seen if name == "osc"]
    assert [steps for steps, _ in osc] == list(range(49))          # the loop takes steps 0..48, macro_step 49
    assert all(comp >= 0 for *_, comp, _ in seen)                   # marked as under way during the call
    assert marked == [50] and crumb[crash_guard._SLOT_STEPS] == 50
    assert crumb[crash_guard._SLOT_TIME] == 0.05 and crumb[crash_guard._SLOT_COMPONENT] == -1


def test_the_fast_loop_leaves_out_observers_that_need_no_steps(tmp_path, plain_pair):
    """``Observer.steps_needed``: asked once after ``simulation_initialized``; the fast loop calls the
    ``step_complete`` of an observer answering True at every step and never that of one answering False.
    On the pair (no wall, no derailment flags) the summary observer and the sanity guard answer False."""
    from orchestrator.master.observers import Observer
    from orchestrator.study.guards import SanityGuard
    from orchestrator.study.summary import SummaryObserver

    class Counting(Observer):
        def __init__(self, needed):
            self.needed, self.asked, self.calls = needed, 0, 0

        def steps_needed(self, ex):
            self.asked += 1
            return self.needed

        def step_complete(self, ex, t):
            self.calls += 1

    yes, no = Counting(True), Counting(False)
    s, infos = load_scenario(_pair_scenario(tmp_path, plain_pair, 0.5, 0.05))
    res = run(s, infos, out_dir=tmp_path / "out", observers=[yes, no])
    assert res.status == "completed"
    assert yes.asked >= 1 and no.asked >= 1
    # the run's last step goes through the general path, which calls every observer (an observer that
    # answers False does nothing there): so 49 steps in the fast loop without it
    assert yes.calls == 50 and no.calls == 1
    summary, guard = SummaryObserver(), SanityGuard()
    s, infos = load_scenario(_pair_scenario(tmp_path, plain_pair, 0.5, 0.05))
    from orchestrator.master.run import run_scenario
    run_scenario(s, infos, out_dir=tmp_path / "out2", summary=summary, observers=[guard])
    assert summary.steps_needed(None) is False and guard.steps_needed(None) is False
