"""Path following by pure pursuit and the yaw-rate hold, as plain functions: closed-form cases."""

import math

import pytest
from scipy.integrate import quad

from driver_fmu.holds import DEFAULT_TORQUE_LIMIT, drive_torque, yaw_rate_command, yaw_rate_gains
from driver_fmu.path import Path, PathError, pursue, wrapped
from driver_fmu.schedule import PathProgram, Schedule, decode_schedules, encode_schedules
from driver_fmu.steering import pursuit_command, reference_x
from orchestrator.rover.vehicle import Rover

POSITIONS = Rover.default(6).positions()
WHEELBASE = POSITIONS[0][0] - POSITIONS[-1][0]


def circle(radius: float, points: int = 721) -> Path:
    """A full left circle about (0, radius) through the origin, heading +X there."""
    return Path(tuple((radius * math.sin(a), radius - radius * math.cos(a))
                      for a in (2.0 * math.pi * k / (points - 1) for k in range(points - 1))))


def test_bad_paths_are_refused_with_the_reason():
    with pytest.raises(PathError, match="at least two points"):
        Path(((0.0, 0.0),))
    with pytest.raises(PathError, match="points 1 and 2 are 0 m apart"):
        Path(((0.0, 0.0), (1.0, 0.0), (1.0, 0.0)))
    with pytest.raises(PathError, match="finite"):
        Path(((0.0, 0.0), (math.nan, 0.0)))
    path = Path(((0.0, 0.0), (3.0, 4.0)))
    with pytest.raises(PathError, match="5 m long, not longer than the look-ahead of 5"):
        path.check_lookahead(5.0)
    with pytest.raises(PathError, match="> 0"):
        path.check_lookahead(0.0)
    path.check_lookahead(4.9)


def test_points_and_places_on_a_polyline_and_its_extensions():
    path = Path(((0.0, 0.0), (10.0, 0.0), (10.0, 10.0)))
    assert path.length == 20.0
    assert path.point_at(15.0) == pytest.approx((10.0, 5.0))
    assert path.point_at(25.0) == pytest.approx((10.0, 15.0))  # past the end, along the last segment
    assert path.point_at(-2.0) == pytest.approx((-2.0, 0.0))
    s, offset, heading = path.locate(4.0, 1.5, 0.0, 100.0)
    assert (s, offset, heading) == pytest.approx((4.0, 1.5, 0.0))  # left of the path: positive
    s, offset, heading = path.locate(11.0, 6.0, 10.0, 100.0)
    assert (s, offset, heading) == pytest.approx((16.0, -1.0, math.pi / 2))


def test_the_search_stays_near_the_last_place_on_a_path_that_crosses_itself():
    # out along +X, back along the same line at Y = 0.5: the point (5, 0.3) is nearer the way back
    path = Path(((0.0, 0.0), (10.0, 0.0), (10.0, 0.5), (0.0, 0.5)))
    assert path.locate(5.0, 0.3, 5.0, 4.0)[0] == pytest.approx(5.0)
    assert path.locate(5.0, 0.3, 15.5, 4.0)[0] == pytest.approx(15.5)


@pytest.mark.parametrize("geometry", ["ackermann", "double_ackermann", "skid"])
@pytest.mark.parametrize("radius", [15.0, -40.0])
def test_on_a_circle_pure_pursuit_asks_for_the_circle_curvature(geometry, radius):
    """The goal point lies on the circle, so the arc through it tangent to the heading is the circle."""
    path = circle(abs(radius), 3601)
    if radius < 0:
        path = Path(tuple((x, -y) for x, y in path.points))
    x_ref = reference_x(geometry, POSITIONS)
    # the reference point on the circle at angle 1 rad, heading along the tangent; the CoG ahead of it
    angle = 1.0
    heading = math.copysign(angle, radius)
    px, py = abs(radius) * math.sin(angle), math.copysign(abs(radius) - abs(radius) * math.cos(angle), radius)
    pose = (px - x_ref * math.cos(heading), py - x_ref * math.sin(heading), heading)
    result = pursue(path, geometry, POSITIONS, 4.0, math.radians(45.0), pose, 1.5, abs(radius) * angle)
    curvature = 1.0 / radius
    if geometry == "skid":
        assert result.command == 0.0
        assert result.yaw_rate == pytest.approx(1.5 * curvature, rel=1e-4)
    else:
        assert result.command == pytest.approx(math.atan((POSITIONS[0][0] - x_ref) * curvature), rel=1e-4)
    assert result.progress == pytest.approx(abs(radius) * angle, rel=1e-6)


