"""The Monte-Carlo sweep (``samples:``) against a known distribution: the test FMU tests/fmus/load_fmu.py
outputs wall loads that are closed-form functions of its sampled parameters, so the exact quantiles are known:
a ~ U(0, 1), b ~ N(0, 0.5); impact when a > 0.25 (P = 0.75); given an impact F = 1e6 (a - 0.25) ~ U(0, 750 kN),
M_tot = 1e5 exp(b), M* = 2e4 (1 + a). The estimated P50 / P95 must lie in the intervals the sweep reports
around them *and* those intervals must contain the exact values; the same seed gives the same samples.csv on
the local pool, a Dask LocalCluster and separately started dask processes; a sweep killed midway and resumed
gives the same file as an uninterrupted one; a failing sample is retried once and recorded as failed.
"""
from __future__ import annotations

import csv
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import binom, norm

from fmus_src.build import FmuRecipe, build_fmu
from orchestrator import ScenarioError
from orchestrator.sweep.runner import run_sweep
from orchestrator.sweep.spec import parse_sweep
from sweep_helpers import DaskProcesses, _wait_for, load_model_sweep

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
EXACT = {  # quantiles given an impact, closed form (module docstring)
    ("F", 0.50): 0.50 * 750e3, ("F", 0.95): 0.95 * 750e3,
    ("M_tot", 0.50): 1e5, ("M_tot", 0.95): 1e5 * math.exp(0.5 * norm.ppf(0.95)),
    ("M*", 0.50): 2e4 * (1.25 + 0.50 * 0.75), ("M*", 0.95): 2e4 * (1.25 + 0.95 * 0.75),
}


@pytest.fixture(scope="session")
def load_fmu():
    fmu, _ = build_fmu(FmuRecipe("LoadModel", HERE / "fmus" / "load_fmu.py"), HERE / "_work" / "fmus")
    return fmu


def _read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _stats(out):
    return {(r["layout"], r["quantity"]): r for r in _read(out / "design_loads.csv")}


def test_quantiles_and_their_intervals_contain_the_exact_values(tmp_path, load_fmu):
    res = run_sweep(load_model_sweep(tmp_path, load_fmu, n=64), tmp_path / "out", workers=2, progress=False)
    assert res.ok, [r.error for r in res.rows if r.error]
    rows = _read(tmp_path / "out" / "samples.csv")
    assert len(rows) == 64 and {r["status"] for r in rows} == {"completed"}
    for r in rows:                       # each sample's loads are the FMU's closed form of its own inputs
        a, b = float(r["wall.a"]), float(r["wall.b"])
        assert float(r["peak_impact_force_N"]) == pytest.approx(1e6 * max(0.0, a - 0.25), rel=1e-12, abs=1e-6)
        assert (r["struck"] == "true") == (a > 0.25)
        if a > 0.25:
            assert float(r["peak_M_tot_Nm"]) == pytest.approx(1e5 * math.exp(b), rel=1e-12)
    s = _stats(tmp_path / "out")
    p = s[("", "P(impact)")]
    assert float(p["low"]) <= 0.75 <= float(p["high"])
    struck = [float(r["peak_impact_force_N"]) for r in rows if r["struck"] == "true"]
    fields = {"F": "peak_impact_force_N", "M_tot": "peak_M_tot_Nm", "M*": "peak_M_star_Nm_per_m"}
    for (name, q), exact in EXACT.items():
        x = s[("", f"{name} P{round(q * 100)}")]
        est = float(x["estimate"])
        lo, hi = (float(x["low"]) if x["low"] else -math.inf), (float(x["high"]) if x["high"] else math.inf)
        assert lo <= est <= hi and lo <= exact <= hi, (name, q, lo, est, exact, hi)
        assert float(x["boot_low"]) <= est <= float(x["boot_high"])
        # the order statistics of the binomial rule, found here by brute force over all rank pairs
        y = sorted(float(r[fields[name]]) for r in rows if r["struck"] == "true")
        k = len(y)
        cdf = binom.cdf(np.arange(k + 1), k, q)
        ls = [i for i in range(1, k + 1) if cdf[i - 1] <= 0.05]
        us = [i for i in range(1, k + 1) if 1 - cdf[i - 1] <= 0.05]
        assert lo == (y[max(ls) - 1] if ls else -math.inf) and hi == (y[min(us) - 1] if us else math.inf)
    assert s[("", "F P95")]["high"] == "" and 0.95 ** len(struck) > 0.05    # 48 struck: no finite upper end
    assert float(s[("", "F P95")]["estimate"]) == pytest.approx(np.quantile(struck, 0.95), rel=1e-12)
    md = (tmp_path / "out" / "design_loads.md").read_text()
    assert "P(impact)" in md and "Spearman" in md and "P95 of F against the number of samples" in md
    ranking = [ln.split("|")[1].strip() for ln in md.splitlines() if ln.startswith("| wall.")]
    assert ranking[0] == "wall.a" and ranking[-1] == "wall.tag", ranking   # a drives F, tag nothing


