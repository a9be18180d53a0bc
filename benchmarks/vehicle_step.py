"""Vehicle step cost per 1e-4 s RK4 step, three paths in one run: the compiled step (vstep.c, one call per
communication step of 4e-4 s), the same compiled kernels driven from Python stage by stage, and the numpy
reference; ETR 500 at 300 km/h in the reference curve (R 5500 m, 95 mm), from the solved steady state, from
the derailed start and from the reference run's state at 0.8 s (journal fracture at 0.2 s, wheelset 2 off
the rails, the bogie-frame part contacts engaged). Each includes the control-point kinematics, as
Vehicle.fmu computes them per step.

    python benchmarks/vehicle_step.py [--repeats 5] [--step-study]

Prints a Markdown block for docs/performance.md ("Vehicle step"). CPU time of this thread, interleaved
repeats from the same state, medians; the machine's load average beside them.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from vehicle_component import VehicleModel, load_vehicle_parameters  # noqa: E402


CLOCK = time.thread_time   # CPU time of this thread: robust on the shared 2-core machine (wall in the note)


def _paths(p, start):
    """The three ways to step the same vehicle from the same state: {name: (model, step function)}."""
    comp = VehicleModel(p, speed_m_s=300 / 3.6)
    comp.initialize("equilibrium" if start == FRACTURE else start)
    if start == FRACTURE:     # the reference run's journal fracture at 0.2 s, stepped to the derailed 0.8 s
        comp.fail_element("journal.ws2.left", 0.2)
        for _ in range(round(0.8 / COMM_S)):
            comp.step(COMM_S)
    state = comp.save_state()
    py = VehicleModel(p, speed_m_s=300 / 3.6)
    py.initialize("nominal")
    py.restore_state(state)
    py.step_in_one_call = False
    nump = VehicleModel(p, speed_m_s=300 / 3.6, backend="numpy")
    nump.initialize("nominal")
    nump.restore_state(state)

    def compiled():           # what Vehicle.fmu does per communication step: step, control-point kinematics
        comp.step(COMM_S)
        comp.cp_state()

    def driven(m):
        def f():
            m.step(COMM_S)
            np.hstack(m._cp_kinematics())
        return f
    return {"compiled, one call per communication step (vstep.c)": (comp, compiled),
            "compiled kernels driven from Python per RK4 stage": (py, driven(py)),
            "numpy reference": (nump, driven(nump))}, state


COMM_S = 4e-4          # the reference scenario's communication step: 4 internal RK4 steps of 1e-4 s
FRACTURE = "fracture"  # the state of the reference run at 0.8 s: wheelset 2 derailed, the frame parts engaged


def compare(start, repeats, number=50):
    """µs per 1e-4 s internal step of the three paths, interleaved repeats from the same state, medians."""
    p = load_vehicle_parameters(ROOT / "scenarios" / "vehicles" / "etr500.yaml")
    paths, state = _paths(p, start)
    per = {name: [] for name in paths}
    for _ in range(repeats):
        for name, (m, f) in paths.items():
            m.restore_state(state)
            n = number if "numpy" not in name else max(5, number // 10)
            t0 = CLOCK()
            for _ in range(n):
                f()
            per[name].append((CLOCK() - t0) / (n * round(COMM_S / 1e-4)) * 1e6)
    return {name: statistics.median(v) for name, v in per.items()}


def outputs_cost(repeats, number=100):
    """µs per VehicleModel.outputs() (every output, as a fully logged run reads them each step) in the derailed
    start: compiled kernels vs the numpy reference, interleaved, medians."""
    p = load_vehicle_parameters(ROOT / "scenarios" / "vehicles" / "etr500.yaml")
    models = {}
    for backend in ("auto", "numpy"):
        m = VehicleModel(p, speed_m_s=300 / 3.6, backend=backend)
        m.initialize("derailed")
        m.step(COMM_S)
        models[backend] = m
    per = {b: [] for b in models}
    for _ in range(repeats):
        for b, m in models.items():
            t0 = CLOCK()
            for _ in range(number):
                m._last_contact = None          # as after a step: the contact result is evaluated again
                m.outputs()
            per[b].append((CLOCK() - t0) / number * 1e6)
    return {b: statistics.median(v) for b, v in per.items()}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--step-study", action="store_true", help="accuracy of the internal step instead")
    args = ap.parse_args(argv)
    if args.step_study:
        return step_study()
    load0 = os.getloadavg()[0]
    rows = {start: compare(start, args.repeats) for start in ("equilibrium", "derailed", FRACTURE)}
    print(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
          f"{load0:.1f} -> {os.getloadavg()[0]:.1f}; Python {platform.python_version()}, numpy {np.__version__}; "
          f"{date.today()}\n")
    print("| path (µs per 1e-4 s RK4 step, incl. control-point kinematics) | steady curving | derailed start | "
          "journal fracture, t = 0.8 s (frame parts engaged) |")
    print("|---|---|---|---|")
    one = "compiled, one call per communication step (vstep.c)"
    for name in rows["equilibrium"]:
        cells = [f"{rows[s][name]:.1f} ({rows[s][name] / rows[s][one]:.2g}×)" for s in rows]
        print(f"| {name} | " + " | ".join(cells) + " |")
    out = outputs_cost(args.repeats)
    print(f"\noutputs() ({len(VehicleModel.output_names())} values), derailed start: compiled {out['auto']:.0f} µs, "
          f"numpy {out['numpy']:.0f} µs")


def step_study(duration_s=0.3):
    """Accuracy and cost of the internal step: a 3 mm lateral kick of the front bogie in the reference curve,
    integrated with h = 2.5e-5 s (reference) and the candidate steps; max deviation of wheel loads Q, lateral
    forces Y and wheelset lateral offsets over the run."""
    p = load_vehicle_parameters(ROOT / "scenarios" / "vehicles" / "etr500.yaml")
    base = VehicleModel(p, speed_m_s=300 / 3.6)
    base.initialize("equilibrium")
    st = base.save_state()
    y0 = base._y.copy()
    y0[1 + 3 * np.array([1, 3, 4])] += 0.003
    hist = {}
    cpu = {}
    for h in (2.5e-5, 1e-4, 2e-4, 5e-4, 1e-3):
        m = VehicleModel(p, speed_m_s=300 / 3.6, internal_step_s=h)
        m.initialize("nominal")
        m.restore_state(st)
        m.set_state_vector(y0)
        rows = []
        t0 = CLOCK()
        ok = True
        for _ in range(int(round(duration_s / 0.005))):
            m.step(0.005)
            o = m.outputs()
            row = [o[f"wheel[{j}].Q"] for j in range(1, 9)] + [o[f"wheel[{j}].Y"] for j in range(1, 9)] + \
                  [o[f"wheelset{k}.y_track"] for k in range(1, 5)]
            if not np.all(np.isfinite(row)):
                ok = False
                break
            rows.append(row)
        cpu[h] = CLOCK() - t0
        hist[h] = np.array(rows) if ok else None
    ref = hist[2.5e-5]
    print("\n| internal step s | CPU s for 0.3 s | max dQ N | max dY N | max dy mm |")
    print("|---|---|---|---|---|")
    for h in (1e-4, 2e-4, 5e-4, 1e-3):
        if hist[h] is None or hist[h].shape != ref.shape:
            print(f"| {h:g} | {cpu[h]:.2f} | unstable | | |")
            continue
        d = np.abs(hist[h] - ref)
        print(f"| {h:g} | {cpu[h]:.2f} | {d[:, :8].max():.0f} | {d[:, 8:16].max():.0f} | {1e3 * d[:, 16:].max():.3f} |")


if __name__ == "__main__":
    main()
