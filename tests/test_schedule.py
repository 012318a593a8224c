"""Driver schedules: values between points and at communication points."""

import pytest

from driver_fmu.schedule import DriverProgram, Schedule, decode_schedules, encode_schedules


def test_hold_and_linear_values():
    hold = Schedule((0.0, 1.0, 10.0), (0.0, 5.0, -5.0))
    assert [hold(t) for t in (-1.0, 0.5, 1.0, 9.99, 10.0, 20.0)] == [0.0, 0.0, 5.0, 5.0, -5.0, -5.0]
    ramp = Schedule((0.0, 2.0), (0.0, 4.0), "linear")
    assert ramp(1.0) == pytest.approx(2.0) and ramp(3.0) == 4.0


def test_a_switch_an_ulp_away_is_reached_at_the_communication_point():
    hold = Schedule((0.0, 0.035), (0.0, 5.0))
    t = 6 * 0.005 + 0.005  # a unit's own time t_6 + h: an ulp short of t_7 = 0.035
    assert t < 0.035 and hold(t) == 0.0
    assert hold.at_communication_point(t) == 5.0
    assert hold.at_communication_point(0.034) == 0.0  # but not a switch a step away
    ramp = Schedule((0.0, 0.035, 0.035, 2.0), (0.0, 1.0, 0.0, 0.0), "linear")  # a ramp cut at 0.035 s
    assert ramp.at_communication_point(t) == 0.0 and ramp.at_communication_point(0.0175) == pytest.approx(0.5)


def test_json_round_trip():
    torque = [Schedule((0.0, 3.0), (1.0, 2.0)), Schedule.constant(0.0)]
    steer = [Schedule((0.0,), (0.1,), "linear"), Schedule.constant(0.0)]
    assert decode_schedules(encode_schedules(torque, steer)) == DriverProgram(tuple(torque), tuple(steer))
    speed = Schedule((0.0, 5.0), (1.0, 2.0), "linear")
    hold = [Schedule.constant(1.0), Schedule((0.0, 4.0), (1.0, 0.0))]
    assert decode_schedules(encode_schedules(torque, steer, speed=speed, hold=hold)) == DriverProgram(tuple(torque), tuple(steer), speed, tuple(hold))
    assert decode_schedules("") == DriverProgram()