def test_same_seed_same_samples_csv_on_pool_localcluster_and_dask_processes(tmp_path, load_fmu):
    distributed = pytest.importorskip("distributed")
    path = load_model_sweep(tmp_path, load_fmu, n=8, layouts="cases:\n  - {name: A}\n  - {name: B}\n")
    pool = run_sweep(path, tmp_path / "pool", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        local = run_sweep(path, tmp_path / "lc", scheduler=cluster.scheduler_address, progress=False)
    with DaskProcesses(tmp_path / "cluster", [{}, {}]) as cl:
        procs = run_sweep(path, tmp_path / "dp", scheduler=cl.address, progress=False)
    assert pool.ok and local.ok and procs.ok
    ref = (tmp_path / "pool" / "samples.csv").read_bytes()
    assert len(ref.splitlines()) == 17
    assert (tmp_path / "lc" / "samples.csv").read_bytes() == ref
    assert (tmp_path / "dp" / "samples.csv").read_bytes() == ref
    assert (tmp_path / "dp" / "design_loads.csv").read_bytes() == (tmp_path / "pool" / "design_loads.csv").read_bytes()


def test_killed_and_resumed_gives_the_uninterrupted_samples_csv(tmp_path, load_fmu):
    path = load_model_sweep(tmp_path, load_fmu, n=16)
    whole = run_sweep(path, tmp_path / "whole", workers=1, progress=False)
    assert whole.ok
    out = tmp_path / "cut"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "sweep", str(path), "--workers", "1",
                             "--out", str(out), "-q"], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for(lambda: len(list(out.glob("s*/case.json"))) >= 5, 120, "five samples to finish")
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(list(out.glob("s*/case.json")))
    assert 5 <= done < 16 and not (out / "samples.csv").exists()
    resumed = run_sweep(path, out, workers=1, progress=False)
    assert resumed.ok and sum(r.skipped for r in resumed.rows) == done
    assert (out / "samples.csv").read_bytes() == (tmp_path / "whole" / "samples.csv").read_bytes()


def test_a_failing_sample_is_retried_once_then_recorded_failed(tmp_path, load_fmu):
    layouts = "cases:\n  - {name: weak, set: {wall.fail_below: 0.2}}\n"
    res = run_sweep(load_model_sweep(tmp_path, load_fmu, n=16, layouts=layouts), tmp_path / "o", workers=2,
                    progress=False)
    rows = _read(tmp_path / "o" / "samples.csv")
    bad = [r for r in rows if float(r["wall.a"]) < 0.2]
    assert bad and all(r["status"] == "error" and "fail_below" in r["error"] for r in bad)
    assert all(r["status"] == "completed" for r in rows if float(r["wall.a"]) >= 0.2)
    assert any(n.startswith(f"{len(bad)} failed sample(s) retried once") for n in res.notes), res.notes
    s = _stats(tmp_path / "o")
    assert s[("weak", "failed samples")]["estimate"] == str(len(bad))
    assert int(s[("weak", "P(impact)")]["n"]) == 16 - len(bad)


def test_samples_block_errors_name_the_line(tmp_path, load_fmu):
    path = load_model_sweep(tmp_path, load_fmu)
    text = path.read_text().replace("{uniform: [0.0, 1.0]}", "{uniform: [1.0, 0.0]}").replace("design: sobol",
                                                                                              "design: halton")
    path.write_text(text + "grid:\n  wall.b: [0.1, 0.2]\n")
    with pytest.raises(ScenarioError) as e:
        parse_sweep(path)
    msgs = [str(p) for p in e.value.problems]
    lines = text.splitlines()
    def line_of(s):
        return next(i + 1 for i, ln in enumerate(lines) if s in ln)
    assert any(f":{line_of('wall.a:')}: samples: input 'wall.a': uniform needs [low, high]" in m for m in msgs), msgs
    assert any(f":{line_of('design:')}: samples: design 'halton'" in m for m in msgs), msgs
    assert any("'grid' and 'samples' exclude each other" in m for m in msgs), msgs


