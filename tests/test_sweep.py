"""Sweeps: spec validation, determinism, equality with single runs, resume, failures, Dask."""
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from railslip.engine import METRICS
from railslip.simulation import simulate
from railslip.sweep import SpecError, StoreError, parse_spec, run_sweep

RTOL = 1e-9

SMALL = """
name = "test"
seed = 5
runs = 4
[base]
preset = "paper-section7"
[base.run]
initial_speed_kmh = 30.0
[[grid]]
parameter = "preset_options.controller"
values = ["pi", "asmc"]
[[monte_carlo]]
parameter = "vehicle.mass"
distribution = "uniform"
low = 3200.0
high = 3800.0
[[monte_carlo]]
parameter = "actuator.dead_time"
distribution = "uniform"
low = 0.1
high = 0.2
[[monte_carlo]]
parameter = "rail.levels.dry"
distribution = "normal"
mean = 0.2968
std = 0.02
low = 0.25
"""

METRIC_COLS = [m for m in METRICS if m != "status"]


def _frame_equal(a, b):
    a = a.sort_values("run").reset_index(drop=True)
    b = b.sort_values("run").reset_index(drop=True)
    assert list(a.columns) == list(b.columns)
    assert a["run"].tolist() == b["run"].tolist()
    assert a["status"].tolist() == b["status"].tolist()
    for c in METRIC_COLS:
        np.testing.assert_allclose(b[c].to_numpy(float), a[c].to_numpy(float), rtol=RTOL,
                                   atol=0, equal_nan=True, err_msg=c)


@pytest.fixture(scope="module")
def plan():
    return parse_spec(SMALL, "small.toml")


