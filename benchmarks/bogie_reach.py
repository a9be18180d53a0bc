"""Study (not a timing): how far out the derailed front bogie swings, and how fast, with no wall.

    python benchmarks/bogie_reach.py [--faces 1.75,2.05,2.25] [--side left] [--duration 5] [--set NAME=VALUE ...]

Runs the vehicle library alone in the reference curve (R 5500 m, cant 95 mm, 300 km/h, etr500.yaml), fractures
journal.ws2.<side> at 0.2 s (as scenarios/reference.yaml does) and follows the outermost control point: its
distance from the track centreline, measured radially from the curve centre like the wall's Eq. 4. For each
wall face it prints when that point first reaches it and its outward speed there (m/s, a finite difference
over the 2 ms output step), then the largest reach. The faces default to the Table-1 walls' track-side faces
(d − s/2 for d = 1.9, 2.2, 2.4 m, s = 0.3 m). --set changes a model parameter before the start (the names
of VehicleModel.set_parameter, e.g. contact.side_stiffness_N_m15=1e6 for rails that no longer hold a derailed
wheel sideways). docs/validation.md, "Table 1 of the paper", quotes the output.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from vehicle_component import VehicleModel, load_vehicle_parameters  # noqa: E402


def outermost_m(model) -> float:
    """Largest radial distance of the control points outside the track centreline, m."""
    xc, yc = model.track.curve_center_m
    cp = model.cp_position_m
    return float((np.hypot(cp[:, 0] - xc, cp[:, 1] - yc) - model.track.curve_radius_m).max())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", default="1.75,2.05,2.25", help="wall-face distances from the centreline, m")
    ap.add_argument("--side", default="left", choices=["left", "right"])
    ap.add_argument("--duration", type=float, default=5.0, help="simulated time, s")
    ap.add_argument("--dt", type=float, default=0.002, help="output step, s")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="model parameter")
    args = ap.parse_args(argv)
    faces = sorted(float(f) for f in args.faces.split(","))
    m = VehicleModel(load_vehicle_parameters(ROOT / "scenarios" / "vehicles" / "etr500.yaml"), speed_m_s=300 / 3.6)
    for item in args.set:
        name, _, value = item.partition("=")
        m.set_parameter(name, float(value))
    m.initialize("equilibrium")
    m.fail_element(f"journal.ws2.{args.side}", 0.2)
    print("| wall face [m] | first reached [s] | outward speed there [m/s] |\n|---|---|---|")
    prev = outermost_m(m)
    largest = prev
    while m.time_s < args.duration - 1e-9:
        m.step(args.dt)
        now = outermost_m(m)
        while faces and now >= faces[0]:
            print(f"| {faces.pop(0):.2f} | {m.time_s:.3f} | {(now - prev) / args.dt:.2f} |")
        largest = max(largest, now)
        prev = now
    for f in faces:
        print(f"| {f:.2f} | never | — |")
    print(f"\nlargest reach of the outermost control point in {args.duration:g} s: {largest:.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