def test_sample_values_follow_their_distributions(tmp_path, load_fmu):
    spec = parse_sweep(load_model_sweep(tmp_path, load_fmu, n=1024, seed=3))
    a = np.array([c.values["wall.a"] for c in spec.cases])
    b = np.array([c.values["wall.b"] for c in spec.cases])
    tags = [c.values["wall.tag"] for c in spec.cases]
    # a scrambled Sobol design: every 1/16 stratum of a holds 1024/16 points exactly (a (t, m, s)-net)
    assert np.bincount((a * 16).astype(int), minlength=16).tolist() == [64] * 16
    assert abs(np.mean(b)) < 0.01 and abs(np.std(b) - 0.5) < 0.01
    assert tags.count(0.0) == tags.count(1.0) == 512
    again = parse_sweep(load_model_sweep(tmp_path, load_fmu, n=1024, seed=3))
    assert [c.values for c in again.cases] == [c.values for c in spec.cases]


def _labelled(path, sets: str, extra: str = ""):
    """The load-model sweep with wall.a and wall.b replaced by one labelled input ``ab`` writing ``sets``."""
    text = path.read_text().replace("    wall.a: {uniform: [0.0, 1.0]}\n    wall.b: {normal: [0.0, 0.5]}\n",
                                    "    ab:\n      uniform: [0.0, 1.0]\n      sets:\n" + sets + extra)
    assert "ab:" in text
    path.write_text(text)
    return path


def test_one_input_writes_several_keys_consistently(tmp_path, load_fmu):
    path = _labelled(load_model_sweep(tmp_path, load_fmu, n=16),
                     "        wall.a: value\n        wall.b: {scale: 2.0, offset: -1.0}\n")
    spec = parse_sweep(path)
    for c in spec.cases:
        v = c.sampled["ab"]
        assert c.values["wall.a"] == v and c.values["wall.b"] == 2.0 * v - 1.0 and "ab" not in c.values
    res = run_sweep(path, tmp_path / "out", workers=1, progress=False)
    assert res.ok, [r.error for r in res.rows if r.error]
    rows = _read(tmp_path / "out" / "samples.csv")
    assert list(rows[0])[4:6] == ["ab", "wall.tag"]            # the label is the input's column
    for r in rows:                     # the FMU saw a = v and b = 2 v - 1: its closed-form loads of them
        v = float(r["ab"])
        assert float(r["peak_impact_force_N"]) == pytest.approx(1e6 * max(0.0, v - 0.25), rel=1e-12, abs=1e-6)
        if v > 0.25:
            assert float(r["peak_M_tot_Nm"]) == pytest.approx(1e5 * math.exp(2.0 * v - 1.0), rel=1e-12)


@pytest.mark.parametrize("sets, extra, message", [
    ("        wall.a: value\n", "    wall.a: {uniform: [0.0, 1.0]}\n",
     "samples: 'wall.a' is written by input 'ab' (line {ab}) and by input 'wall.a'"),
    ("        wall.a: {scale: 0.0}\n", "", "samples: input 'ab': sets 'wall.a' must be 'value' or {scale: s"),
    ("        wall.a: twice\n", "", "samples: input 'ab': sets 'wall.a' must be 'value'"),
    ("        a: value\n", "", "samples: input 'ab': sets key 'a' must be component.variable"),
    ("        {}\n", "", "samples: input 'ab': 'sets' must map component.variable keys"),
])
def test_sets_errors_name_the_line(tmp_path, load_fmu, sets, extra, message):
    path = _labelled(load_model_sweep(tmp_path, load_fmu), sets, extra)
    lines = path.read_text().splitlines()
    ab = next(i + 1 for i, ln in enumerate(lines) if ln.strip() == "ab:")
    with pytest.raises(ScenarioError) as e:
        parse_sweep(path)
    msgs = [str(p) for p in e.value.problems]
    assert any(message.replace("{ab}", str(ab)) in m for m in msgs), msgs


@pytest.mark.parametrize("label, spec, message", [
    ("wall.tag", "choice: [0.0, 1.0]\n      sets: {wall.b: value}", "input 'wall.tag' has 'sets', so it is named by a "
     "label without a dot"),
    ("tag", "choice: [0.0, 1.0]\n      sets: {wall.b: {offset: 1.0}}", "a choice input writes its values as they are"),
    ("tag", "choice: [0.0, 1.0]\n      sets: {wall.b: value}", "case 'A' sets 'wall.b', which an input of the "
     "samples writes"),
])
def test_sets_label_rules(tmp_path, load_fmu, label, spec, message):
    path = load_model_sweep(tmp_path, load_fmu, layouts="cases:\n  - {name: A, set: {wall.b: 0.1}}\n")
    path.write_text(path.read_text().replace("    wall.b: {normal: [0.0, 0.5]}\n", "")
                    .replace("    wall.tag: {choice: [0.0, 1.0]}\n", f"    {label}:\n      {spec}\n"))
    with pytest.raises(ScenarioError) as e:
        parse_sweep(path)
    assert any(message in str(m) for m in e.value.problems), [str(m) for m in e.value.problems]
