"""Checkpoints and resume: a run killed at any instant continues from its last checkpoint and ends
byte-identical to an uninterrupted run; what cannot be checkpointed is refused before the first step."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.apps.cli import main
from orchestrator.cosim import CoSimulationError
from orchestrator.cosim.checkpoints import read_checkpoint
from orchestrator.rover.key_figures import KeyFigures
from orchestrator.rover.run import run_cosimulation

from .runs import SCENARIO_DIR, short_turn
from .third_party.c_wheel import PORT_MAP, build_c_wheel

ROOT = Path(__file__).resolve().parent.parent

# rough_ride for 8 s: terrain unit, suspension controller, speed hold (the driver's integrator), ride
# metrics and key figures accumulated as the run goes, and a parameter event on each side of the kill
RIDE = (SCENARIO_DIR / "rough_ride.toml").read_text().replace("duration = 60.0", "duration = 8.0").replace(
    "output_interval = 0.005 ", "output_interval = 0.01 ").replace("start = 2.0 ", "start = 1.0 ").replace(
    "[run]\n", "[run]\ncheckpoint_interval = 0.5\n") + """
[[events]]
time = 1.5
unit = 2
parameter = "soil.friction_angle"
value = 0.5
[[events]]
time = 6.0
unit = 2
parameter = "soil.friction_angle"
value = 0.6
"""


def _cli(*args: str, env: dict) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "orchestrator.apps.cli", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _checkpoint_time(folder: Path) -> float:
    try:
        return read_checkpoint(folder / "checkpoint.pkl")["execution"].time
    except ValueError:
        return -1.0


@pytest.mark.slow
def test_a_run_killed_with_sigkill_resumes_to_byte_identical_results(tmp_path, fmu_dir):
    scenario = tmp_path / "ride.toml"
    scenario.write_text(RIDE)
    env = {**os.environ, "ROVER_COSIM_FMUS": str(fmu_dir)}
    whole = _cli("run", str(scenario), "--out", str(tmp_path / "whole"), "--quiet", "--no-report", env=env)
    killed_dir = tmp_path / "killed"
    killed = _cli("run", str(scenario), "--out", str(killed_dir), "--quiet", "--no-report", env=env)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and _checkpoint_time(killed_dir) < 3.0 and killed.poll() is None:
        time.sleep(0.05)
    killed.send_signal(signal.SIGKILL)
    killed.communicate(timeout=60)
    assert killed.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    at = _checkpoint_time(killed_dir)
    assert 3.0 <= at < 8.0
    assert json.loads((killed_dir / "summary.json").read_text())["status"] == "running"
    resumed = _cli("run", "--resume", str(killed_dir), "--quiet", "--no-report", env=env)
    out, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    assert f"from t = {at:g} s" in out
    _, err = whole.communicate(timeout=600)
    assert whole.returncode == 0, err
    assert (killed_dir / "results.csv").read_bytes() == (tmp_path / "whole" / "results.csv").read_bytes()
    first, second = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("whole", "killed"))
    assert second["status"] == "ok" and second["resumed_at"] == at
    assert first["key_figures"] == second["key_figures"]  # accumulated as the run went, across the kill
    assert not (killed_dir / "checkpoint.pkl").exists()  # complete: nothing left to resume


def test_resume_in_process_with_an_isolated_unit(tmp_path, fmu_dir):
    """An interrupted run (here: a failure raised after 1.3 s) continues from its checkpoint at 1 s;
    the isolated wheel's state travels through its child process."""
    from orchestrator.apps.scenario import load_scenario

    f = tmp_path / "s.toml"
    f.write_text(short_turn(3.0) + "\n[units.wheel4]\nisolate = true\n")
    scenario = load_scenario(f)
    system = scenario.system(fmu_dir)
    inputs = scenario.inputs(system.rover)
    whole, part, checkpoint = tmp_path / "whole.csv", tmp_path / "part.csv", tmp_path / "checkpoint.pkl"
    figures = KeyFigures(6)
    run_cosimulation(system, inputs, stop_time=3.0, output_interval=0.05, output_path=whole, keep_in_memory=False, consumers=[figures])

    def fail(t: float) -> None:
        if t > 1.3:
            raise RuntimeError("stopped from outside")

    with pytest.raises(CoSimulationError, match="stopped from outside"):
        run_cosimulation(system, inputs, stop_time=3.0, output_interval=0.05, output_path=part, keep_in_memory=False,
                         consumers=[KeyFigures(6)], checkpoint_interval=0.5, checkpoint_path=checkpoint, on_step=fail)
    data = read_checkpoint(checkpoint)
    assert data["execution"].time == pytest.approx(1.0)
    resumed_figures = KeyFigures(6)
    done = run_cosimulation(system, inputs, stop_time=3.0, output_interval=0.05, output_path=part, keep_in_memory=False,
                            consumers=[resumed_figures], checkpoint_interval=0.5, checkpoint_path=checkpoint, resume=data)
    assert done.metadata["resumed_at"] == pytest.approx(1.0)
    assert part.read_bytes() == whole.read_bytes()
    assert resumed_figures.figures() == figures.figures()


