"""`cosim sweep`: a small sweep on the local process pool and on a real dask.distributed LocalCluster give
identical results; a bad case is reported without stopping the others; a re-run skips what is up to date.

The cases run the two-oscillator test FMU (tests/fmus/oscillator_fmu.py) whose runs have a known answer
(x1 = x0 (cos t + cos √3 t)/2 for the coupled pair, see test_master_oscillators.py), so the test also checks
that each case's value reached its FMU and that the table carries the numbers of each case's own run.
"""
from __future__ import annotations

import importlib.util
import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from orchestrator import ScenarioError
from orchestrator.cli import main
from orchestrator.log.reader import read_messages, read_signals
from orchestrator.sweep.results_plot import panels
from orchestrator.sweep.runner import run_sweep
from sweep_helpers import pointmass_wall_base

X0 = [0.5, 1.0, 2.0]


@pytest.fixture
def sweep_file(tmp_path, osc_scenario):
    """A base scenario of two coupled oscillators and a 3-case grid over a.x0 (+ optional extra cases)."""
    base = osc_scenario(algorithm="gauss-seidel", step=0.01, stop=1.0, name="osc")

    def make(extra_cases: str = "", name: str = "small", grid: str = "  a.x0: [0.5, 1.0, 2.0]\n"):
        text = textwrap.dedent(f"""\
            name: {name}
            base: {base.name}
            set: {{b.k: 1.0}}
            """) + "grid:\n" + grid + extra_cases
        p = tmp_path / f"{name}.yaml"
        p.write_text(text)
        return p

    return make


def _case_signals(row):
    t, names, x = read_signals(row.summary["log"], "/a/outputs")
    return t, x[:, names.index("x")]


def _x1_exact(x0, t):
    return x0 * 0.5 * (np.cos(t) + np.cos(math.sqrt(3.0) * t))


