"""Faults during a run: the run stops with a message naming unit, variable and time,
keeps its results up to the last good step, and marks its summary as failed."""

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from orchestrator import fmi
from orchestrator.apps.cli import main
from orchestrator.apps.runner import run_scenario
from orchestrator.apps.scenario import load_scenario
from orchestrator.cosim import CoSimulationError
from orchestrator.cosim.results import RunResult
from orchestrator.rover.run import run_cosimulation

from .runs import SCENARIO_DIR, short_turn
from .third_party.c_wheel import PORT_MAP, build_c_wheel

# fixed steps: a unit failing from t = 1 s fails on the step that starts there
SHORT = short_turn(3.0).replace("[run]\n", '[run]\nstep_control = "fixed"\n')


def _port_map_toml() -> str:
    return "{ " + ", ".join(f'"{k}" = "{v}"' for k, v in PORT_MAP.items()) + " }"


def _run(tmp_path, text: str, fmu_dir) -> tuple[int, dict, RunResult]:
    f = tmp_path / "s.toml"
    f.write_text(text)
    out = tmp_path / "out"
    code = main(["run", str(f), "--out", str(out), "--quiet"])
    summary = json.loads((out / "summary.json").read_text())
    return code, summary, RunResult.from_csv(out / "results.csv")


def _csv_is_complete(path: Path) -> None:
    lines = path.read_text().splitlines()
    width = len(lines[0].split(","))
    assert all(len(line.split(",")) == width for line in lines[1:])