def test_pursuit_off_a_straight_path_steers_back_by_the_closed_form():
    path = Path(((-50.0, 0.0), (100.0, 0.0)))
    d, lookahead = 0.8, 4.0
    result = pursue(path, "ackermann", POSITIONS, lookahead, math.radians(45.0), (0.0, d, 0.0), 1.0, 50.0)
    x_ref = POSITIONS[-1][0]
    # the goal lies L_d ahead of the reference point's foot on the path
    alpha = math.atan2(-d, lookahead)
    curvature = 2.0 * math.sin(alpha) / math.hypot(lookahead, d)
    assert result.command == pytest.approx(math.atan((POSITIONS[0][0] - x_ref) * curvature))
    assert result.cross_track == pytest.approx(d) and result.heading_error == 0.0
    crab = pursue(path, "crab", POSITIONS, lookahead, math.radians(45.0), (0.0, d, 0.3), 1.0, 50.0)
    assert crab.command == pytest.approx(alpha - 0.3)  # every wheel points at the goal, the heading kept
    assert crab.heading_error == pytest.approx(0.3)
    limited = pursue(path, "crab", POSITIONS, lookahead, math.radians(10.0), (0.0, 5.0, 0.0), 1.0, 50.0)
    assert limited.command == pytest.approx(-math.radians(10.0))
    with pytest.raises(ValueError, match="cannot follow a path"):
        pursue(path, "point_turn", POSITIONS, lookahead, 1.0, (0.0, 0.0, 0.0), 1.0, 0.0)


def test_pursuit_command_and_wrapping():
    assert pursuit_command("front", 1.0 / 15.0, POSITIONS, 1.0) == pytest.approx(math.atan(WHEELBASE / 15.0))
    assert pursuit_command("double", 1.0 / 15.0, POSITIONS, 1.0) == pytest.approx(math.atan(0.5 * WHEELBASE / 15.0))
    assert pursuit_command("ackermann", 10.0, POSITIONS, 0.5) == 0.5
    assert wrapped(3.0 * math.pi / 2.0) == pytest.approx(-math.pi / 2.0)
    assert wrapped(math.pi) == pytest.approx(math.pi)
    assert wrapped(-math.pi) == pytest.approx(math.pi)


@pytest.mark.parametrize("interpolation", ["hold", "linear"])
def test_schedule_integral_is_exact(interpolation):
    schedule = Schedule((0.5, 1.0, 3.0, 16.0, 18.0), (0.2, 0.0, 6.0, 6.0, -1.0), interpolation)
    for t in (0.0, 0.7, 2.0, 17.5, 25.0):
        expected = quad(schedule, 0.0, t, points=schedule.times, limit=200)[0] if t > 0 else 0.0
        assert schedule.integral(t) == pytest.approx(expected, abs=1e-9)


def test_yaw_rate_hold_gains_command_and_torque_split():
    gains = yaw_rate_gains(12000.0, 0.5, [1.8, 1.8, 2.0], bandwidth=2.0)
    scale = 12000.0 * 0.5 / 5.6
    assert (gains.gain, gains.integral_gain, gains.torque_limit) == pytest.approx((4.0 * scale, 4.0 * scale, DEFAULT_TORQUE_LIMIT))
    with pytest.raises(ValueError, match="moment arm"):
        yaw_rate_gains(12000.0, 0.5, [])
    # the heading error is taken the short way round
    assert yaw_rate_command(0.1, math.radians(179.0), math.radians(-179.0), 0.5) == pytest.approx(0.1 - 0.5 * math.radians(2.0))
    assert drive_torque(100.0, 1.0, 50.0, 600.0, -1.0, 80.0) == 70.0
    assert drive_torque(100.0, 0.0, 50.0, 600.0, 1.0, 800.0) == 600.0
    assert drive_torque(100.0, 0.0, 50.0, 600.0) == 100.0


def test_the_driver_program_round_trips_with_a_path_and_a_yaw_rate_hold():
    zero, one = Schedule.constant(0.0), Schedule.constant(1.0)
    path = PathProgram(Path(((0.0, 0.0), (10.0, 0.0), (20.0, 5.0))), "skid", tuple(POSITIONS))
    text = encode_schedules([zero] * 6, [zero] * 6, speed=one, hold=[one] * 6, side=[Schedule.constant(s) for s in (-1, 1) * 3], path=path)
    program = decode_schedules(text)
    assert program.path == path and program.yaw_hold and program.yaw_rate is None
    assert [s.values[0] for s in program.side] == [-1, 1] * 3
    with pytest.raises(ValueError, match="side"):
        encode_schedules([zero] * 6, [zero] * 6, yaw_rate=one)
