"""Error-controlled communication steps: the controller on the toy system with an exact
solution, the time grid and breakpoints, the recorder between communication points, the
rover's runs (rollback, the driver's breakpoints, checkpoints) and the scenario keys."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from orchestrator.cosim import AdaptiveSteps, InputOverride, simulate
from orchestrator.rover.run import STEP_CONTROL

from .runs import SCENARIO_DIR, short_turn
from .test_engine import STOP, TOY, toy_system
from .third_party.toy_units import build_toy_units, exact_solution


@pytest.fixture(scope="module")
def toy_fmus(tmp_path_factory):
    return build_toy_units(tmp_path_factory.mktemp("toy_steps"))


def _toy(fmus, tolerance: float, **kwargs):
    control = AdaptiveSteps(tolerance=tolerance, min_step=1e-5, max_step=0.05)
    return simulate(toy_system(fmus), stop_time=STOP, step_size=1e-3, step_control=control, **kwargs)


def _toy_error(result) -> float:
    exact = np.array([exact_solution(t, **TOY) for t in result.time])
    return float(max(np.abs(result["mass1.x"] - exact[:, 0]).max(), np.abs(result["mass2.x"] - exact[:, 2]).max()) / TOY["x1"])


def test_a_tighter_tolerance_takes_more_steps_and_comes_closer_to_the_exact_solution(toy_fmus):
    runs = [_toy(toy_fmus, tol) for tol in (1e-1, 1e-2, 1e-3)]
    errors = [_toy_error(r) for r in runs]
    steps = [r.metadata["steps"] for r in runs]
    assert errors[0] > errors[1] > errors[2], errors
    assert steps[0] < steps[1] < steps[2], steps
    assert errors[2] < 1e-3
    # the toy's C units cannot save their state: no rollback, said so
    assert all(r.metadata["rejected_steps"] == 0 and r.metadata["rejection"] is False for r in runs)


def _with_nominal(fmu, out, nominal: str):
    """A copy of the toy ``fmu`` whose inputs declare ``nominal`` (in their own unit)."""
    import re
    import zipfile

    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(out, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb'(causality="input" variability="continuous"><Real [^/]*?)/>', rb'\1 nominal="' + nominal.encode() + b'"/>',
                              data)
            target.writestr(item, data)
    return out


def test_an_input_declaring_a_nominal_is_judged_against_it(toy_fmus, tmp_path):
    from orchestrator.fmi import FmuFile

    mass, coupling, gain = toy_fmus
    tight = _with_nominal(coupling, tmp_path / "Coupling.fmu", "0.5")  # mm and mm/s: far below the motion's magnitude
    assert FmuFile(tight).variables["x1"].nominal == 0.5 and FmuFile(coupling).variables["x1"].nominal is None
    plain, judged = (_toy((mass, c, gain), 1e-2) for c in (coupling, tight))
    assert judged.metadata["steps"] > 2 * plain.metadata["steps"], (judged.metadata["steps"], plain.metadata["steps"])
    assert _toy_error(judged) < _toy_error(plain)


def test_steps_are_whole_quanta_and_end_on_the_stop_time_and_on_events(toy_fmus):
    push = InputOverride("mass2", "F", 0.5, start=0.737155, stop=0.9)
    result = _toy(toy_fmus, 1e-2, manipulators=[push])
    quanta = result.time / 1e-5
    assert np.all(np.abs(quanta - np.round(quanta)) < 1e-6)
    assert result.time[-1] == STOP
    # an event off the grid is met at the first communication point after it, as a fixed step would
    assert np.any(np.abs(result.time - 0.73716) < 1e-12) and np.any(np.abs(result.time - 0.9) < 1e-12)
    meta = result.metadata
    assert meta["min_step_used"] >= 1e-5 and meta["max_step_used"] <= 0.05
    steps = result["master.step_size"]
    assert steps[0] == 0.0 and np.allclose(steps[1:], np.diff(result.time))


def test_samples_between_communication_points_are_interpolated(toy_fmus):
    every = _toy(toy_fmus, 1e-2)  # a row at every communication point
    sampled = _toy(toy_fmus, 1e-2, output_interval=0.01)
    assert np.allclose(sampled.time, np.arange(0.0, STOP + 1e-9, 0.01), atol=1e-12, rtol=0)
    for name in ("mass1.x", "mass2.v", "spring.F1"):
        assert np.allclose(sampled[name], np.interp(sampled.time, every.time, every[name]), rtol=0, atol=1e-12)
    # each sample names the step it falls in
    index = np.searchsorted(every.time, sampled.time[1:])
    assert np.allclose(sampled["master.step_size"][1:], every["master.step_size"][index])


def test_settings_are_checked(toy_fmus):
    with pytest.raises(ValueError, match="tolerance must be a positive number"):
        AdaptiveSteps(tolerance=0.0)
    with pytest.raises(ValueError, match="max_step .* must not be below min_step"):
        AdaptiveSteps(min_step=0.01, max_step=0.001)
    with pytest.raises(ValueError, match="not a whole number of min_step"):
        simulate(toy_system(toy_fmus), stop_time=1.00005, step_size=1e-3, step_control=AdaptiveSteps(min_step=1e-4))


# --- the rover ------------------------------------------------------------------


def _rover_run(fmu_dir, name: str = "front_steer.toml", **kwargs):
    from orchestrator.apps.scenario import load_scenario
    from orchestrator.rover.run import run_cosimulation

    scenario = load_scenario(SCENARIO_DIR / name)
    system = scenario.system(fmu_dir)
    stop = kwargs.pop("stop_time", scenario.duration)
    return run_cosimulation(system, scenario.inputs(system.rover), stop_time=stop, step_size=scenario.step_size,
                            step_control=kwargs.pop("step_control", STEP_CONTROL), **kwargs)


def test_the_rover_steps_land_on_the_drivers_switches_and_restart_there(fmu_dir):
    result = _rover_run(fmu_dir, stop_time=12.0)
    t, h = result.time, result["master.step_size"]
    for switch in (1.0, 10.0):  # the steering schedule's breakpoints
        i = int(np.argmin(np.abs(t - switch)))
        assert t[i] == pytest.approx(switch, abs=1e-12)
        assert h[i + 1] <= 0.005 + 1e-12  # the first step again after a switch (or shorter, if it was rejected)
        assert result["wheel1.steer"][i + 1] == pytest.approx(math.radians(5.0) if switch == 1.0 else 0.0)
    assert result.metadata["max_step_used"] > 0.04  # long steps while it rolls steadily
    assert result.metadata["steps"] < 12.0 / 0.005 / 4


def test_rejected_steps_are_rolled_back_and_retried(fmu_dir):
    strict = AdaptiveSteps(tolerance=1e-3, min_step=1e-4, max_step=0.05)
    result = _rover_run(fmu_dir, stop_time=3.0, step_control=strict)
    meta = result.metadata
    assert meta["rejection"] is True and meta["rejected_steps"] > 0
    off = _rover_run(fmu_dir, stop_time=3.0, step_control=AdaptiveSteps(tolerance=1e-3, min_step=1e-4, max_step=0.05, reject=False))
    assert off.metadata["rejected_steps"] == 0
    # a rolled-back step leaves no trace: the accepted steps are taken from restored states, so the two runs
    # part only where a retried step was shorter; both stay close
    assert np.abs(np.interp(off.time, result.time, result["chassis.vx"]) - off["chassis.vx"]).max() < 2e-3


def test_an_adaptive_run_resumes_from_its_checkpoint_to_the_same_bytes(tmp_path, fmu_dir):
    from orchestrator.cosim import CoSimulationError
    from orchestrator.cosim.checkpoints import read_checkpoint

    def run(out, fail_after=None, resume=None):
        def stop(t):
            if fail_after is not None and t > fail_after:
                raise RuntimeError("stopped")

        return _rover_run(fmu_dir, stop_time=4.0, output_interval=0.05, output_path=out / "results.csv", checkpoint_interval=1.0,
                          checkpoint_path=out / "checkpoint.pkl", on_step=stop, resume=resume)

    whole, cut = tmp_path / "whole", tmp_path / "cut"
    whole.mkdir()
    cut.mkdir()
    run(whole)
    with pytest.raises(CoSimulationError):
        run(cut, fail_after=2.7)
    checkpoint = read_checkpoint(cut / "checkpoint.pkl")
    assert checkpoint["execution"].time == pytest.approx(2.0)  # a checkpoint time is a breakpoint of the steps
    resumed = run(cut, resume=checkpoint)
    assert (cut / "results.csv").read_bytes() == (whole / "results.csv").read_bytes()
    assert resumed.metadata["steps"] > 0


def load_scenario_text(tmp_path, text: str):
    from orchestrator.apps.scenario import load_scenario

    f = tmp_path / "plain.toml"
    f.write_text(text)
    return load_scenario(f)


def test_scenario_keys_of_the_step_control(tmp_path, capsys):
    from orchestrator.apps.cli import main
    from orchestrator.apps.scenario import load_scenario

    base = short_turn(2.0)
    f = tmp_path / "s.toml"
    # nothing said: adaptive steps where they were validated (open loop or a speed hold, on level ground or
    # a plane), fixed elsewhere
    plain = load_scenario_text(tmp_path, base)
    assert plain.step_control == STEP_CONTROL and plain.step_control_chosen
    held = base.replace("[inputs.torque]\ntimes = [0.0]\nvalues = [1.0]\n", "[inputs.speed]\ntimes = [0.0]\nvalues_kmh = [10.0]\n")
    assert load_scenario_text(tmp_path, held).step_control == STEP_CONTROL
    grade = held + "[terrain.plane]\ngrade_deg = 6.0\n"
    assert load_scenario_text(tmp_path, grade).step_control == STEP_CONTROL
    ramp = held + '[[terrain.ramp]]\nstart = 5.0\nlength = 10.0\ngrade_deg = 5.0\n'
    assert load_scenario_text(tmp_path, ramp).step_control is None  # relief: fixed steps
    assert load_scenario(SCENARIO_DIR / "skid_turn.toml").step_control is None  # a yaw-rate hold
    assert load_scenario(SCENARIO_DIR / "front_steer.toml", slip_model="transient").step_control is None
    f.write_text(base.replace("[run]\n", '[run]\nstep_control = "adaptive"\ntolerance = 0.02\nmax_step = 0.04\nreject = false\n'))
    scenario = load_scenario(f)
    assert scenario.step_control == AdaptiveSteps(tolerance=0.02, min_step=1e-4, max_step=0.04, reject=False)
    assert load_scenario(f, step_control="fixed").step_control is None
    assert load_scenario(f, tolerance=0.1).step_control.tolerance == 0.1
    cases = {
        '[run]\nstep_control = "fixed"\ntolerance = 0.01\n': "run.tolerance: applies to step_control = 'adaptive' only",
        '[run]\nstep_control = "adaptive"\nmax_step = 0.001\n': "run.step: expected the first step between min_step (0.0001 s) and max_step (0.001 s), got 0.005",
        '[run]\nstep_control = "adaptive"\nmin_step = 0.0003\n': "run.min_step: expected the duration (2.0 s) to be a whole number of min_step, got 0.0003",
        '[run]\nstep_control = "sometimes"\n': "run.step_control",
    }
    for replacement, message in cases.items():
        f.write_text(base.replace("[run]\n", replacement))
        assert main(["run", str(f), "--out", str(tmp_path / "out")]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err
    f.write_text(base)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--step-control", "fixed", "--tolerance", "0.1"]) == 2
    assert "--tolerance: applies to adaptive steps only" in capsys.readouterr().err


def test_a_run_reports_its_steps_and_draws_them(tmp_path, fmu_dir, monkeypatch):
    from orchestrator.apps.cli import main

    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    f = tmp_path / "s.toml"
    f.write_text(short_turn(2.0))
    out = tmp_path / "out"
    assert main(["run", str(f), "--out", str(out), "--quiet", "--no-report", "--step-control", "adaptive", "--figures", "all"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] < 2.0 / 0.005
    assert summary["rejected_steps"] >= 0 and 1e-4 <= summary["min_step_used"] <= summary["max_step_used"] <= 0.05
    assert summary["scenario"]["step_control"]["adaptive"]["tolerance"] == STEP_CONTROL.tolerance == 0.002
    assert (out / "figures" / "step_size.png").stat().st_size > 0
    assert "master.step_size" in (out / "results.csv").read_text().splitlines()[0]


@pytest.mark.slow
@pytest.mark.parametrize("n", [6, 8])
@pytest.mark.parametrize("name", ("accel_coast", "front_steer", "double_steer", "motor_loss"))
def test_every_thesis_maneuver_with_adaptive_steps_agrees_with_the_reference(fmu_dir, name, n):
    from orchestrator.apps.scenario import load_scenario
    from orchestrator.rover.run import run_cosimulation

    from .runs import SCENARIO_FILES, reference, relative_error

    scenario = load_scenario(SCENARIO_DIR / SCENARIO_FILES[name], n_wheels=n)
    system = scenario.system(fmu_dir)
    result = run_cosimulation(system, scenario.inputs(system.rover), stop_time=scenario.duration, step_size=scenario.step_size,
                              output_interval=0.01, step_control=STEP_CONTROL)
    ref = reference(name, n)
    for signal in ("chassis.X", "chassis.Y", "chassis.yaw", "chassis.vx"):
        error = relative_error(result, ref, signal)
        # the table measured at most 0.23 % (the 6-wheel motor loss's stall), 0.06 % elsewhere
        assert error is None or error < (0.004 if name == "motor_loss" and n == 6 else 0.001), f"{signal}: {error:.4%} of its range"
    assert result.metadata["steps"] < (6000 if name == "motor_loss" and n == 6 else 1000)  # 5 ms fixed: 6000
