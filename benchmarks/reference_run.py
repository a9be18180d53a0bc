"""The whole reference run (scenarios/reference.yaml, every signal logged): wall time, CPU time, real-time
factor, a per-phase breakdown of the stepping, and the ratio to a floor harness of the same step.

    python benchmarks/reference_run.py [--repeats 3] [--stop-time 6.0] [--variants fixed,adaptive]
                                       [--floor-steps 300] [--json FILE]

Variants, interleaved in each repeat: ``adaptive`` (the scenario as it is: ``master.adaptive`` on Wall.fmu's
``min_gap`` / ``max_closing_speed``, max_step 2 ms: docs/scenario.md) and ``fixed`` (the same without it,
every step 0.4 ms).
Phases (perf_counter wrappers around the master's calls, one run): each FMU's fmi2DoStep, fmi2Get/Set of
the batches (the FMUs' output/input work incl. pythonfmu's marshalling), fmi2Get/Set/FreeFMUstate, the MCAP
logger's step hook (on the master's thread), and the rest of the stepping (the master's own code and the
other observers). Initialization (FMU load, vehicle steady state) is reported apart.
Floor: the vehicle and wall libraries called directly in one Python loop, as the FMUs call them
(benchmarks/master_overhead.py ``direct_seconds_per_step``: no FMI, no master, no outputs, no log), per 0.4 ms
step before the impact — the floor of today's component code, not a fully compiled step.
Medians over the repeats, with the 1-minute load average before and after each run; ``real_time_factor_cpu``
(simulated time / process CPU time, writer thread included) is the figure a shared machine disturbs least.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from orchestrator import load_scenario, run  # noqa: E402
from orchestrator.fmi.builtin import BuiltinResolver  # noqa: E402
from orchestrator.scenario.model import AdaptiveSpec  # noqa: E402

SCENARIO = ROOT / "scenarios" / "reference.yaml"
ADAPTIVE = AdaptiveSpec(gap=("wall", "min_gap"), closing_speed=("wall", "max_closing_speed"), max_step_s=2.0e-3,
                        safety=0.5, min_closing_speed_m_s=1.0)


class PhaseTimer:
    """perf_counter sums per phase while the steps run (patched methods, restored on exit)."""

    def __enter__(self):
        from orchestrator.fmi import fmu_adapter
        from orchestrator.log import mcap_log
        from orchestrator.master import execution, rollback

        self.sums: dict[str, float] = {}
        self.stepping = self.init = self.cpu_stepping = 0.0
        self._patches = []
        self._wrap(fmu_adapter.FmuAdapter, "do_step", lambda a, *x: f"doStep {a.name}")
        self._wrap(fmu_adapter.Batch, "get", lambda b, *x: f"get outputs {b.adapter.name}")
        self._wrap(fmu_adapter.Batch, "set", lambda b, *x: f"set inputs {b.adapter.name}")
        for name in ("get_state", "set_state", "free_state"):
            self._wrap(fmu_adapter.FmuAdapter, name, lambda a, *x: "FMU state save/restore/free")
        self._wrap(mcap_log.McapLogger, "step_complete", lambda *x: "logging (master thread)")
        timer = self
        orig_run = execution.Execution.run_steps
        orig_init = execution.Execution.initialize

        def run_steps(ex):
            timer.sums.clear()
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                return orig_run(ex)
            finally:
                timer.stepping = time.perf_counter() - t0
                timer.cpu_stepping = time.process_time() - c0

        def initialize(ex):
            t0 = time.perf_counter()
            try:
                return orig_init(ex)
            finally:
                timer.init = time.perf_counter() - t0

        self._set(execution.Execution, "run_steps", run_steps)
        self._set(execution.Execution, "initialize", initialize)
        del rollback
        return self

    def _set(self, cls, name, fn):
        self._patches.append((cls, name, cls.__dict__[name]))
        setattr(cls, name, fn)

    def _wrap(self, cls, name, key):
        orig = cls.__dict__[name]
        sums = self.sums

        def timed(obj, *args):
            t0 = time.perf_counter()
            try:
                return orig(obj, *args)
            finally:
                k = key(obj)
                sums[k] = sums.get(k, 0.0) + time.perf_counter() - t0

        self._set(cls, name, timed)

    def __exit__(self, *exc):
        for cls, name, orig in reversed(self._patches):
            setattr(cls, name, orig)


def one_run(variant: str, stop_s: float, out: Path) -> dict:
    s, infos = load_scenario(SCENARIO, builtin=BuiltinResolver(ROOT / "build" / "fmus"))
    s.master.stop_time_s = stop_s
    if variant == "fixed":
        s.master.adaptive = None
    elif s.master.adaptive is None:
        s.master.adaptive = ADAPTIVE
    load0 = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    with PhaseTimer() as timer:
        r = run(s, infos, out_dir=out)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if not r.ok:
        raise RuntimeError(r.error)
    sim = stop_s - s.master.start_time_s
    phases = dict(timer.sums)
    phases["master's own code and other observers"] = timer.stepping - sum(timer.sums.values())
    return {"variant": variant, "wall_s": wall, "cpu_s": cpu, "init_s": timer.init, "stepping_s": timer.stepping,
            "stepping_cpu_s": timer.cpu_stepping, "real_time_factor": sim / wall, "real_time_factor_cpu": sim / cpu,
            "real_time_factor_stepping": sim / timer.stepping, "steps": r.steps,
            "stepping_per_0p4ms_s": timer.stepping / (sim / 4.0e-4),
            "phase_share": {k: v / timer.stepping for k, v in sorted(phases.items(), key=lambda kv: -kv[1])},
            "load_1min": [load0, os.getloadavg()[0]]}


def floor_per_step(steps: int) -> float:
    from master_overhead import direct_seconds_per_step

    return direct_seconds_per_step(SCENARIO, [], steps, False)


def summarize(runs: list[dict], floor_s: list[float]) -> dict:
    out = {}
    for variant in dict.fromkeys(r["variant"] for r in runs):
        rs = [r for r in runs if r["variant"] == variant]
        med = {k: statistics.median(r[k] for r in rs) for k in ("wall_s", "cpu_s", "init_s", "stepping_s",
                                                               "stepping_cpu_s", "real_time_factor",
                                                               "real_time_factor_cpu",
                                                               "real_time_factor_stepping", "stepping_per_0p4ms_s")}
        phases = {k: statistics.median(r["phase_share"].get(k, 0.0) for r in rs) for k in rs[0]["phase_share"]}
        med["phase_share"] = phases
        med["steps"] = rs[0]["steps"]
        med["load_1min"] = [r["load_1min"] for r in rs]
        if floor_s:
            med["ratio_to_floor"] = med["stepping_per_0p4ms_s"] / statistics.median(floor_s)
        out[variant] = med
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--stop-time", type=float, default=6.0)
    ap.add_argument("--variants", default="fixed,adaptive")
    ap.add_argument("--floor-steps", type=int, default=300)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    runs, floor_s = [], []
    result = {}
    for k in range(a.repeats):
        if a.floor_steps:
            floor_s.append(floor_per_step(a.floor_steps))
        for variant in a.variants.split(","):
            runs.append(one_run(variant, a.stop_time, ROOT / "build" / "bench" / f"reference_{variant}"))
            result = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "stop_time_s": a.stop_time,
                      "repeats_done": k + 1, "floor_per_0p4ms_s": floor_s, "runs": runs,
                      "median": summarize(runs, floor_s)}
            if a.json:
                a.json.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result["median"], indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
