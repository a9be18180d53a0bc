"""The master's own cost on trivial FMUs (benchmarks/master_overhead.py, "trivial pair"): a pythonfmu oscillator
and a feedback spring (benchmarks/fmus/), Jacobi, 1 ms steps, ``steps`` steps, three ways in one process with
interleaved repeats:

- ``logged``: ``run()`` of the scenario with every signal logged (default thread writer);
- ``logged_process``: the same with ``logging.writer: process`` (rendering and writing in a child process);
- ``logged_python`` (with ``--python-records``): ``logged`` with the batches' records built by the Python
  reference path (env ``DCW_COSIM_LOG_RECORDS=python``) instead of the compiled record builder;
- ``no_log``: the same with logging off (``cosim run --no-log``);
- ``plain``: a plain fmpy loop over the same two FMUs (FMU2Slave, preallocated ctypes arrays, one get and one
  set per FMU per step, fmi2DoStep through fmpy's wrappers as the master calls it).

Start-up (loading, instantiation, initialization) is excluded: the co-simulations are timed from the first step
to the closed log (Execution.run_steps + finish), the plain loop over its steps.

With ``--cli``, also the real command line (``cli_logged``, ``cli_no_log``: ``python -m orchestrator.cli run``
in a subprocess, supervised by the crash guard whose breadcrumb is written around every FMI call): its wall time
for ``2 * steps`` steps minus that for ``steps`` steps, divided by ``steps``, so that the start-up cancels.

    python benchmarks/trivial_pair.py [--steps 20000] [--repeats 5] [--cli] [--python-records]
    DCW_COSIM_TREE=<other checkout> python benchmarks/trivial_pair.py ...   (that tree's master, same FMUs)
"""
from __future__ import annotations

import argparse
import ctypes
import json
import math
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# the tree whose master is measured (default this one; another checkout for a before/after comparison)
sys.path.insert(0, os.environ.get("DCW_COSIM_TREE", str(ROOT)))

from orchestrator import load_scenario, run  # noqa: E402

SCENARIO = """\
name: trivial_pair
components:
  osc: {{fmu: {osc}, parameters: {{x0: 1.0}}}}
  spring: {{fmu: {spring}, parameters: {{kc: 0.5}}}}
connections:
  - {{from: osc.x, to: spring.x}}
  - {{from: spring.F, to: osc.F}}
master: {{algorithm: jacobi, step: 1.0e-3, stop_time: {stop}}}
"""


def build_pair(out: Path) -> tuple[Path, Path]:
    from fmus_src.build import FmuRecipe, build_fmu

    here = ROOT / "benchmarks" / "fmus"
    osc, _ = build_fmu(FmuRecipe("TrivialOscillator", here / "trivial_oscillator_fmu.py"), out)
    spring, _ = build_fmu(FmuRecipe("FeedbackSpring", here / "feedback_spring_fmu.py"), out)
    return osc, spring


class _Stepping:
    """Wall time from the first step to the end of ``Execution.finish`` (the log closed)."""

    def __enter__(self):
        from orchestrator.master import execution

        self._ex = execution.Execution
        self._steps, self._finish = self._ex.run_steps, self._ex.finish
        timer = self

        def run_steps(ex):
            timer.t0 = time.perf_counter()
            return timer._steps(ex)

        def finish(ex, status, error):
            try:
                return timer._finish(ex, status, error)
            finally:
                timer.seconds = time.perf_counter() - timer.t0

        self._ex.run_steps, self._ex.finish = run_steps, finish
        return self

    def __exit__(self, *exc):
        self._ex.run_steps, self._ex.finish = self._steps, self._finish


def cosim_per_step(scenario: Path, steps: int, log: bool, out: Path, writer: str = "thread",
                   python_records: bool = False) -> float:
    s, infos = load_scenario(scenario)
    s.logging.writer = writer
    before = os.environ.pop("DCW_COSIM_LOG_RECORDS", None)
    if python_records:
        os.environ["DCW_COSIM_LOG_RECORDS"] = "python"
    try:
        with _Stepping() as timer:
            r = run(s, infos, out_dir=out, log=log)
    finally:
        os.environ.pop("DCW_COSIM_LOG_RECORDS", None)
        if before is not None:
            os.environ["DCW_COSIM_LOG_RECORDS"] = before
    if not r.ok:
        raise RuntimeError(r.error)
    return timer.seconds / steps


def cli_per_step(scenario: Path, steps: int, log: bool, out: Path) -> float:
    """``cosim run`` (this tree's CLI in a subprocess): wall(2 * steps) - wall(steps), per step."""
    import subprocess

    env = {**os.environ, "PYTHONPATH": os.environ.get("DCW_COSIM_TREE", str(ROOT))}

    def wall(n: int) -> float:
        cmd = [sys.executable, "-m", "orchestrator.cli", "run", str(scenario), "--out", str(out), "--overwrite",
               "-q", "--stop-time", repr(n * 1.0e-3)] + ([] if log else ["--no-log"])
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        return time.perf_counter() - t0
    return (wall(2 * steps) - wall(steps)) / steps


