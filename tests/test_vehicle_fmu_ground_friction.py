"""Vehicle.fmu's ``contact.ground_friction`` (mu_g, ContactParameters) reaches the contact law: the real FMU
through fmpy in this process (pythonfmu runs its slave in the host interpreter), the slave's own contact
evaluated on a wheel sliding on the flat ground, against the regularised Coulomb law of
vehicle_component/contact/params.py: |F_t| = mu_g N v / sqrt(v^2 + v_reg^2).
"""
from __future__ import annotations

import gc
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from scipy.optimize import brentq

from tests.contact_support import kin

ROOT = Path(__file__).resolve().parents[1]
Y_CLEAR = 1.2            # wheelset 1.2 m to the left: the left wheel beyond the left rail, on the ground


def _instantiated(fmu, tmp_path, name, mu_g=None):
    """The real Vehicle.fmu instantiated, derailed start (the quickest to initialise), mu_g set if given."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(tmp_path / name)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.setInteger([vr["initial.start"]], [2])
    if mu_g is not None:
        f.setReal([vr["contact.ground_friction"]], [mu_g])
    return f, vr


def _instance(fmu, tmp_path, name, mu_g=None):
    f, vr = _instantiated(fmu, tmp_path, name, mu_g)
    f.enterInitializationMode()
    f.exitInitializationMode()
    slave = next(o for o in gc.get_objects() if type(o).__name__ == "Vehicle" and getattr(o, "instance_name", None)
                 == name)
    return f, vr, slave


def _sliding_friction(contact, vy_m_s):
    """(|tangential ground force|, normal ground force) on a wheel of a wheelset at rest height on the ground."""
    W = 2 * 83.4e3
    z = brentq(lambda z: contact.evaluate(kin(1, y=Y_CLEAR, z=z)).force_N[0, 2] - W, -0.4, 0.0, xtol=1e-14)
    g = contact.evaluate(kin(1, y=Y_CLEAR, z=z, vy=vy_m_s)).ground_force_N[0]
    return np.hypot(g[:, 0], g[:, 1]), g[:, 2]


@pytest.mark.parametrize("mu_g", [None, 0.3, 0.5])
def test_ground_friction_parameter_reaches_the_contact_law(builtin_fmus, tmp_path, mu_g):
    md = read_model_description(str(builtin_fmus["vehicle"]))
    var = next(v for v in md.modelVariables if v.name == "contact.ground_friction")
    assert (var.causality, var.variability, float(var.start)) == ("parameter", "fixed", 0.4)
    name = f"mu{mu_g}"
    f, vr, slave = _instance(builtin_fmus["vehicle"], tmp_path, name, mu_g)
    try:
        expected = 0.4 if mu_g is None else mu_g
        read_back = f.getReal([vr["contact.ground_friction"]])
        v_reg = slave.model.contact.params.ground_slip_regularisation_m_s
        ft, n = _sliding_friction(slave.model.contact, 2.0)
        f.doStep(currentCommunicationPoint=0.0, communicationStepSize=4e-4)  # and the model runs with it
    finally:
        del slave                       # no reference to the slave may outlive its instance
        gc.collect()
        f.terminate()
        f.freeInstance()
    assert read_back == [expected]
    assert n[0] > 1e4                                                      # the left wheel is on the ground
    assert ft[0] == pytest.approx(expected * n[0] * 2.0 / math.hypot(2.0, v_reg), rel=1e-6)


@pytest.mark.parametrize("sets, message", [
    (["vehicle.contact.ground_friction=-0.1"],
     "ContactParameters.ground_friction = -0.1 is outside the accepted range [0, 2]"),
    (["vehicle.model.wheel_rail_contact=false", "vehicle.contact.ground_friction=0.3"],
     "contact.ground_friction = 0.3 is set, but model.wheel_rail_contact = false builds no contact"),
])
def test_ground_friction_errors_are_clear(builtin_fmus, tmp_path, sets, message):
    """As a user meets them (a subprocess: the run forks its master): exit 1, the parameter named."""
    p = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", "scenarios/smoke.yaml",
                        *[a for kv in sets for a in ("--set", kv)], "--stop-time", "0.01", "--out", str(tmp_path / "o"),
                        "--fmu-dir", str(builtin_fmus["vehicle"].parent)], cwd=ROOT, capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert p.returncode == 1, p.stderr
    assert message in p.stderr, p.stderr
    assert "Traceback" not in p.stderr