@pytest.fixture(scope="module")
def reference(plan, tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "ref.parquet"
    return run_sweep(plan, str(out), workers=2, chunk_size=3).results


# ------------------------------------------------------------------ spec
@pytest.mark.parametrize("text, field", [
    ("[base]\npreset='paper-section7'\n[[grid]]\nparameter='vehicle.mass'\nvalues=[-1.0]",
     "grid[0].values[0]"),
    ("[base]\npreset='paper-section7'\n[[grid]]\nparameter='vehicle.mas'\nvalues=[1.0]",
     "vehicle.mas"),
    ("[base]\npreset='paper-section7'\n[[monte_carlo]]\nparameter='run.initial_speed_kmh'\n"
     "distribution='uniform'\nlow=10.0\nhigh=900.0", "monte_carlo[0].high"),
    ("[base]\npreset='paper-section7'\n[[monte_carlo]]\nparameter='vehicle.mass'\n"
     "distribution='uniform'\nlow=10.0", "high"),
    ("[base]\npreset='paper-section7'\n[[grid]]\nparameter='events[3].mass'\nvalues=[1.0]",
     "events[3]"),
    ("[base]\npreset='paper-section7'\nruns=0", "runs"),
    ("[base]\npreset='nope'", "preset"),
    ("base = 1", "base"),
    ("[base]\npreset='paper-section7'\nbogus=1", "bogus"),
    ("[base]\npreset='paper-section7'\n[[grid]]\nparameter='controller.kp'\nvalues=[1.0]",
     "controller.kp"),  # the preset's default controller is the ASMC: kp is not its gain
])
def test_spec_errors_name_the_field(text, field):
    with pytest.raises(SpecError) as exc:
        parse_spec(text, "s.toml")
    assert field in str(exc.value)


def test_paths_reach_preset_sections(plan):
    p = parse_spec("""
        [base]
        preset = "paper-section7"
        preset_options = { controller = "pi", design_model = "beam" }
        [[grid]]
        parameter = "controller.kp"
        values = [500.0]
        [[grid]]
        parameter = "controller.reference_slip.wet"
        values = [0.07]
        [[grid]]
        parameter = "events[0].time"
        values = [12.5]
        [[grid]]
        parameter = "rail.levels.wet"
        values = [0.11]
        [[grid]]
        parameter = "actuator.dead_time"
        values = [0.1234]
        """)
    sc, values = p.scenario(p.run(0).values)
    assert sc.controller.kp == 500.0 and sc.controller.name == "pi"
    assert sc.reference_slips()["wet"] == 0.07
    assert sc.events[0].time == 12.5 and sc.events[0].mass == 5276.0
    assert sc.rail_levels == {"dry": pytest.approx(0.2968), "wet": 0.11}
    assert values["actuator.dead_time"] == pytest.approx(0.123, abs=1e-12)  # snapped to dt
    assert sc.actuator.dead_time == pytest.approx(0.123, abs=1e-12)


def test_runs_depend_only_on_seed_and_index(plan):
    again = parse_spec(SMALL)
    for i in (0, 3, 5, 7):
        assert plan.run(i).values == again.run(i).values
    # common random numbers: sample j is the same at every grid point
    a, b = plan.run(1).values, plan.run(5).values
    assert a["vehicle.mass"] == b["vehicle.mass"] and a["run.seed"] == b["run.seed"]
    assert a["preset_options.controller"] != b["preset_options.controller"]
    assert len({plan.run(j).values["run.seed"] for j in range(4)}) == 4
    other = parse_spec(SMALL.replace("seed = 5", "seed = 6"))
    assert other.run(0).values["vehicle.mass"] != plan.run(0).values["vehicle.mass"]
    assert other.fingerprint != plan.fingerprint


# ------------------------------------------------------------------ results
def test_rows_equal_single_runs(plan, reference):
    assert len(reference) == plan.total == 8
    assert reference["run"].is_unique
    assert (reference["status"] == "ok").all()
    for i in (0, 2, 4, 7):
        row = reference.loc[reference["run"] == i].iloc[0]
        sc, values = plan.scenario(plan.run(i).values)
        single = simulate(sc, record=False).metrics
        for m in METRIC_COLS:
            np.testing.assert_allclose(float(row[m]), float(single[m]), rtol=RTOL, atol=0)
        assert row["vehicle.mass"] == values["vehicle.mass"]
        assert row["run.seed"] == sc.seed


def test_independent_of_workers_and_chunking(plan, reference, tmp_path):
    res = run_sweep(plan, str(tmp_path / "b.parquet"), workers=1, chunk_size=5).results
    _frame_equal(reference, res)


def test_resume_after_interruption(plan, reference, tmp_path):
    out = str(tmp_path / "r.parquet")
    seen = []

    def interrupt(df):
        seen.append(len(df))
        if len(seen) == 2:
            raise KeyboardInterrupt  # as Ctrl-C after two chunks were stored

    with pytest.raises(KeyboardInterrupt):
        run_sweep(plan, out, workers=2, chunk_size=2, on_chunk=interrupt)
    assert not os.path.exists(out)
    parts = [f for f in os.listdir(out + ".parts") if f.endswith(".parquet")]
    assert len(parts) == 2
    computed = []
    outcome = run_sweep(plan, out, workers=2, chunk_size=2,
                        on_chunk=lambda df: computed.extend(df["run"]))
    assert outcome.skipped == 4 and outcome.computed == 4
    assert sorted(computed) == sorted(set(range(8)) - set(range(4)))  # only the missing
    res = pd.read_parquet(out)
    assert len(res) == 8 and res["run"].is_unique
    _frame_equal(reference, res)
    assert not os.path.exists(out + ".parts")
    # run again when complete: nothing computed, same file
    again = run_sweep(plan, out, workers=2)
    assert again.computed == 0 and again.skipped == 8
    # another spec refuses to mix results
    with pytest.raises(StoreError):
        run_sweep(parse_spec(SMALL.replace("runs = 4", "runs = 3")), out)


FAILING = """
seed = 1
[base]
preset = "paper-section7"
[base.rail]
levels = { dry = 1e-6, wet = 1e-6 }
[base.run]
max_time = 800.0
dt = 0.002
[[grid]]
parameter = "vehicle.viscous_growth"
values = [0.01, 1.0]
[[grid]]
parameter = "run.stop_speed_kmh"
values = [5.0, 99.0]
[[grid]]
parameter = "run.initial_speed_kmh"
values = [100.0, 50.0]
"""


def test_failed_runs_are_recorded(tmp_path):
    # B(t) = B0 exp(t) overflows at t ~ 710 s on a frictionless rail -> NaN state;
    # with slow heating the train coasts until max_time; stop speed 99 km/h above an
    # initial 50 km/h cannot be built. None of them stops the sweep.
    plan = parse_spec(FAILING, "failing.toml")
    res = run_sweep(plan, str(tmp_path / "f.parquet"), workers=2).results
    assert len(res) == 8
    by = {(r["vehicle.viscous_growth"], r["run.stop_speed_kmh"], r["run.initial_speed_kmh"]): r
          for _, r in res.iterrows()}
    nan_run = by[(1.0, 5.0, 100.0)]
    assert nan_run["status"] == "nonfinite" and "NaN" in nan_run["error"]
    assert 700 < nan_run["end_time_s"] < 720
    timeout = by[(0.01, 5.0, 100.0)]
    assert timeout["status"] == "timeout" and "max_time" in timeout["error"]
    assert timeout["end_time_s"] == pytest.approx(800.0)
    invalid = by[(0.01, 99.0, 50.0)]
    assert invalid["status"] == "invalid" and "stop_speed" in invalid["error"]
    assert np.isnan(invalid["braking_distance_m"])
    assert by[(0.01, 99.0, 100.0)]["status"] in ("ok", "timeout")


# ------------------------------------------------------------------ Dask
def test_dask_local_cluster_equals_local(plan, reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  silence_logs=40) as cluster:
        res = run_sweep(plan, str(tmp_path / "d.parquet"), scheduler=cluster.scheduler_address,
                        chunk_size=3).results
    _frame_equal(reference, res)


# ------------------------------------------------------------------ CLI
def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "railslip.cli", *args], capture_output=True,
                          text=True, cwd=cwd)