def _one_line_error(capsys, *args: str) -> str:
    assert main(list(args)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_what_cannot_be_checkpointed_or_resumed_is_refused(tmp_path, fmu_dir, capsys, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    f = tmp_path / "s.toml"
    f.write_text(short_turn(2.0))
    out = tmp_path / "out"
    err = _one_line_error(capsys, "run", str(f), "--out", str(out), "--step-control", "adaptive", "--checkpoint-every", "0.00715")
    assert "--checkpoint-every: expected a positive multiple of the min_step (0.0001 s), got 0.00715" in err
    err = _one_line_error(capsys, "run", str(f), "--out", str(out), "--step-control", "fixed", "--checkpoint-every", "0.0071")
    assert "--checkpoint-every: expected a positive multiple of the step (0.005 s), got 0.0071" in err
    parquet = tmp_path / "p.toml"
    parquet.write_text(short_turn(2.0).replace("[run]\n", "[run]\ncheckpoint_interval = 1.0\n") + '\n[record]\nformat = "parquet"\n')
    assert "record.format: a run with checkpoints" in _one_line_error(capsys, "run", str(parquet), "--out", str(out))
    # a unit that cannot serialize its state (the C wheel declares no FMU state): named before the first step
    c_wheel = build_c_wheel(tmp_path / "c")
    port_map = "{ " + ", ".join(f'"{k}" = "{v}"' for k, v in PORT_MAP.items()) + " }"
    foreign = tmp_path / "foreign.toml"
    foreign.write_text(short_turn(2.0) + f'\n[units.wheel3]\nfmu = "{c_wheel}"\nport_map = {port_map}\n')
    err = _one_line_error(capsys, "run", str(foreign), "--out", str(out), "--checkpoint-every", "1.0")
    assert "checkpoint_interval: wheel3 (CWheel.fmu): cannot serialize its state (canSerializeFMUstate is false)" in err
    assert not (out / "results.csv").exists()
    # resume: no checkpoint there, a scenario given as well, an FMU changed since
    assert "no checkpoint there" in _one_line_error(capsys, "run", "--resume", str(tmp_path / "nowhere"))
    assert "--resume continues a run as it was started: drop a scenario" in _one_line_error(capsys, "run", str(f), "--resume", str(out))
    (out / "checkpoint.pkl").parent.mkdir(parents=True, exist_ok=True)
    (out / "checkpoint.pkl").write_bytes(b"not a pickle")
    assert "not a readable checkpoint" in _one_line_error(capsys, "run", "--resume", str(out))


def test_resume_refuses_a_changed_fmu_or_a_cut_results_file(tmp_path, fmu_dir, capsys, monkeypatch):
    import shutil

    from orchestrator.apps.scenario import load_scenario

    fmus = tmp_path / "fmus"
    shutil.copytree(fmu_dir, fmus)
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmus))
    f = tmp_path / "s.toml"
    f.write_text(short_turn(2.0).replace("[run]\n", "[run]\ncheckpoint_interval = 0.5\n"))
    scenario = load_scenario(f)
    system = scenario.system(fmus)
    out = tmp_path / "out"
    out.mkdir()

    def fail(t: float) -> None:
        if t > 1.2:
            raise RuntimeError("stopped")

    with pytest.raises(CoSimulationError):
        run_cosimulation(system, scenario.inputs(system.rover), stop_time=2.0, output_interval=0.05, output_path=out / "results.csv",
                         checkpoint_interval=0.5, checkpoint_path=out / "checkpoint.pkl", on_step=fail, step_control=scenario.step_control,
                         checkpoint_data={"scenario": scenario, "fmu_dir": str(fmus), "force": False})
    results = (out / "results.csv").read_bytes()
    (out / "results.csv").write_bytes(results[:200])
    assert "the file was cut or replaced" in _one_line_error(capsys, "run", "--resume", str(out))
    (out / "results.csv").write_bytes(results)
    chassis = fmus / "Chassis.fmu"
    chassis.write_bytes(chassis.read_bytes() + b"\0")  # same FMU to a zip reader, other content
    assert "chassis: " in _one_line_error(capsys, "run", "--resume", str(out))
    assert (out / "results.csv").read_bytes() == results  # a refused resume changes nothing
