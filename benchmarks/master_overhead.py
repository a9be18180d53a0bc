"""Master and logging overhead: a trivial pythonfmu pair (oscillator + feedback spring, Jacobi, 1 ms) under
``cosim run`` logged / unlogged against a plain fmpy loop (benchmarks/trivial_pair.py); the co-simulation of
Vehicle.fmu + Wall.fmu against calling the same component libraries directly in one loop, logging off /
inline / in a writer process; MCAP write throughput (JSON vs protobuf); the reference scenario's real-time
factor.

    python benchmarks/master_overhead.py [--scenario scenarios/smoke.yaml] [--steps 150] [--pm-steps 600] [--repeats 3]
                                         [--trivial-steps 20000]
                                         [--set comp.var=value ...] [--reference-seconds 0.5] [--json FILE]
                                         [--python-records]

Co-simulation runs with logging off and with each MCAP writer (inline, thread — the default —, process;
with ``--python-records`` also ``thread_python``: the thread writer with the Python reference record builder
instead of the compiled one).
Direct loop (Gauss-Seidel, the same order and step): vehicle.set_cp_forces_N -> vehicle.step ->
wall.set_points -> wall.step, with (a) only the coupling signals, (b) also every output the FMUs compute
each step (vehicle.outputs(), wall moments and nodal fields). All figures are medians over repeats; the
ratios are taken within one run. Machine: 2 shared cores — read the absolute numbers with that in mind.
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

import numpy as np  # noqa: E402

from orchestrator import load_scenario, run  # noqa: E402
from orchestrator.fmi.builtin import BuiltinResolver  # noqa: E402


def _timed(fn, clock, add):
    """``fn``, passing the time ``clock`` says each call took to ``add``."""
    def call(*args):
        t0 = clock()
        try:
            return fn(*args)
        finally:
            add(clock() - t0)
    return call


class _StepTimer:
    """Accumulates, within one run, the time inside FMI calls (fmi2DoStep, fmi2Get/Set*, state: the FMUs' own
    work incl. pythonfmu's marshalling) and inside the MCAP logger's step hook (formatting, compression,
    writing) — ratios that do not depend on the machine's load. The rest is the master's own code."""

    def __enter__(self):
        from orchestrator.fmi import fmu_adapter
        from orchestrator.log import mcap_log

        self.total = 0.0
        self.logging = 0.0
        self._orig = fmu_adapter.FmuAdapter.do_step
        self._orig_call = fmu_adapter.FmuAdapter._call
        self._orig_log = mcap_log.McapLogger.step_complete
        timer = self

        def timed(adapter, t, h):
            t0 = time.perf_counter()
            try:
                return timer._orig(adapter, t, h)
            finally:
                timer.total += time.perf_counter() - t0

        def timed_call(adapter, fname, fn, *args):
            t0 = time.perf_counter()
            try:
                return timer._orig_call(adapter, fname, fn, *args)
            finally:
                timer.total += time.perf_counter() - t0

        fmu_adapter.FmuAdapter._call = timed_call
        self._orig_get, self._orig_set = fmu_adapter.Batch.get, fmu_adapter.Batch.set

        def timed_batch(orig):
            def call(batch):
                t0 = time.perf_counter()
                try:
                    return orig(batch)
                finally:
                    timer.total += time.perf_counter() - t0
            return call

        fmu_adapter.Batch.get, fmu_adapter.Batch.set = timed_batch(self._orig_get), timed_batch(self._orig_set)
        from orchestrator.master import execution

        self._orig_steps = execution.Execution.run_steps
        self.stepping = 0.0

        def timed_steps(ex):
            timer.total = timer.logging = timer.compress = 0.0    # count the stepping only, not the initialisation
            timer.cpu0 = time.process_time()
            t0 = time.perf_counter()
            try:
                return timer._orig_steps(ex)
            finally:
                timer.stepping = time.perf_counter() - t0

        execution.Execution.run_steps = timed_steps
        self._orig_ex_finish = execution.Execution.finish

        def ex_finish(ex, status, error):        # the observers' simulation_finished: the log is closed after it
            try:
                return timer._orig_ex_finish(ex, status, error)
            finally:
                timer.cpu_end = time.process_time()

        execution.Execution.finish = ex_finish
        def timed_log(logger, ex, t, hook=None):
            t0 = time.perf_counter()
            try:
                return (hook or timer._orig_log)(logger, ex, t)
            finally:
                timer.logging += time.perf_counter() - t0

        fmu_adapter.FmuAdapter.do_step = timed
        self._orig_rows = mcap_log.McapLogger._step_rows
        mcap_log.McapLogger.step_complete = timed_log
        mcap_log.McapLogger._step_rows = lambda logger, ex, t: timed_log(logger, ex, t, timer._orig_rows)
        self._time_fast_loop()

        # the ThreadSink's thread: its CPU time, and of that the zstd chunk compression, the compiled record
        # builder, the chunks' CRC and the file writes (all release the GIL; the rest of the thread's work is
        # Python holding the GIL, i.e. taken from the master's thread)
        from orchestrator.log import mcap_file

        self.writer_thread_cpu = self.compress = 0.0
        self.cpu0 = self.cpu_end = None
        self._orig_finished = mcap_log.McapLogger.simulation_finished
        self._orig_compressor = mcap_file._compressor

        def finished(logger, ex, t, status, error):
            try:
                return timer._orig_finished(logger, ex, t, status, error)
            finally:
                timer.writer_thread_cpu = logger.writer_thread_cpu_s

        def timed_compressor(compression):
            compress = timer._orig_compressor(compression)
            if compress is None:
                return None

            def timed_compress(data):
                t0 = time.thread_time()
                try:
                    return compress(data)
                finally:
                    timer.compress += time.thread_time() - t0
            return timed_compress

        mcap_log.McapLogger.simulation_finished = finished
        mcap_file._compressor = timed_compressor
        self._time_record_builder()
        return self

    def _add_total(self, seconds: float) -> None:
        self.total += seconds

    def _add_gil_free(self, seconds: float) -> None:
        self.compress += seconds

    def _time_record_builder(self):
        """The compiled record builder's calls, zlib.crc32 of a chunk and the file's writes release the GIL:
        counted with the compression (thread CPU)."""
        import zlib

        from orchestrator.log import logrec_lib, mcap_file, mcap_log

        timer, self._orig_load = self, logrec_lib.load

        def gil_free(fn):
            return _timed(fn, time.thread_time, timer._add_gil_free)

        class TimedLib:
            def __init__(self, lib):
                self._lib = lib

            def __getattr__(self, name):
                fn = getattr(self._lib, name)
                return gil_free(fn) if name in ("dcw_log_records", "dcw_rows_build", "dcw_log_message_indexes") \
                    else fn

        class Zlib:
            crc32 = staticmethod(gil_free(zlib.crc32))

        class TimedFile:
            def __init__(self, f):
                self._f, self.write = f, gil_free(f.write)

            def __getattr__(self, name):
                return getattr(self._f, name)

        logrec_lib.load = lambda: TimedLib(timer._orig_load())
        self._orig_zlib = mcap_file.zlib
        mcap_file.zlib = Zlib
        mcap_log.open = lambda *a, **k: TimedFile(open(*a, **k))

    def _time_fast_loop(self):
        """The master's fast loop calls the FMUs' library functions directly: time those calls too."""
        from orchestrator.master import fast_loop

        timer = self
        self._fast = (fast_loop.fmi2DoStep, fast_loop._reader, fast_loop._copier)

        def timed_fn(fn):
            return _timed(fn, time.perf_counter, timer._add_total)

        def with_timed(make, i):
            def made(*args):
                item = make(*args)
                return item if item[i] is None else (*item[:i], timed_fn(item[i]), *item[i + 1:])
            return made

        fast_loop.fmi2DoStep = timed_fn(self._fast[0])
        fast_loop._reader = with_timed(self._fast[1], 1)
        fast_loop._copier = with_timed(self._fast[2], 1)

    def __exit__(self, *exc):
        from orchestrator.fmi import fmu_adapter
        from orchestrator.log import mcap_log

        fmu_adapter.FmuAdapter.do_step = self._orig
        fmu_adapter.FmuAdapter._call = self._orig_call
        fmu_adapter.Batch.get, fmu_adapter.Batch.set = self._orig_get, self._orig_set
        mcap_log.McapLogger.step_complete = self._orig_log
        mcap_log.McapLogger.simulation_finished = self._orig_finished
        mcap_log.McapLogger._step_rows = self._orig_rows
        from orchestrator.log import mcap_file
        from orchestrator.master import fast_loop

        mcap_file._compressor = self._orig_compressor
        from orchestrator.log import logrec_lib

        logrec_lib.load = self._orig_load
        mcap_file.zlib = self._orig_zlib
        del mcap_log.open
        fast_loop.fmi2DoStep, fast_loop._reader, fast_loop._copier = self._fast
        from orchestrator.master import execution

        execution.Execution.run_steps = self._orig_steps
        execution.Execution.finish = self._orig_ex_finish


LOG_DECIMATE: dict[str, int] = {}


def cosim_seconds_per_step(scenario_path, overrides, steps, writer, fmu_dir, timer=None):
    s, infos = load_scenario(scenario_path, overrides, builtin=BuiltinResolver(fmu_dir))
    s.logging.decimate.update(LOG_DECIMATE)
    s.master.stop_time_s = s.master.start_time_s + steps * s.master.step_s
    s.events = [e for e in s.events if e.time_s <= s.master.stop_time_s]
    if writer == "off":
        s.logging.enabled = False
    else:
        s.logging.writer = writer.split("_")[0]
    out = ROOT / "build" / "bench" / f"cosim_{writer}"
    if writer.endswith("_python"):           # the Python reference record builder (orchestrator/log/signal_batch.py)
        os.environ["DCW_COSIM_LOG_RECORDS"] = "python"
    try:
        with _StepTimer() as timer:
            r = run(s, infos, out_dir=out)
    finally:
        os.environ.pop("DCW_COSIM_LOG_RECORDS", None)
    if not r.ok:
        raise RuntimeError(r.error)
    # wall time of the stepping only (initialisation excluded); the writer thread's CPU over the whole run
    return {"per_step_s": timer.stepping / steps, "fmi_s": timer.total / steps, "log_hook_s": timer.logging / steps,
            "writer_thread_cpu_s": timer.writer_thread_cpu / steps, "compress_s": timer.compress / steps,
            # CPU of this process (all threads; not a writer process) from the first step to the closed log
            "cpu_s": (timer.cpu_end - timer.cpu0) / steps}


POINTMASS_WALL = """\
name: bench_pointmass_wall
components:
  body:
    fmu: {pointmass}
    parameters: {{mass: 1000.0, "x0[1].y": -2.1, "x0[1].z": 0.5, "v0[1].x": 80.0, "v0[1].y": -1.0,
                 "x0[2].y": -2.1, "x0[2].z": 0.8, "x0[2].x": 3.0, "v0[2].x": 80.0, "v0[2].y": -1.0}}
  wall:
    fmu: builtin:wall
connections:
  - {{from: "body.cp[*].*", to: "wall.cp[*].*"}}
  - {{from: "wall.cp[*].F*", to: "body.cp[*].F*"}}
master: {{algorithm: gauss-seidel, step: 5.0e-4, stop_time: 1.0}}
"""


def pointmass_wall_scenario() -> Path:
    """Two point masses thrown at Wall.fmu (contact from ~0.1 s); the test FMU is built on the way."""
    from fmus_src.build import FmuRecipe, build_fmu

    out = ROOT / "build" / "bench"
    pm, _ = build_fmu(FmuRecipe("PointMass", ROOT / "tests" / "fmus" / "pointmass_fmu.py"), out / "fmus")
    p = out / "pointmass_wall.yaml"
    p.write_text(POINTMASS_WALL.format(pointmass=pm))
    return p


def direct_pointmass_wall(steps, with_outputs):
    """The same as pointmass_wall_scenario with WallModel and two point masses in one Python loop."""
    from wall_component import WallConfig, WallModel

    wall = WallModel(WallConfig(), n_points=16)
    p = np.zeros((16, 3))
    v = np.zeros((16, 3))
    p[0] = (0.0, -2.1, 0.5)
    p[1] = (3.0, -2.1, 0.8)
    v[:2] = (80.0, -1.0, 0.0)
    active = np.zeros(16, dtype=bool)
    active[:2] = True
    F = np.zeros((16, 3))
    h, m = 5.0e-4, 1000.0
    t0 = time.perf_counter()
    for _ in range(steps):
        a = F / m
        p += v * h + 0.5 * a * h * h
        v += a * h
        wall.set_points(p, v, active)
        wall.step(h)
        F = wall.mean_force_on_points_N.copy()
        if with_outputs:
            wall.M_tot_Nm, wall.M_star_N_m_per_m, wall.base_moment_Nm_per_m
            wall.node_w_m, wall.node_F_N, wall.pop_messages()
    return (time.perf_counter() - t0) / steps


def direct_seconds_per_step(scenario_path, overrides, steps, with_outputs):
    """The component libraries called directly, as the FMUs call them, without FMI and without a master."""
    from vehicle_component import VehicleModel, load_vehicle_parameters
    from wall_component import WallConfig, WallModel

    s, _ = load_scenario(scenario_path, overrides, builtin=BuiltinResolver(ROOT / "build" / "fmus"))
    vp = s.component("vehicle").parameters
    wp = s.component("wall").parameters
    vfile = ROOT / "scenarios" / "vehicles" / f"{vp.get('vehicle', 'etr500')}.yaml"
    veh = VehicleModel(load_vehicle_parameters(vfile),
                       contact="default" if vp.get("model.wheel_rail_contact", True) else None)
    skip = {"vehicle", "model.wheel_rail_contact", "initial.start", "initial.lateral_offset", "initial.yaw",
            "initial.lateral_speed"}
    for k, v in vp.items():
        if k not in skip and not k.startswith("failed."):
            veh.set_parameter(k, v)
    start = ("equilibrium", "nominal", "derailed")[int(vp.get("initial.start", 0))]
    opts = {"lateral_offset_m": vp.get("initial.lateral_offset", 0.0), "yaw_rad": vp.get("initial.yaw", 0.0),
            "lateral_speed_m_s": vp.get("initial.lateral_speed", 0.0)} if start == "derailed" else {}
    veh.initialize(start=start, **opts)
    names = {spec[0] for spec in WallConfig.parameter_specs()}
    n_cp = veh.n_cp
    wall = WallModel(WallConfig.from_fmu_parameters({k: v for k, v in wp.items() if k in names}), n_points=n_cp)
    active = np.ones(n_cp, dtype=bool)
    h = s.master.step_s
    F = np.zeros((n_cp, 3))
    t0 = time.perf_counter()
    for _ in range(steps):
        veh.set_cp_forces_N(F)
        veh.step(h)
        wall.set_points(veh.cp_position_m, veh.cp_velocity_m_s, active)
        wall.step(h)
        F = wall.mean_force_on_points_N.copy()
        if with_outputs:
            veh.outputs()
            wall.M_tot_Nm, wall.M_star_N_m_per_m, wall.base_moment_Nm_per_m
            wall.node_w_m, wall.node_F_N, wall.pop_messages()
    return (time.perf_counter() - t0) / steps


WRITERS = ("off", "inline", "thread", "process")


def measure_pair(label, scenario_path, overrides, steps, repeats, fmu_dir, direct):
    """Per writer, medians over the repeats of the step time and of the same-run fractions of it: FMI calls,
    the logger's step hook (on the master's thread), the master's own code; for the thread writer also the
    writer thread's CPU and the part of it that holds the GIL (its Python work, i.e. what it can take from the
    master's thread: counted into a conservative master + logging figure)."""
    direct_cols = {"direct_minimal": [], "direct_outputs": []}
    runs = {w: [] for w in WRITERS}
    for _ in range(repeats):
        direct_cols["direct_minimal"].append(direct(False))
        direct_cols["direct_outputs"].append(direct(True))
        for w in WRITERS:
            runs[w].append(cosim_seconds_per_step(scenario_path, overrides, steps, w, fmu_dir))
    med = {k: statistics.median(v) for k, v in direct_cols.items()}
    res = {"label": label, "seconds_per_step_median": med, "writers": {}}
    for w, rs in runs.items():
        def m(f):
            return statistics.median(f(r) for r in rs)
        per = m(lambda r: r["per_step_s"])
        d = {"seconds_per_step": per, "cpu_per_step": m(lambda r: r["cpu_s"]),
             "fmi_fraction": m(lambda r: r["fmi_s"] / r["per_step_s"]),
             "master_fraction": m(lambda r: 1.0 - (r["fmi_s"] + r["log_hook_s"]) / r["per_step_s"]),
             "logging_hook_fraction": m(lambda r: r["log_hook_s"] / r["per_step_s"]),
             "master_plus_logging_fraction": m(lambda r: 1.0 - r["fmi_s"] / r["per_step_s"])}
        if w.startswith("thread"):
            d["writer_thread_cpu_fraction"] = m(lambda r: r["writer_thread_cpu_s"] / r["per_step_s"])
            d["writer_thread_gil_fraction"] = m(lambda r: (r["writer_thread_cpu_s"] - r["compress_s"]) / r["per_step_s"])
            d["master_plus_logging_incl_writer_gil_fraction"] = m(
                lambda r: 1.0 - (r["fmi_s"] - r["writer_thread_cpu_s"] + r["compress_s"]) / r["per_step_s"])
        res["writers"][w] = d
        med[f"cosim_{w}"] = per
    res["ratio_cosim_off_to_direct_outputs"] = med["cosim_off"] / med["direct_outputs"]
    res["ratio_cosim_off_to_direct_minimal"] = med["cosim_off"] / med["direct_minimal"]
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "smoke.yaml")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--steps", type=int, default=150, help="steps of the vehicle + wall configuration")
    ap.add_argument("--pm-steps", type=int, default=600, help="steps of the point-mass + wall configuration")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--reference-seconds", type=float, default=0.0,
                    help="also run this many simulated seconds of scenarios/reference.yaml with full logging")
    ap.add_argument("--json", type=Path, help="write the figures as JSON")
    ap.add_argument("--skip-vehicle", action="store_true", help="only the point-mass + wall configuration")
    ap.add_argument("--trivial-steps", type=int, default=20000,
                    help="steps of the trivial pythonfmu pair against the plain fmpy loop (0: skip)")
    ap.add_argument("--log-decimate", action="append", default=[], metavar="COMP.PATTERN=N",
                    help="log these signals every N steps only, e.g. 'wall.node[*].*=10'")
    ap.add_argument("--python-records", action="store_true",
                    help="also the thread writer with the Python reference record builder (thread_python)")
    a = ap.parse_args(argv)
    global WRITERS
    if a.python_records:
        WRITERS = WRITERS + ("thread_python",)
    fmu_dir = ROOT / "build" / "fmus"
    for item in a.log_decimate:
        pat, n = item.rsplit("=", 1)
        LOG_DECIMATE[pat] = int(n)
    res = {"log_decimate": dict(LOG_DECIMATE),"scenario": str(a.scenario), "overrides": a.set, "steps": a.steps, "repeats": a.repeats,
           "load_average_1min_at_start": os.getloadavg()[0]}
    if a.trivial_steps:
        from trivial_pair import measure as trivial_pair
        res["trivial_pair"] = trivial_pair(a.trivial_steps, a.repeats, python_records=a.python_records)
    pw = pointmass_wall_scenario()
    res["pointmass_wall"] = measure_pair("2 point masses + Wall.fmu, h = 0.5 ms, contact from step ~200",
                                         pw, [], a.pm_steps, a.repeats, fmu_dir,
                                         lambda outs: direct_pointmass_wall(a.pm_steps, outs))
    if not a.skip_vehicle:
        try:
            res["vehicle_wall"] = measure_pair(
                f"Vehicle.fmu + Wall.fmu ({a.scenario.name})", a.scenario, a.set, a.steps, a.repeats, fmu_dir,
                lambda outs: direct_seconds_per_step(a.scenario, a.set, a.steps, outs))
        except Exception as exc:       # the vehicle may not run this scenario yet: say so in the output
            res["vehicle_wall"] = {"error": f"{type(exc).__name__}: {str(exc)[:500]}"}
    from mcap_encoding import measure
    res["mcap_encoding"] = measure(n_values=956, n_messages=2000, repeats=a.repeats)
    if a.reference_seconds > 0:
        s, infos = load_scenario(ROOT / "scenarios" / "reference.yaml", builtin=BuiltinResolver(fmu_dir))
        s.master.stop_time_s = a.reference_seconds
        r = run(s, infos, out_dir=ROOT / "build" / "bench" / "reference")
        res["reference"] = {"sim_time_s": r.summary.get("sim_time_s"), "wall_time_s": r.summary.get("wall_time_s"),
                            "real_time_factor": r.summary.get("real_time_factor"), "status": r.summary.get("status")}
    text = json.dumps(res, indent=2)
    print(text)
    if a.json:
        a.json.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