def test_cli_sweep_writes_results_summary_and_figures(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL.replace("runs = 4", "runs = 2").replace(
        'parameter = "preset_options.controller"\nvalues = ["pi", "asmc"]',
        'parameter = "preset_options.controller"\nvalues = ["pi", "asmc"]\n[[grid]]\n'
        'parameter = "run.initial_speed_kmh"\nvalues = [25.0, 30.0]'))
    res = _cli("sweep", str(spec), "--out", "o/r.parquet", "--workers", "2", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    df = pd.read_parquet(tmp_path / "o" / "r.parquet")
    assert len(df) == 8 and {"vehicle.mass", "status", "error", "braking_distance_m"} <= set(df)
    summary = pd.read_csv(tmp_path / "o" / "r.summary.csv")
    assert set(summary.columns) >= {"group", "metric", "mean", "p5", "p50", "p95"}
    assert summary["group"].nunique() == 4
    dist = summary[summary["metric"] == "braking_distance_m"].set_index("group")
    for g, sub in df.groupby("group"):
        assert dist.loc[g, "mean"] == pytest.approx(sub["braking_distance_m"].mean(), rel=1e-5)
    assert (tmp_path / "o" / "r-figures" / "distributions.png").stat().st_size > 10_000
    assert (tmp_path / "o" / "r-figures" / "heatmap.png").exists()
    assert "p95" in res.stdout and "braking_distance_m" in res.stdout


def test_cli_bad_spec_exits_2_and_writes_nothing(tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text("runs = 3\n[base]\npreset = 'paper-section7'\n[[monte_carlo]]\n"
                    "parameter = 'vehicle.mass'\ndistribution = 'uniform'\nlow = 1.0\n"
                    "high = 2e7\n")
    res = _cli("sweep", str(spec), "--out", "o/r.parquet", cwd=tmp_path)
    assert res.returncode == 2
    assert res.stderr.startswith("error: ") and "monte_carlo[0].high" in res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_cli_resume_after_kill(tmp_path):
    """Kill a running sweep; the same command finishes it without duplicates."""
    import signal
    import time

    spec = tmp_path / "s.toml"
    spec.write_text(SMALL.replace("runs = 4", "runs = 60"))
    cmd = [sys.executable, "-m", "railslip.cli", "sweep", str(spec), "--out", "r.parquet",
           "--chunk-size", "8", "--quiet", "--no-plots"]
    proc = subprocess.Popen(cmd, cwd=tmp_path)
    parts = tmp_path / "r.parquet.parts"
    deadline = time.time() + 120
    while time.time() < deadline:
        if parts.exists() and len(list(parts.glob("part-*.parquet"))) >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    stored = len(list(parts.glob("part-*.parquet")))
    assert stored >= 2 and not (tmp_path / "r.parquet").exists()
    res = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    df = pd.read_parquet(tmp_path / "r.parquet")
    assert len(df) == 120 and df["run"].is_unique