@pytest.fixture
def fmus_env(fmu_dir, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    return fmu_dir


@pytest.mark.parametrize("status, label", [("fmi2Error", "Error"), ("fmi2Discard", "Discard"), ("fmi2Fatal", "Fatal")])
def test_a_unit_returning_an_error_status(tmp_path, fmus_env, status, label):
    faulty = build_c_wheel(tmp_path / "c", model_identifier="Faulty", defines={"FAULT_ON_STEP": "1.0", "FAULT_STATUS": status})
    text = SHORT + f'\n[units.wheel3]\nfmu = "{faulty}"\nport_map = {_port_map_toml()}\n'
    code, summary, result = _run(tmp_path, text, fmus_env)
    assert code == 1
    assert summary["status"] == "failed" and summary["reason"] == f"wheel3: fmi2DoStep returned {label} at t = 1 s"
    assert result.time[-1] == pytest.approx(1.0) and len(result.time) == 21  # every recorded step up to the failing one
    assert summary["recorded_until"] == pytest.approx(1.0)
    _csv_is_complete(tmp_path / "out" / "results.csv")
    assert (tmp_path / "out" / "figures" / "trajectory.png").is_file()


def _record_frees(monkeypatch, cls) -> list:
    """The instances of ``cls`` freed from now on, in order (each still freed as before)."""
    freed = []
    original = cls.terminate_and_free

    def recording(self):
        freed.append(self)
        return original(self)

    monkeypatch.setattr(cls, "terminate_and_free", recording)
    return freed


def test_every_instance_is_freed_after_a_failure(tmp_path, fmu_dir, monkeypatch):
    faulty = build_c_wheel(tmp_path / "c", model_identifier="Faulty", defines={"FAULT_ON_STEP": "0.5", "FAULT_STATUS": "fmi2Error"})
    f = tmp_path / "s.toml"
    f.write_text(SHORT + f'\n[units.wheel2]\nfmu = "{faulty}"\nport_map = {_port_map_toml()}\n')
    scenario = load_scenario(f)
    system = scenario.system(fmu_dir)
    freed = _record_frees(monkeypatch, fmi.inprocess.Fmi2Instance)
    with pytest.raises(CoSimulationError):
        run_cosimulation(system, scenario.inputs(system.rover), stop_time=3.0)
    assert sorted(i.name for i in freed) == sorted(["chassis", *(f"wheel{i}" for i in range(1, 7)), "driver"])


def test_an_exception_inside_a_python_unit(tmp_path, fmus_env):
    code, summary, result = _run(tmp_path, SHORT + '\n[units.wheel2.parameters]\n"soil.shear_modulus" = 0.0\n', fmus_env)
    assert code == 1 and summary["status"] == "failed"
    # every output of the unit is NaN: the first one checked is named (the forces or their law)
    assert re.match(r"wheel2: (Fz|law\.\w+) = nan at t = 0 s: not a finite number \(the unit reported: wheel2: fmi2GetReal failed: ",
                    summary["reason"]), summary["reason"]
    assert "ZeroDivisionError: float division by zero" in summary["reason"]
    assert len(result.time) == 0


def test_a_nan_producing_parameter_set(tmp_path, fmus_env):
    code, summary, _ = _run(tmp_path, SHORT + "\n[units.wheel4.parameters]\nsprung_load = 1e308\n", fmus_env)
    assert code == 1 and re.fullmatch(r"wheel4: (Fz|law\.\w+) = nan at t = 0 s: not a finite number", summary["reason"]), summary["reason"]


def test_a_diverging_run(tmp_path, fmus_env):
    # a negative suspension stiffness: the unsprung mass runs away within a fraction of a second (no stops to catch it)
    code, summary, result = _run(tmp_path, SHORT + "\n[units.wheel5.parameters]\nsuspension_stiffness = -1.0e7\nradial_stiffness = 0.0\n"
                                 "stop_stiffness = 0.0\n", fmus_env)
    assert code == 1 and summary["status"] == "failed"
    assert summary["reason"].startswith("wheel5: Fz = ") and "beyond the physical bound 1e+08: the run diverges" in summary["reason"]
    assert 0 < len(result.time) < 61 and np.all(np.isfinite(result["chassis.X"]))


def test_an_interrupt_keeps_the_results(fmu_dir):
    scenario = load_scenario(SCENARIO_DIR / "front_steer.toml")
    system = scenario.system(fmu_dir)

    def interrupt(t: float) -> None:
        if t >= 0.5:
            raise KeyboardInterrupt

    with pytest.raises(CoSimulationError, match="interrupted") as info:
        run_cosimulation(system, scenario.inputs(system.rover), stop_time=30.0, on_step=interrupt)
    assert info.value.result.time[-1] == pytest.approx(0.5)


def test_ctrl_c_on_the_command_line(tmp_path, fmu_dir):
    out = tmp_path / "out"
    env = {"ROVER_COSIM_FMUS": str(fmu_dir), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.apps.cli", "run", str(SCENARIO_DIR / "front_steer.toml"), "--out", str(out), "--quiet",
                             "--step-control", "fixed"],  # long enough to be interrupted
                            cwd=Path(__file__).resolve().parent.parent, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not ((out / "results.csv").is_file() and (out / "results.csv").stat().st_size > 50_000):
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["reason"] == "interrupted"
    result = RunResult.from_csv(out / "results.csv")
    assert 0.0 < result.time[-1] < 30.0
    _csv_is_complete(out / "results.csv")


def test_the_same_scenario_twice_gives_byte_identical_results(tmp_path, fmu_dir):
    f = tmp_path / "s.toml"
    f.write_text(SHORT)
    for name in ("a", "b"):
        run_scenario(load_scenario(f), tmp_path / name, fmu_dir=fmu_dir, progress=False, figures="none")
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()


@pytest.mark.parametrize("fault, signal_name", [("FAULT_CRASH", "SIGABRT"), ("FAULT_SEGV", "SIGSEGV")])
def test_a_crashing_compiled_unit_under_isolation_fails_the_run_and_keeps_the_results(tmp_path, fmus_env, fault, signal_name):
    """An aborting or segfaulting C unit with ``isolate = true``: the master survives, the run fails
    with exit code 1, its results up to the last good step, the summary naming the unit and the signal."""
    crashing = build_c_wheel(tmp_path / "c", model_identifier="Crashing", defines={"FAULT_ON_STEP": "1.0", fault: "1"})
    text = SHORT + f'\n[units.wheel3]\nfmu = "{crashing}"\nisolate = true\nport_map = {_port_map_toml()}\n'
    code, summary, result = _run(tmp_path, text, fmus_env)
    assert code == 1
    assert summary["status"] == "failed" and summary["failed_unit"] == "wheel3" and summary["failed_call"] == "fmi2DoStep"
    assert summary["reason"].startswith(f"wheel3: fmi2DoStep returned Fatal at t = 1 s: the unit's process (isolate = true) killed by {signal_name}")
    assert result.time[-1] == pytest.approx(1.0) and len(result.time) == 21  # every exchange up to the crashing step
    _csv_is_complete(tmp_path / "out" / "results.csv")


def test_an_isolated_unit_gives_the_results_of_the_same_unit_in_process(tmp_path, fmu_dir):
    """Isolation changes where a unit runs, not what it computes: every signal bit-identical,
    with the project's Python units (wheel 2, the driver's schedule switch inside the window) and a C unit."""
    c_wheel = build_c_wheel(tmp_path / "c")
    base = SHORT + f'\n[units.wheel5]\nfmu = "{c_wheel}"\nport_map = {_port_map_toml()}\n'
    isolated = base.replace("port_map =", "isolate = true\nport_map =") + "\n[units.wheel2]\nisolate = true\n"
    results = []
    for name, text in (("inline", base), ("isolated", isolated)):
        f = tmp_path / f"{name}.toml"
        f.write_text(text)
        scenario = load_scenario(f)
        system = scenario.system(fmu_dir)
        assert [w.isolate for w in system.wheels][1:5] == ([False] * 4 if name == "inline" else [True, False, False, True])
        results.append(run_cosimulation(system, scenario.inputs(system.rover), stop_time=scenario.duration))
    inline, isolated_run = results
    assert inline.names() == isolated_run.names()
    for n in inline.names():
        assert np.array_equal(inline[n], isolated_run[n]), n


def test_an_isolated_unit_whose_step_fails_reports_it_like_one_in_process(tmp_path, fmus_env):
    faulty = build_c_wheel(tmp_path / "c", model_identifier="Faulty", defines={"FAULT_ON_STEP": "1.0", "FAULT_STATUS": "fmi2Error"})
    text = SHORT + f'\n[units.wheel3]\nfmu = "{faulty}"\nisolate = true\nport_map = {_port_map_toml()}\n'
    code, summary, result = _run(tmp_path, text, fmus_env)
    assert code == 1 and summary["reason"] == "wheel3: fmi2DoStep returned Error at t = 1 s"
    assert len(result.time) == 21


def test_after_an_isolated_unit_crashes_every_instance_is_freed_and_its_process_reaped(tmp_path, fmu_dir, monkeypatch):
    from orchestrator.fmi import isolated

    crashing = build_c_wheel(tmp_path / "c", model_identifier="Crashing", defines={"FAULT_ON_STEP": "0.5", "FAULT_SEGV": "1"})
    f = tmp_path / "s.toml"
    f.write_text(SHORT + f'\n[units.wheel2]\nfmu = "{crashing}"\nisolate = true\nport_map = {_port_map_toml()}\n')
    scenario = load_scenario(f)
    system = scenario.system(fmu_dir)
    freed = _record_frees(monkeypatch, fmi.inprocess.Fmi2Instance)
    children = _record_frees(monkeypatch, isolated.IsolatedInstance)
    with pytest.raises(CoSimulationError, match="wheel2: fmi2DoStep returned Fatal at t = 0.5 s: .* killed by SIGSEGV") as info:
        run_cosimulation(system, scenario.inputs(system.rover), stop_time=3.0)
    assert info.value.result.time[-1] == pytest.approx(0.5)
    assert sorted(i.name for i in freed) == sorted(["chassis", *(f"wheel{i}" for i in (1, 3, 4, 5, 6)), "driver"])
    assert [c.name for c in children] == ["wheel2"] and children[0]._process.returncode == -signal.SIGSEGV