def test_local_pool_and_dask_cluster_identical(sweep_file, tmp_path):
    distributed = pytest.importorskip("distributed")
    path = sweep_file()
    local = run_sweep(path, tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask = run_sweep(path, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    assert local.backend.startswith("local pool") and dask.backend.startswith("dask")
    assert [r.status for r in local.rows] == ["completed"] * 3, [r.error for r in local.rows]
    assert [r.status for r in dask.rows] == ["completed"] * 3, [r.error for r in dask.rows]
    # identical tables (float repr: bit-identical numbers) and identical logged signals per case
    assert local.csv_path.read_text() == dask.csv_path.read_text()
    for a, b, x0 in zip(local.rows, dask.rows, X0):
        assert a.case == b.case == f"x0-{x0:g}"
        ta, xa = _case_signals(a)
        tb, xb = _case_signals(b)
        assert np.array_equal(ta, tb) and np.array_equal(xa, xb)
        # the case's value reached the FMU: logged parameter and the physics of that run (analytic x1(t))
        params = [m for _, _, m in read_messages(a.summary["log"], {"/a/parameters"})][0]
        assert params["x0"] == x0
        assert np.max(np.abs(xa - _x1_exact(x0, ta))) < 0.02 * x0
        # the Dask run's files came back to the client's folder
        assert (tmp_path / "dask" / b.case / "osc.mcap").is_file()
        assert json.loads((tmp_path / "dask" / b.case / "summary.json").read_text())["status"] == "completed"


def test_wall_fmu_sweep_local_pool_and_dask_identical(tmp_path, test_fmus):
    """3 cases moving the real wall (shipped to Dask workers as bytes): same table and logs on both backends;
    each case's first impact comes when the mass has crossed the face, d - 0.15 - 1.80 m, at 2 m/s (kinematics, independent
    of the wall model), so the case value reached the wall FMU."""
    distributed = pytest.importorskip("distributed")
    pointmass_wall_base(tmp_path, test_fmus["pointmass"])
    path = tmp_path / "walls.yaml"
    path.write_text("name: walls\nbase: pmwall.yaml\ngrid:\n  wall.distance: [2.1, 2.2, 2.3]\n")
    local = run_sweep(path, tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask = run_sweep(path, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    assert local.ok and dask.ok, [(r.case, r.error) for r in local.rows + dask.rows if r.error]
    assert local.csv_path.read_text() == dask.csv_path.read_text()
    for a, b, d in zip(local.rows, dask.rows, [2.1, 2.2, 2.3]):
        ta, names, fa = read_signals(a.summary["log"], "/wall/outputs")
        tb, _, fb = read_signals(b.summary["log"], "/wall/outputs")
        assert np.array_equal(ta, tb) and np.array_equal(fa, fb)
        t_hit = (d - 1.95) / 2.0
        assert abs(a.summary["first_impact_time_s"] - t_hit) <= 2 * 0.0005, (d, a.summary["first_impact_time_s"])
        assert a.summary["peak_impact_force_N"] > 0 and a.summary["peak_M_tot_Nm"] > 0


def test_failed_cases_reported_others_complete(sweep_file, tmp_path):
    extra = textwrap.dedent("""\
        cases:
          - name: ok
            reference: {steps: 100}
          - name: badparam
            set: {a.no_such_parameter: 1.0}
          - name: badtype
            set: {a.k: "stiff"}
          - name: crash
            set: {a.fail_at: 0.5}
        """)
    path = sweep_file(extra, grid="  a.x0: [1.0]\n")
    res = run_sweep(path, tmp_path / "out", workers=2, progress=False, isolate=False)
    status = {r.case: r.status for r in res.rows}
    assert status == {"ok_x0-1": "completed", "badparam_x0-1": "invalid", "badtype_x0-1": "invalid",
                      "crash_x0-1": "error"}
    rows = {r.case: r for r in res.rows}
    # each message names the sweep file, its line, the case and the culprit
    assert f"{path}:10:" in rows["badparam_x0-1"].error and "no_such_parameter" in rows["badparam_x0-1"].error
    assert "a.k" in rows["badtype_x0-1"].error or "'k'" in rows["badtype_x0-1"].error
    assert "FMU 'a' at t = 0.5 s" in rows["crash_x0-1"].error
    # the failed run still left its finished log; the table lists every case with its status
    assert rows["crash_x0-1"].summary["steps"] == 50
    csv = res.csv_path.read_text().splitlines()
    assert len(csv) == 5 and csv[0].startswith("case,status")
    assert any(line.startswith("badparam_x0-1,invalid,") for line in csv)
    md = res.markdown_path.read_text()
    assert "| crash_x0-1 | error |" in md and "no_such_parameter" in md
    assert not res.ok
    # the chart: the column with a reference (no wall here, so no impact figures), a bar for the completed case only
    by_column = {p.column: p for p in panels(res.spec, res.rows)}
    assert list(by_column) == ["steps"]
    steps = by_column["steps"]
    assert steps.cases == list(status) and steps.ours[1:] == [None, None, None]
    assert steps.ours[0] == rows["ok_x0-1"].summary["steps"] == 100 and steps.reference[0] == 100
    assert (res.plot_path is not None) == (importlib.util.find_spec("matplotlib") is not None)


def test_rerun_skips_unchanged_cases(sweep_file, tmp_path):
    path = sweep_file()
    out = tmp_path / "out"
    first = run_sweep(path, out, workers=0, progress=False, isolate=False)
    assert first.ok and not any(r.skipped for r in first.rows)
    logs = {r.case: r.summary["log"] for r in first.rows}
    mtimes = {c: (out / c / "osc.mcap").stat().st_mtime_ns for c in logs}

    second = run_sweep(path, out, workers=0, progress=False, isolate=False)
    assert all(r.skipped for r in second.rows)
    assert {c: (out / c / "osc.mcap").stat().st_mtime_ns for c in logs} == mtimes
    assert second.csv_path.read_text() == first.csv_path.read_text()

    # an incomplete log (a killed run) and a changed input are run again, the rest is reused
    cut = out / "x0-0.5" / "osc.mcap"
    cut.write_bytes(cut.read_bytes()[:-100])
    path.write_text(path.read_text().replace("b.k: 1.0", "b.k: 1.5"))
    third = run_sweep(path, out, workers=0, progress=False, isolate=False)
    assert [r.skipped for r in third.rows] == [False, False, False]   # b.k changed for every case
    path.write_text(path.read_text().replace("[0.5, 1.0, 2.0]", "[0.5, 1.0, 3.0]"))
    fourth = run_sweep(path, out, workers=0, progress=False, isolate=False)
    assert [r.skipped for r in fourth.rows] == [True, True, False]
    third_again = run_sweep(path, out, workers=0, progress=False, force=True, isolate=False)
    assert not any(r.skipped for r in third_again.rows)


def test_sweep_file_errors_name_file_and_line(tmp_path, sweep_file, capsys):
    path = sweep_file(grid="  a.x0: []\n")
    with pytest.raises(ScenarioError) as exc:
        run_sweep(path, tmp_path / "o", workers=0, progress=False)
    assert f"{path}:5:" in str(exc.value) and "a.x0" in str(exc.value)

    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nbase: nowhere.yaml\ngrid: {master.bogus: [1]}\nplot: yes\n")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o2"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml:2:" in err and "nowhere.yaml" in err
    assert "bad.yaml:3:" in err and "master.bogus" in err
    assert "bad.yaml:4:" in err and "plot" in err
    assert "Traceback" not in err


def test_cli_sweep_writes_tables_and_exit_code(sweep_file, tmp_path, capsys):
    path = sweep_file()
    assert main(["sweep", str(path), "--workers", "0", "--out", str(tmp_path / "c")]) == 0
    out = capsys.readouterr()
    assert "3 cases, 3 completed" in out.out and "| x0-2 | completed |" in out.out
    assert "3/3 cases" in out.err                       # the progress bar across cases
    assert (tmp_path / "c" / "results.csv").is_file() and (tmp_path / "c" / "results.md").is_file()


@pytest.fixture
def crasher_sweep(tmp_path):
    from fmus_src.build import FmuRecipe, build_fmu

    here = __import__("pathlib").Path(__file__).resolve().parent
    fmu, _ = build_fmu(FmuRecipe("Crasher", here / "fmus" / "crasher_fmu.py"), here / "_work" / "fmus")
    (tmp_path / "clock.yaml").write_text(f"name: clock\ncomponents:\n  c: {{fmu: {fmu}}}\n"
                                         "master: {step: 0.01, stop_time: 0.2}\n")
    p = tmp_path / "crash.yaml"
    p.write_text("name: crash\nbase: clock.yaml\ncases:\n  - {name: first, set: {c.exit_at: -1.0}}\n"
                 "  - {name: dies, set: {c.exit_at: 0.05}}\n  - {name: last, set: {c.exit_at: -2.0}}\n")
    return p


def test_case_process_death_reported_others_complete(crasher_sweep, tmp_path):
    res = run_sweep(crasher_sweep, tmp_path / "out", workers=2, progress=False)
    status = {r.case: r.status for r in res.rows}
    assert status == {"first": "completed", "dies": "error", "last": "completed"}
    assert "process died (exit code 3)" in res.row("dies").error
    assert res.row("last").summary["steps"] == 20


def test_pool_worker_death_without_isolation(crasher_sweep, tmp_path):
    """Cases run inside the pool's processes: the crash breaks the pool; the unfinished cases are re-run
    each in a fresh process and only the crashing one is reported."""
    res = run_sweep(crasher_sweep, tmp_path / "out", workers=2, progress=False, isolate=False)
    status = {r.case: r.status for r in res.rows}
    assert status == {"first": "completed", "dies": "error", "last": "completed"}
    assert "worker process died" in res.row("dies").error


def test_dask_worker_death_reported_others_complete(crasher_sweep, tmp_path):
    distributed = pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster:
            res = run_sweep(crasher_sweep, tmp_path / "out", scheduler=cluster.scheduler_address, progress=False)
    status = {r.case: r.status for r in res.rows}
    assert status == {"first": "completed", "dies": "error", "last": "completed"}
    assert "process died (exit code 3)" in res.row("dies").error


def test_reference_values_beside_results(sweep_file, tmp_path):
    """Published values sit beside each figure with (ours - ref) / ref; ours here: 100 steps of 0.01 s."""
    extra = textwrap.dedent("""\
        reference_label: paper
        columns: [steps, sim_time_s]
        cases:
          - {name: r, reference: {steps: 80, sim_time_s: 1.25}}
        """)
    res = run_sweep(sweep_file(extra, grid="  a.x0: [1.0]\n"), tmp_path / "o", workers=0, progress=False,
                    isolate=False)
    header, row = res.csv_path.read_text().splitlines()
    assert header == ("case,status,steps,steps_paper,steps_rel_diff,sim_time_s,sim_time_s_paper,"
                      "sim_time_s_rel_diff,error")
    cells = row.split(",")
    assert cells[2] == "100" and float(cells[4]) == pytest.approx(0.25)
    assert float(cells[5]) == pytest.approx(1.0) and float(cells[7]) == pytest.approx(-0.2)
    md = res.markdown_path.read_text()
    assert "| steps | steps paper | Δsteps | sim time [s] | sim time paper [s] | Δsim time |" in md
    assert "+25.0 %" in md and "-20.0 %" in md
    # the chart: one panel per referenced figure, our bar beside the reference's
    if importlib.util.find_spec("matplotlib") is None:                     # the chart is optional
        assert res.plot_path is None and not (res.out_dir / "results.png").exists()
    else:
        assert res.plot_path == res.out_dir / "results.png"
        assert res.plot_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bars = {p.column: (p.ours, p.reference) for p in panels(res.spec, res.rows)}
    assert bars == {"steps": ([100.0], [80.0]), "sim_time_s": ([pytest.approx(1.0)], [1.25])}


def test_exponent_numbers_read_as_numbers(tmp_path):
    """PyYAML leaves 2.5e9 / 435.0e3 (no exponent sign) as strings; a sweep file reads them as numbers."""
    from orchestrator.sweep.spec import parse_sweep

    (tmp_path / "b.yaml").write_text("name: b\ncomponents: {}\n")
    p = tmp_path / "s.yaml"
    p.write_text("base: b.yaml\nset: {w.H_c: 1e10}\ngrid:\n  w.E: [2.5e9, 3.3e+10]\n"
                 "cases:\n  - {name: a, set: {w.label: e5}, reference: {peak_impact_force_N: 435.0e3}}\n")
    spec = parse_sweep(p)
    assert [c.values for c in spec.cases] == [{"w.H_c": 1e10, "w.E": 2.5e9, "w.label": "e5"},
                                              {"w.H_c": 1e10, "w.E": 3.3e10, "w.label": "e5"}]
    assert spec.cases[0].reference == {"peak_impact_force_N": 435e3}


def test_results_chart_of_an_earlier_run_is_not_left_behind(sweep_file, tmp_path):
    """A run that draws no chart (here: no case to draw) removes the results.png an earlier run left."""
    from orchestrator.sweep.results_plot import write_results_plot
    from orchestrator.sweep.spec import load_sweep_spec
    spec = load_sweep_spec(sweep_file())
    (tmp_path / "results.png").write_bytes(b"an older chart")
    assert write_results_plot(spec, [], tmp_path) is None
    assert not (tmp_path / "results.png").exists()


def test_code_change_reruns_every_case(sweep_file, tmp_path, monkeypatch):
    """The cache key covers the code: another source hash (as after an edit of any module) re-runs all cases."""
    from orchestrator.sweep import code_hash, runner

    path = sweep_file()
    out = tmp_path / "out"
    assert run_sweep(path, out, workers=0, progress=False, isolate=False).ok
    assert all(r.skipped for r in run_sweep(path, out, workers=0, progress=False, isolate=False).rows)
    real = code_hash.source_hash
    monkeypatch.setattr(runner, "code_fingerprint",
                        lambda: {"version": code_hash.package_version(),
                                 "sources": real(code_hash.package_folders()) + "-edited"})
    again = run_sweep(path, out, workers=0, progress=False, isolate=False)
    assert again.ok and not any(r.skipped for r in again.rows)
    monkeypatch.setattr(runner, "code_fingerprint", lambda: {"version": "0.0.0-other", "sources": "same"})
    assert not any(r.skipped for r in run_sweep(path, out, workers=0, progress=False, isolate=False).rows)


def test_source_hash_follows_every_source_file_and_nothing_else(tmp_path):
    """On a temporary copy of the packages: editing a .py, .c, .h or .yaml changes the hash; a byte-code
    cache or a file of another kind does not."""
    import shutil

    from orchestrator.sweep.code_hash import CODE_SUFFIXES, package_folders, source_hash

    folders = {}
    for name, src in package_folders().items():
        folders[name] = tmp_path / name
        shutil.copytree(src, folders[name], ignore=shutil.ignore_patterns("__pycache__"))
    assert set(folders) == {"orchestrator", "vehicle_component", "wall_component", "fmus_src"}
    h0 = source_hash(folders)
    assert source_hash(folders) == h0
    (folders["wall_component"] / "__pycache__").mkdir(exist_ok=True)
    (folders["wall_component"] / "__pycache__" / "x.py").write_text("cached = 1\n")
    (folders["fmus_src"] / "notes.txt").write_text("not code\n")
    assert source_hash(folders) == h0
    for suffix in CODE_SUFFIXES:              # a new source file of each kind
        (folders["fmus_src"] / f"probe{suffix}").write_text("x\n")
        h1 = source_hash(folders)
        assert h1 != h0, f"a new {suffix} file did not change the hash"
        h0 = h1
    for f in (folders["orchestrator"] / "master" / "algorithms.py", folders["vehicle_component"] / "vkernel.c"):
        f.write_bytes(f.read_bytes() + b"\n")  # one byte more in an existing source
        h1 = source_hash(folders)
        assert h1 != h0, f"{f.name} changed but the hash did not"
        h0 = h1


def test_a_wall_fmu_loaded_in_this_process_does_not_change_the_code_shipped(builtin_fmus, tmp_path):
    """A pythonfmu Wall.fmu instantiated in the client process imports ``wall_component`` from its extracted
    resources folder; the sweep still hashes and ships the packages beside its own ``orchestrator``
    (run in a fresh interpreter: the FMU's module copy would otherwise stay in this test session)."""
    import subprocess
    import sys

    script = textwrap.dedent(f"""
        import json, sys
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        from orchestrator.sweep import code_hash, launch
        before = (launch.client_code_hash(), launch.code_zip())
        md = read_model_description({str(builtin_fmus["wall"])!r})
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract({str(builtin_fmus["wall"])!r}, {str(tmp_path / "x")!r}),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="w")
        slave.instantiate()
        wall = sys.modules["wall_component"].__file__
        after = (launch.client_code_hash(), launch.code_zip())
        print(json.dumps({{"wall": wall, "own": str(code_hash.own_package_folders()["wall_component"]),
                          "found": str(code_hash.package_folders()["wall_component"]),
                          "same_hash": before[0] == after[0], "same_zip": before[1] == after[1]}}))
        slave.freeInstance()
        """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert str(tmp_path / "x") in got["wall"] and str(tmp_path / "x") in got["found"], got   # the trap is real
    assert Path(got["own"]) == Path(__file__).resolve().parent.parent / "wall_component", got
    assert got["same_hash"] and got["same_zip"], got


def test_the_shipped_code_carries_the_compiled_record_builder(tmp_path):
    """The master on a worker imports the shipped `orchestrator`, whose log needs the compiled record builder
    (orchestrator/log/logrec.c, built at install): the code zip carries the client's library and no other
    compiled file, and the unpacked copy loads it in a fresh interpreter and checks it against its sources."""
    import io
    import subprocess
    import sys
    import zipfile

    from orchestrator.log import logrec_lib
    from orchestrator.sweep import launch

    names = zipfile.ZipFile(io.BytesIO(launch.code_zip())).namelist()
    compiled = [n for n in names if n.endswith((".so", ".dylib", ".dll", ".pyc", ".fmu"))]
    assert compiled == [f"orchestrator/log/{logrec_lib.library_filename()}"], compiled
    folder = tmp_path / "unpacked"
    zipfile.ZipFile(io.BytesIO(launch.code_zip())).extractall(folder)
    script = ("import orchestrator.log.logrec_lib as m; m.load(); print(m.__file__)")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                          cwd=tmp_path, env={"PYTHONPATH": str(folder), "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert Path(proc.stdout.strip()).parent == folder / "orchestrator" / "log"
