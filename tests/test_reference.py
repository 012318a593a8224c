import numpy as np
import pytest

from orchestrator.rover.inputs import DriveInputs, Schedule, uniform
from orchestrator.rover.maneuvers import thesis_maneuver
from orchestrator.rover.reference import simulate_reference
from orchestrator.rover.vehicle import Rover

from .maneuver_checks import check_accel_coast, check_accel_coast_6_vs_8, check_double_vs_front, check_front_steer, check_motor_loss

_CACHE: dict = {}


def reference(name: str, n: int, **options):
    key = (name, n, tuple(sorted(options.items())))
    if key not in _CACHE:
        rover = Rover.default(n)
        m = thesis_maneuver(name, rover)
        _CACHE[key] = simulate_reference(rover, m.inputs, initial_speed=m.initial_speed, stop_time=m.duration, output_interval=0.05, **options)
    return _CACHE[key]


@pytest.mark.parametrize("n", [6, 8])
def test_accel_coast(n):
    check_accel_coast(reference("accel_coast", n), n)


def test_accel_coast_8_wheels_harder_than_6():
    check_accel_coast_6_vs_8(reference("accel_coast", 6), reference("accel_coast", 8))


@pytest.mark.parametrize("n", [6, 8])
def test_front_steer(n):
    check_front_steer(reference("front_steer", n), n)


@pytest.mark.parametrize("n", [6, 8])
def test_double_steer_turns_tighter(n):
    check_double_vs_front(reference("front_steer", n), reference("double_steer", n))


@pytest.mark.parametrize("n", [6, 8])
def test_motor_loss(n):
    check_motor_loss(reference("motor_loss", n))


def test_rest_without_torque_stays_at_rest():
    rover = Rover.default(6)
    zero = uniform(6, Schedule.constant(0.0))
    res = simulate_reference(rover, DriveInputs(zero, zero), initial_speed=0.0, stop_time=2.0)
    for name in ("chassis.X", "chassis.vx", "chassis.z", "chassis.pitch", "wheel1.omega", "wheel1.Fx"):
        assert np.abs(res[name]).max() < 1e-12, name


def test_tolerance_convergence():
    loose = reference("front_steer", 6, rtol=1e-6, atol=1e-8)
    tight = reference("front_steer", 6)
    for name in ("chassis.X", "chassis.Y", "chassis.yaw", "chassis.vx"):
        span = np.ptp(tight[name])
        assert np.abs(loose[name] - tight[name]).max() < 1e-4 * span, name


def test_momentum_balance_of_the_recorded_signals():
    # m a_x = sum of the body-frame wheel forces, at every recorded instant
    res = reference("front_steer", 6)
    rover = Rover.default(6)
    fx = sum(res[f"wheel{i}.Fx"] for i in range(1, 7))
    assert np.allclose(res["chassis.ax"] * rover.chassis.planar_mass, fx, rtol=1e-12, atol=1e-9)
