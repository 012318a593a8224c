import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator.apps.cli import main
from orchestrator.apps.runner import run_scenario
from orchestrator.apps.scenario import load_scenario
from orchestrator.cosim.results import RunResult
from orchestrator.rover.maneuvers import thesis_maneuver

from .runs import SCENARIO_DIR, SCENARIO_FILES, short_turn

SHORT = short_turn(2.0)


@pytest.mark.parametrize("name", sorted(SCENARIO_FILES))
@pytest.mark.parametrize("n", [6, 8])
def test_scenario_files_give_the_thesis_maneuvers(name, n):
    scenario = load_scenario(SCENARIO_DIR / SCENARIO_FILES[name], n_wheels=n)
    rover = scenario.rover()
    maneuver = thesis_maneuver(name, rover)
    assert scenario.initial_speed == pytest.approx(maneuver.initial_speed)
    assert scenario.duration == maneuver.duration
    inputs = scenario.inputs(rover)
    for t in np.arange(0.0, 30.0, 0.25):
        got, want = inputs.at(t), maneuver.inputs.at(t)
        assert got[0] == pytest.approx(want[0]) and got[1] == pytest.approx(want[1]), t


def test_wheels_option_re_derives_the_configuration():
    scenario = load_scenario(SCENARIO_DIR / "front_steer.toml", n_wheels=8)
    rover = scenario.rover()
    assert rover.n_wheels == 8
    assert round(rover.wheels[0].suspension_stiffness) == 28424
    assert round(rover.minimum_torque(), 1) == 192.8
    assert scenario.inputs(rover).at(5.0)[1] == pytest.approx([np.radians(5)] * 2 + [0.0] * 6)


def test_double_steer_and_drive_modes(tmp_path):
    rover_scenario = load_scenario(SCENARIO_DIR / "double_steer.toml")
    _, steer, _ = rover_scenario.inputs(rover_scenario.rover()).at(5.0)
    assert steer == pytest.approx([np.radians(5)] * 2 + [0.0, 0.0] + [-np.radians(5)] * 2)
    f = tmp_path / "rwd.toml"
    f.write_text(SHORT.replace("initial_speed_kmh = 10.0", 'initial_speed_kmh = 10.0\ndrive = "RWD"'))
    s = load_scenario(f)
    torque, _, _ = s.inputs(s.rover()).at(1.0)
    assert torque[:4] == [0.0] * 4 and torque[4] == torque[5] > 0


def test_run_writes_results_summary_and_figures(fmu_dir, tmp_path):
    f = tmp_path / "short.toml"
    f.write_text(SHORT)
    outcome = run_scenario(load_scenario(f), tmp_path / "out", fmu_dir=fmu_dir, progress=False)
    assert outcome.status == "ok"
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["reason"] is None
    assert summary["step_size"] == 0.005 and summary["stop_time"] == 2.0
    assert summary["wall_time_s"] > 0 and summary["real_time_factor"] > 0
    assert set(summary["fmus"]) == {"chassis", *(f"wheel{i}" for i in range(1, 7)), "driver"}  # the driver schedule runs as a unit too
    assert all(len(v["sha256"]) == 64 for v in summary["fmus"].values())
    assert {"rover-cosim", "fmpy", "pythonfmu", "numpy"} <= set(summary["versions"])
    figures = summary["key_figures"]
    assert figures["distance_travelled"] == pytest.approx(2.0 * 10 / 3.6, rel=0.05)
    assert figures["final_heading_deg"] > 0 and figures["peak_yaw_rate_deg_s"] > 0
    assert 0 < figures["min_wheel_load"] < figures["max_wheel_load"]
    result = RunResult.from_csv(out / "results.csv")
    assert len(result.time) == 41 and result.time[0] == 0.0
    assert np.array_equal(result["chassis.X"], outcome.result["chassis.X"])
    assert {p.stem for p in (out / "figures").glob("*.png")} == {"trajectory", "velocity", "wheel_load", "slip"}


