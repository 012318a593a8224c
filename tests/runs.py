"""Runs shared by several test modules, computed once per session."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from orchestrator.apps.scenario import load_scenario
from orchestrator.cosim.results import RunResult
from orchestrator.rover.maneuvers import thesis_maneuver
from orchestrator.rover.reference import simulate_reference
from orchestrator.rover.run import run_cosimulation
from orchestrator.rover.vehicle import Rover


@functools.cache
def reference(name: str, n: int, output_interval: float = 0.05, rtol: float = 1e-8, atol: float = 1e-9) -> RunResult:
    rover = Rover.default(n)
    m = thesis_maneuver(name, rover)
    return simulate_reference(
        rover, m.inputs, initial_speed=m.initial_speed, stop_time=m.duration, output_interval=output_interval, rtol=rtol, atol=atol
    )


SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
SCENARIO_FILES = {
    "accel_coast": "accel_coast_6w.toml",
    "front_steer": "front_steer.toml",
    "double_steer": "double_steer.toml",
    "motor_loss": "motor_loss.toml",
}


@functools.cache
def cosim(name: str, n: int, fmu_dir: Path) -> RunResult:
    """The maneuver's scenario file (with ``--wheels n``) co-simulated with the built FMUs."""
    scenario = load_scenario(SCENARIO_DIR / SCENARIO_FILES[name], n_wheels=n)
    system = scenario.system(fmu_dir)
    return run_cosimulation(
        system, scenario.inputs(system.rover), stop_time=scenario.duration, step_size=scenario.step_size,
        predictor=scenario.extrapolation, algorithm=scenario.coupling,
    )


def relative_error(result: RunResult, ref: RunResult, name: str) -> float | None:
    """Largest deviation from the reference over the run, as a fraction of the
    reference's range; None when the signal stays at zero (range < 1e-6)."""
    span = float(np.ptp(ref[name]))
    if span < 1e-6:
        return None
    return float(np.abs(np.interp(ref.time, result.time, result[name]) - ref[name]).max() / span)


def short_turn(duration: float) -> str:
    """A small scenario file: 10 km/h, T = T_min, the front wheels at 5 deg from 0.5 s."""
    return f"""
name = "short_turn"
description = "{duration:g} seconds of a left turn"
[vehicle]
wheels = 6
initial_speed_kmh = 10.0
[run]
duration = {duration!r}
step = 0.005
output_interval = 0.05
[inputs.torque]
times = [0.0]
values = [1.0]
[inputs.steer]
times = [0.0, 0.5]
values_deg = [0.0, 5.0]
"""


def run_named(name: str, out: Path, fmu_dir: Path, *, reference: bool = False, n_wheels: int | None = None, **changes):
    """``scenarios/<name>.toml`` with ``changes`` to its fields, run into ``out``: (outcome, its results.csv)."""
    import dataclasses

    from orchestrator.apps.runner import run_scenario

    scenario = dataclasses.replace(load_scenario(SCENARIO_DIR / f"{name}.toml", n_wheels=n_wheels), **changes)
    outcome = run_scenario(scenario, out, fmu_dir=fmu_dir, reference=reference, progress=False, figures="none", log=lambda *a: None)
    assert outcome.status == "ok", outcome.reason
    return outcome, RunResult.from_file(out / "results.csv")
