"""Runs of any length from the command line: streamed results, key figures accumulated on
the way, decimated figures, parquet output, the runaway guard and unit capacities."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from orchestrator.apps.cli import main
from orchestrator.apps.compare import compare_runs
from orchestrator.apps.runner import run_scenario
from orchestrator.apps.scenario import load_scenario
from orchestrator.cosim import RunResult
from orchestrator.cosim import run as engine_run
from orchestrator.rover.key_figures import key_figures

from .runs import short_turn


@pytest.fixture
def fmus_env(fmu_dir, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    return fmu_dir


def _scenario(tmp_path, extra: str = "", duration: float = 2.0):
    f = tmp_path / "s.toml"
    f.write_text(short_turn(duration) + extra)
    return f


def test_a_run_streams_its_samples_and_accumulates_its_key_figures(tmp_path, fmus_env, monkeypatch):
    kept = []
    original = engine_run.Recorder.__init__

    def spy(self, *args, **kwargs):
        original(self, *args, **kwargs)
        kept.append(self)

    monkeypatch.setattr(engine_run.Recorder, "__init__", spy)
    outcome = run_scenario(load_scenario(_scenario(tmp_path)), tmp_path / "out", progress=False)
    assert outcome.status == "ok"
    assert kept and not kept[0].keep_in_memory and kept[0].rows == []  # nothing held in memory
    from_file = key_figures(RunResult.from_csv(tmp_path / "out" / "results.csv"), 6)
    for key, value in from_file.items():
        assert outcome.summary["key_figures"][key] == pytest.approx(value, rel=1e-12, abs=1e-12), key


def test_figures_read_a_long_file_decimated_with_its_peaks(tmp_path):
    t = np.arange(200001) * 0.01
    signal = np.sin(t)
    signal[123457] = 5.0  # one sample peak
    result = RunResult(t, {"a.x": signal, "a.y": -signal})
    result.to_csv(tmp_path / "r.csv")
    back = RunResult.from_file(tmp_path / "r.csv", max_points=20000)
    assert len(back.time) <= 20002
    assert back["a.x"].max() == 5.0 and back["a.y"].min() == -5.0  # the envelope keeps the peak
    assert back.time[0] == 0.0 and back.time[-1] == pytest.approx(t[-1])
    assert np.all(np.diff(back.time) >= 0)
    full = RunResult.from_file(tmp_path / "r.csv")
    assert np.array_equal(full["a.x"], signal)


def test_parquet_output_reads_back_like_the_csv(tmp_path, fmus_env):
    pytest.importorskip("pyarrow")
    assert main(["run", str(_scenario(tmp_path)), "--out", str(tmp_path / "csv"), "--quiet"]) == 0
    parquet_file = _scenario(tmp_path, '\n[record]\nformat = "parquet"\n')
    assert main(["run", str(parquet_file), "--out", str(tmp_path / "pq"), "--quiet"]) == 0
    assert not (tmp_path / "pq" / "results.csv").exists()
    a = RunResult.from_file(tmp_path / "csv" / "results.csv")
    b = RunResult.from_file(tmp_path / "pq" / "results.parquet")
    assert a.names() == b.names() and np.array_equal(a.time, b.time)
    for name in a.names():
        assert np.array_equal(a[name], b[name]), name
    assert "figures in" in compare_runs([tmp_path / "csv", tmp_path / "pq"], tmp_path / "cmp")


def test_the_runaway_guard_refuses_before_the_first_step(tmp_path, fmus_env, monkeypatch, capsys):
    monkeypatch.setattr(engine_run, "MAX_STEPS", 100)
    monkeypatch.setattr("orchestrator.apps.runner.MAX_STEPS", 100)
    f = _scenario(tmp_path)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "run.duration, run.step, run.output_interval: 400 steps (2 s in steps of 0.005 s) exceed the limit of 100" in err
    assert "pass --force" in err and not (tmp_path / "out" / "results.csv").exists()
    assert main(["run", str(f), "--out", str(tmp_path / "forced"), "--quiet", "--force"]) == 0


def test_the_runaway_guard_knows_the_free_disk(tmp_path, fmus_env, monkeypatch, capsys):
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(engine_run.shutil, "disk_usage", lambda _: usage._replace(free=10_000))
    assert main(["run", str(_scenario(tmp_path)), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "42 rows of 150 columns need about 0.000129 GiB in results.csv, the disk has 9.31e-06 GiB free" in err, err
    assert not (tmp_path / "out" / "results.csv").exists()


def test_a_wheel_count_beyond_the_units_capacity(tmp_path, fmus_env, capsys):
    f = _scenario(tmp_path)
    f.write_text(f.read_text().replace("wheels = 6", "wheels = 14"))
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "chassis (Chassis.fmu): has ports for 12 wheels, the rover has 14" in err
    assert "driver (DriverSchedule.fmu): has ports for 12 wheels, the rover has 14" in err


def test_a_failed_run_still_has_its_key_figures(tmp_path, fmus_env):
    f = _scenario(tmp_path, '\n[units.wheel2.parameters]\nsuspension_stiffness = -5e5\nstop_stiffness = 0.0\n', duration=3.0)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 1
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["key_figures"]["duration"] > 0