@pytest.mark.parametrize("figures, expected", [
    ("all", {"trajectory", "velocity", "acceleration", "pitch", "roll", "yaw", "wheel_load", "sinkage", "Fx_wheel", "Fy_wheel", "slip",
             "slip_angle", "traction", "omega", "inputs", "step_size"}),
    ("none", set()),
])
def test_run_draws_every_figure_or_none_when_asked(fmu_dir, tmp_path, figures, expected):
    f = tmp_path / "short.toml"
    f.write_text(SHORT)
    outcome = run_scenario(load_scenario(f), tmp_path / "out", fmu_dir=fmu_dir, progress=False, figures=figures)
    assert outcome.status == "ok" and (tmp_path / "out" / "results.csv").is_file()
    assert {p.stem for p in (tmp_path / "out" / "figures").glob("*.png")} == expected


def test_a_rerun_into_the_same_folder_leaves_no_figure_of_the_earlier_run(fmu_dir, tmp_path):
    f = tmp_path / "short.toml"
    f.write_text(SHORT)
    for figures in ("all", "key"):
        assert run_scenario(load_scenario(f), tmp_path / "out", fmu_dir=fmu_dir, progress=False, figures=figures).status == "ok"
    assert {p.stem for p in (tmp_path / "out" / "figures").glob("*.png")} == {"trajectory", "velocity", "wheel_load", "slip"}


def test_an_unknown_figure_choice_is_refused_before_the_run(tmp_path):
    f = tmp_path / "short.toml"
    f.write_text(SHORT)
    with pytest.raises(ValueError, match="figures: expected one of key, all, none, got 'some'"):
        run_scenario(load_scenario(f), tmp_path / "out", progress=False, figures="some")
    assert not (tmp_path / "out").exists()


def test_reference_option(tmp_path):
    f = tmp_path / "short.toml"
    f.write_text(SHORT)
    outcome = run_scenario(load_scenario(f), tmp_path / "ref", reference=True, progress=False, figures="none")
    assert outcome.summary["solver"] == "reference" and outcome.status == "ok"
    assert RunResult.from_csv(tmp_path / "ref" / "results.csv").time[-1] == pytest.approx(2.0)


def test_compare_overlays_runs(fmu_dir, tmp_path, capsys):
    f = tmp_path / "short.toml"
    f.write_text(SHORT)
    for n in (6, 8):
        run_scenario(load_scenario(f, n_wheels=n), tmp_path / f"r{n}", fmu_dir=fmu_dir, progress=False, figures="none")
    assert main(["compare", str(tmp_path / "r6"), str(tmp_path / "r8"), "--out", str(tmp_path / "cmp")]) == 0
    table = capsys.readouterr().out
    assert "short_turn (6 wheels)" in table and "short_turn (8 wheels)" in table and "distance_travelled" in table
    assert (tmp_path / "cmp" / "wheel_load.png").is_file() and (tmp_path / "cmp" / "trajectory.png").is_file()


def test_static_table_scenario(tmp_path, capsys):
    outcome = run_scenario(load_scenario(SCENARIO_DIR / "static_table.toml"), tmp_path / "static")
    rows = outcome.summary["table"]
    assert [(r["n_wheels"], round(r["minimum_torque"], 1), round(r["sinkage"] * 1e3, 1)) for r in rows] == [
        (4, 332.3, 40.4), (6, 238.4, 31.7), (8, 192.8, 27.0)]
    assert (tmp_path / "static" / "static.csv").is_file()


def test_cli_run_end_to_end(fmu_dir, tmp_path):
    f = tmp_path / "short.toml"
    f.write_text(SHORT)
    env = {"ROVER_COSIM_FMUS": str(fmu_dir), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(f), "--out", str(tmp_path / "cli"), "--quiet"],
                          capture_output=True, text=True, env=env, cwd=Path(__file__).resolve().parent.parent, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "short_turn: ok" in done.stdout and "real-time factor" in done.stdout
    assert (tmp_path / "cli" / "summary.json").is_file()
