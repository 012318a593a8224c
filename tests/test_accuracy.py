"""The shipped scenarios that take error-controlled steps by default, run as a user runs them, against
their monolithic reference: X, Y, yaw, v_x, pitch, roll and every wheel load within 0.5 % of the floored
range (orchestrator.rover.accuracy), the measure benchmarks/scenario_table.py prints for every scenario."""

from __future__ import annotations

import pytest

from orchestrator.apps.scenario import load_scenario
from orchestrator.rover.accuracy import largest_error

from .runs import SCENARIO_DIR, run_named

ADAPTIVE_BY_DEFAULT = ["accel_coast_6w", "accel_coast_8w", "front_steer", "double_steer", "grade_climb", "cross_slope", "park_on_grade"]


def test_the_list_is_every_scenario_that_steps_adaptively_but_the_stalls():
    adaptive = {f.stem for f in SCENARIO_DIR.glob("*.toml") if load_scenario(f).step_control is not None}
    # the approach to the stall: 12 % of a wheel load's range in the last seconds (the README's table)
    assert adaptive - {"motor_loss", "stall"} == set(ADAPTIVE_BY_DEFAULT)


@pytest.mark.slow
@pytest.mark.parametrize("name", ADAPTIVE_BY_DEFAULT)
def test_adaptive_steps_by_default_stay_within_half_a_percent_of_the_reference(name, fmu_dir, tmp_path):
    outcome, cosim = run_named(name, tmp_path / "cosim", fmu_dir)
    assert outcome.summary["scenario"]["step_control"] is not None
    _, reference = run_named(name, tmp_path / "reference", fmu_dir, reference=True)
    error, signal = largest_error(cosim, reference)
    assert error < 0.5, f"{signal}: {error:.2f} % of its range"
