"""Steering geometries (thesis §1.2): wheel angles about one centre of rotation, and the turning
radius an Ackermann rover achieves on real runs of the FMUs."""

import math
from pathlib import Path

import pytest

from driver_fmu.steering import GEOMETRIES, turning_radius, wheel_angles
from orchestrator.apps.runner import run_scenario
from orchestrator.apps.scenario import scenario_from_data
from orchestrator.rover.vehicle import Rover


@pytest.mark.parametrize("n", [4, 6, 8])
@pytest.mark.parametrize("geometry", ["ackermann", "double_ackermann"])
@pytest.mark.parametrize("command_deg", [8.0, -15.0])
def test_every_wheel_is_tangent_to_a_circle_about_one_centre(n, geometry, command_deg):
    positions = Rover.default(n).positions()
    command = math.radians(command_deg)
    angles = wheel_angles(geometry, command, positions)
    x_front, x_rear = positions[0][0], positions[-1][0]
    x_c = x_rear if geometry == "ackermann" else 0.5 * (x_front + x_rear)
    y_c = (x_front - x_c) / math.tan(command)
    for (x, y), delta in zip(positions, angles):
        # the wheel's heading is perpendicular to the line from the centre to the wheel
        assert math.cos(delta) * (x - x_c) + math.sin(delta) * (y - y_c) == pytest.approx(0.0, abs=1e-12)
    inner = 0 if command > 0 else 1
    assert abs(angles[inner]) > abs(angles[1 - inner])  # the inner front wheel steers more
    assert turning_radius(geometry, command, positions) == pytest.approx(math.copysign(math.hypot(x_c, y_c), command))
    if geometry == "ackermann":
        assert angles[-1] == angles[-2] == 0.0  # the rear axle straight
    else:
        assert angles[-2] == pytest.approx(-angles[0]) and angles[-1] == pytest.approx(-angles[1])  # rear mirrors front


def test_parallel_and_crab_geometries():
    positions = Rover.default(6).positions()
    assert wheel_angles("front", 0.1, positions) == [0.1, 0.1, 0.0, 0.0, 0.0, 0.0]
    assert wheel_angles("double", 0.1, positions) == [0.1, 0.1, 0.0, 0.0, -0.1, -0.1]
    assert wheel_angles("crab", 0.1, positions) == [0.1] * 6
    assert set(GEOMETRIES) == {"front", "double", "ackermann", "double_ackermann", "crab"}
    with pytest.raises(ValueError, match="one of"):
        wheel_angles("skid", 0.1, positions)


def test_ackermann_rover_turns_on_its_kinematic_radius(fmu_dir, tmp_path):
    data = {"vehicle": {"wheels": 6, "steering": "ackermann", "initial_speed_kmh": 2.0},
            "run": {"duration": 80.0, "output_interval": 0.05},
            "inputs": {"speed": {"times": [0.0], "values_kmh": [2.0]}, "steer": {"times": [0.0], "values_deg": [10.0]}}}
    scenario = scenario_from_data(data, Path(tmp_path / "turn.toml"))
    outcome = run_scenario(scenario, tmp_path / "run", fmu_dir=fmu_dir, progress=False, figures=False, log=lambda *a: None)
    assert outcome.status == "ok"
    kinematic = turning_radius("ackermann", math.radians(10.0), scenario.rover().positions())
    # on the default soil the slip angles widen it a little (docs/physics.md): 29.78 against 29.61 m
    assert outcome.summary["key_figures"]["turning_radius"] == pytest.approx(kinematic, rel=0.01)
