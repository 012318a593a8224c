"""Steering geometries (thesis §1.2): wheel angles about one centre of rotation, and the turning
radius an Ackermann rover achieves on real runs of the FMUs."""

import math
from pathlib import Path

import pytest

from driver_fmu.steering import GEOMETRIES, torque_sides, turning_radius, wheel_angles, yaw_moment_arms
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


def test_parallel_crab_skid_and_point_turn_geometries():
    positions = Rover.default(6).positions()
    assert wheel_angles("front", 0.1, positions) == [0.1, 0.1, 0.0, 0.0, 0.0, 0.0]
    assert wheel_angles("double", 0.1, positions) == [0.1, 0.1, 0.0, 0.0, -0.1, -0.1]
    assert wheel_angles("crab", 0.1, positions) == [0.1] * 6
    assert wheel_angles("skid", 0.1, positions) == [0.0] * 6
    assert set(GEOMETRIES) == {"front", "double", "ackermann", "double_ackermann", "crab", "point_turn", "skid"}
    with pytest.raises(ValueError, match="one of"):
        wheel_angles("tank", 0.1, positions)


@pytest.mark.parametrize("n", [4, 6, 8])
def test_point_turn_wheels_are_tangent_to_a_circle_about_the_cog_and_driven_opposite(n):
    positions = Rover.default(n).positions()
    angles = wheel_angles("point_turn", 0.3, positions)
    sides = torque_sides(positions)
    for (x, y), delta, side in zip(positions, angles, sides):
        assert math.cos(delta) * x + math.sin(delta) * y == pytest.approx(0.0, abs=1e-12)
        # driven forward (side +1, the right wheels) the wheel moves counter-clockwise about the CoG
        assert side * (x * math.sin(delta) - y * math.cos(delta)) > 0.0
    assert sides == [-1.0, 1.0] * (n // 2)
    arms = yaw_moment_arms("point_turn", positions)
    assert arms == pytest.approx([math.hypot(x, y) for x, y in positions])
    assert yaw_moment_arms("skid", positions) == pytest.approx([abs(y) for _, y in positions])
    with pytest.raises(ValueError, match="does not turn by torque"):
        yaw_moment_arms("ackermann", positions)


STIFF_GROUND = {"k_phi": 8.2e6, "shear_modulus": 0.005}  # ten times the default k_phi, a quarter of its K: little sinkage, stiff shear


@pytest.mark.parametrize("soil_name, geometry, gap_range", [
    ("stiff", "ackermann", (0.0, 2.0)), ("stiff", "front", (2.0, 10.0)), ("default", "ackermann", (0.0, 1.0)),
])
def test_ackermann_rover_turns_on_its_kinematic_radius_and_parallel_steering_does_not(soil_name, geometry, gap_range, fmu_dir, tmp_path):
    """20 deg at 2 km/h: the measured gaps are stiff 0.11 % (Ackermann) and 6.3 % (parallel front),
    default soil 0.64 % and 6.0 % (docs/steering.md)."""
    data = {"vehicle": {"wheels": 6, "steering": geometry, "initial_speed_kmh": 2.0},
            "run": {"duration": 50.0, "output_interval": 0.05}, "soil": STIFF_GROUND if soil_name == "stiff" else {},
            "inputs": {"speed": {"times": [0.0], "values_kmh": [2.0]}, "steer": {"times": [0.0], "values_deg": [20.0]}}}
    scenario = scenario_from_data(data, Path(tmp_path / "turn.toml"))
    outcome = run_scenario(scenario, tmp_path / "run", fmu_dir=fmu_dir, progress=False, figures="none", log=lambda *a: None)
    assert outcome.status == "ok"
    # parallel front steering's own kinematic radius, were it to roll without scrubbing, is the bicycle's: Ackermann's
    kinematic = turning_radius("ackermann", math.radians(20.0), scenario.rover().positions())
    gap = 100.0 * (outcome.summary["key_figures"]["turning_radius"] / kinematic - 1.0)
    assert gap_range[0] <= abs(gap) < gap_range[1], gap
