"""The compiled kernels are a product: built at install (setup.py) and shipped in Vehicle.fmu; a missing or
stale library and a missing compiler are clear errors; numpy runs only when asked for; Vehicle.fmu's rollback
state is a copy (save, step, restore, step = the same outputs)."""
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from vehicle_component import VehicleModel, cbuild, load_vehicle_parameters
from vehicle_testing import ETR500

ROOT = Path(__file__).resolve().parents[1]


def test_missing_library_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.setattr(cbuild, "_LIB", None)
    monkeypatch.setattr(cbuild, "HERE", tmp_path / "vehicle_component")
    monkeypatch.delenv("DCW_COSIM_KERNELS_PATH", raising=False)
    with pytest.raises(cbuild.CompiledKernelsError, match=r"not built.*pip install -e .*model.backend = numpy"):
        cbuild.load()


def test_stale_library_is_a_clear_error(monkeypatch, tmp_path):
    lib = tmp_path / cbuild.library_filename()
    shutil.copy(cbuild.HERE / cbuild.library_filename(), lib)
    monkeypatch.setattr(cbuild, "_LIB", None)
    monkeypatch.setattr(cbuild, "_HASH", "0123456789abcdef")       # as after an edit of a .c file
    monkeypatch.setenv("DCW_COSIM_KERNELS_PATH", str(lib))
    with pytest.raises(cbuild.CompiledKernelsError, match="other C sources.*rebuild"):
        cbuild.load()


def test_installed_library_matches_the_sources():
    lib = cbuild.load()
    assert lib.dcw_kernels_hash().decode() == cbuild.sources_hash()


def test_setup_without_a_compiler_fails_clearly(tmp_path):
    env = dict(os.environ, CC=str(tmp_path / "no-such-cc"))
    proc = subprocess.run([sys.executable, "setup.py", "build_ext", "--build-lib", str(tmp_path / "lib"),
                           "--build-temp", str(tmp_path / "tmp")], cwd=ROOT, env=env, capture_output=True,
                          text=True)
    assert proc.returncode != 0
    assert "compiled kernels or log record builder could not be built" in proc.stderr and "C compiler" in proc.stderr
    assert not list(tmp_path.rglob(cbuild.library_filename()))


def test_numpy_only_when_asked():
    p = load_vehicle_parameters(ETR500)
    m = VehicleModel(p, backend="numpy")
    assert m.rhs_backend == "numpy" and m.contact.backend == "numpy"
    m = VehicleModel(p)
    assert m.rhs_backend == "c" and m.contact.backend == "c"


def test_vehicle_fmu_ships_the_library(builtin_fmus):
    with zipfile.ZipFile(builtin_fmus["vehicle"]) as z:
        names = z.namelist()
    assert f"resources/binaries/{cbuild.fmi_platform()}/{cbuild.library_filename()}" in names


class _Vehicle:
    def __init__(self, fmu, tmp_path):
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
        unzip = extract(str(fmu), unzipdir=str(tmp_path / "vehicle"))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="vehicle")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.setInteger([self.vr["initial.start"]], [2])                 # derailed start (fast)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def step(self, h=4e-4):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def outputs(self):
        return np.array(self.fmu.getReal(self.outs))


def test_vehicle_fmu_rollback_restores_outputs_exactly(builtin_fmus, tmp_path):
    v = _Vehicle(builtin_fmus["vehicle"], tmp_path)
    try:
        assert v.fmu.getString([v.vr["model.backend_in_use"]]) == [b"compiled"]
        forces = [v.vr[f"cp[6].F{c}"] for c in "xyz"]
        v.fmu.setReal(forces, [1e3, -2e4, 5e3])
        for _ in range(3):
            v.step()                                   # outputs never read: stale when the state is saved
        t_saved = v.t
        saved = v.fmu.getFMUstate()
        first = [v.step() or v.outputs() for _ in range(2)]
        v.fmu.setFMUstate(saved)
        v.t = t_saved
        again = [v.step() or v.outputs() for _ in range(2)]
        assert all(np.array_equal(a, b) for a, b in zip(first, again))
        v.fmu.setFMUstate(saved)                         # the outputs of the saved state itself, read late
        v.t = t_saved
        at_save = v.outputs()
        v.fmu.freeFMUstate(saved)
        saved = v.fmu.getFMUstate()                      # saved with fresh outputs
        v.step()
        v.fmu.setFMUstate(saved)
        assert np.array_equal(v.outputs(), at_save)
        v.fmu.freeFMUstate(saved)
    finally:
        v.fmu.terminate()
        v.fmu.freeInstance()