def _slave(path: Path, name: str, tmp: Path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    d = extract(str(path), unzipdir=str(tmp / name))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return slave, vr


def plain_per_step(osc_path: Path, spring_path: Path, steps: int, params: dict) -> float:
    """The plain fmpy loop: Jacobi, the same data flow as the scenario (osc.x -> spring.x, spring.F -> osc.F)."""
    tmp = Path(tempfile.mkdtemp(prefix="trivial_pair_"))
    try:
        osc, vo = _slave(osc_path, "osc", tmp)
        spr, vs = _slave(spring_path, "spring", tmp)
        for s in (osc, spr):
            s.instantiate()
            s.setupExperiment(startTime=0.0)
        osc.setReal([vo["x0"]], [params["x0"]])
        spr.setReal([vs["kc"]], [params["kc"]])
        for s in (osc, spr):
            s.enterInitializationMode()
            s.exitInitializationMode()
        u = ctypes.c_uint
        osc_out_vr, osc_out = (u * 2)(vo["x"], vo["v"]), (ctypes.c_double * 2)()
        spr_out_vr, spr_out = (u * 1)(vs["F"]), (ctypes.c_double * 1)()
        spr_in_vr, osc_in_vr = (u * 1)(vs["x"]), (u * 1)(vo["F"])
        spr_in, osc_in = (ctypes.c_double * 1)(), (ctypes.c_double * 1)()
        co, cs = osc.component, spr.component
        do_o, do_s = osc.fmi2DoStep, spr.fmi2DoStep
        get_o, get_s, set_o, set_s = osc.fmi2GetReal, spr.fmi2GetReal, osc.fmi2SetReal, spr.fmi2SetReal
        h = 1.0e-3
        t0 = time.perf_counter()
        for n in range(steps):
            t = n * h
            do_o(co, t, h, 0)
            do_s(cs, t, h, 0)
            get_o(co, osc_out_vr, 2, osc_out)
            get_s(cs, spr_out_vr, 1, spr_out)
            spr_in[0] = osc_out[0]
            osc_in[0] = spr_out[0]
            set_s(cs, spr_in_vr, 1, spr_in)
            set_o(co, osc_in_vr, 1, osc_in)
        seconds = time.perf_counter() - t0
        for s in (osc, spr):
            s.terminate()
            s.freeInstance()
        return seconds / steps
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def measure(steps: int = 20000, repeats: int = 5, work: Path | None = None, process: bool = True,
            cli: bool = False, python_records: bool = False) -> dict:
    """Medians over interleaved repeats of the ways, µs per step, and the ratios to the plain loop: of the
    medians, and (``ratio_to_plain_paired``) the median over the repeats of each repeat's time over the plain
    loop's in the same repeat, which a slow spell of the machine over one repeat moves less."""
    work = work or ROOT / "build" / "bench" / "trivial_pair"
    osc, spring = build_pair(work / "fmus")
    scenario = work / "trivial_pair.yaml"
    scenario.write_text(SCENARIO.format(osc=osc, spring=spring, stop=steps * 1.0e-3))
    times: dict[str, list[float]] = {"plain": [], "no_log": [], "logged": []}
    times.update({"logged_process": []} if process else {})
    times.update({"logged_python": []} if python_records else {})
    times.update({"cli_no_log": [], "cli_logged": []} if cli else {})
    load = [os.getloadavg()[0]]
    for _ in range(repeats):
        times["plain"].append(plain_per_step(osc, spring, steps, {"x0": 1.0, "kc": 0.5}))
        times["no_log"].append(cosim_per_step(scenario, steps, False, work / "no_log"))
        times["logged"].append(cosim_per_step(scenario, steps, True, work / "logged"))
        if python_records:
            times["logged_python"].append(cosim_per_step(scenario, steps, True, work / "logged_py",
                                                         python_records=True))
        if process:
            times["logged_process"].append(cosim_per_step(scenario, steps, True, work / "logged_p", "process"))
        if cli:
            times["cli_no_log"].append(cli_per_step(scenario, steps, False, work / "cli"))
            times["cli_logged"].append(cli_per_step(scenario, steps, True, work / "cli"))
    load.append(os.getloadavg()[0])
    med = {k: statistics.median(v) * 1e6 for k, v in times.items()}
    paired = {k: statistics.median(a / b for a, b in zip(v, times["plain"])) for k, v in times.items() if k != "plain"}
    return {"steps": steps, "repeats": repeats, "load_average_1min": load,
            "us_per_step_median": med, "us_per_step_all": {k: [x * 1e6 for x in v] for k, v in times.items()},
            "ratio_to_plain_paired": paired,
            "ratio_logged_to_plain": med["logged"] / med["plain"],
            "ratio_logged_process_to_plain": med.get("logged_process", math.nan) / med["plain"],
            "ratio_no_log_to_plain": med["no_log"] / med["plain"],
            **({"ratio_logged_python_to_plain": med["logged_python"] / med["plain"]} if python_records else {}),
            **({"ratio_cli_logged_to_plain": med["cli_logged"] / med["plain"],
                "ratio_cli_no_log_to_plain": med["cli_no_log"] / med["plain"]} if cli else {})}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-process", action="store_true", help="skip the process-writer variant")
    ap.add_argument("--cli", action="store_true", help="also the real command line (crash guard included)")
    ap.add_argument("--python-records", action="store_true", help="also the Python reference record builder")
    a = ap.parse_args(argv)
    print(json.dumps(measure(a.steps, a.repeats, process=not a.no_process, cli=a.cli,
                             python_records=a.python_records), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
