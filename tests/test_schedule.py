"""Driver schedules: values between points and at communication points, their JSON and table forms."""

import math
from dataclasses import replace

import pytest

from driver_fmu.ports import MAX_WHEELS, PORTS, TABLE_POINTS
from driver_fmu.schedule import DriverProgram, Schedule, decode_schedules, encode_schedules, program_from_table, tabulate

from .fmu_driver import Driven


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


def _program() -> DriverProgram:
    """Hold and linear schedules with breakpoints of their own, and a speed hold."""
    torque = (Schedule((0.0, 1.0, 2.5), (0.0, 40.0, -10.0)), Schedule((0.0, 0.7), (5.0, 30.0), "linear"), Schedule.constant(0.0))
    steer = (Schedule((0.0, 0.5, 1.5, 3.0), (0.0, 0.1, 0.1, -0.05), "linear"), Schedule.constant(0.0), Schedule((0.0, 2.0), (0.0, -0.2)))
    speed = Schedule((0.0, 1.2), (0.5, 1.5), "linear")
    return DriverProgram(torque, steer, speed, (Schedule.constant(1.0), Schedule.constant(0.5), Schedule.constant(0.0)))


def _table_values(table: dict) -> dict:
    """Every table parameter at its start value, with ``table`` set."""
    values = {p.name: p.start for p in PORTS if p.name.startswith("table.")}
    values.update(table)
    return values


def test_the_table_plays_what_it_was_tabulated_from():
    program = _program()
    table = tabulate(program)
    assert table["table.points"] == 9 and table["table.speed_hold"] == 1 and table["table.wheel2.hold_share"] == 0.5
    played = program_from_table(_table_values(table))
    assert played.breakpoints == program.breakpoints
    for t in [k * 0.01 for k in range(400)]:
        pairs = [*zip(program.torque, played.torque), *zip(program.steer, played.steer), (program.speed, played.speed)]
        for a, b in pairs:
            assert b.at_communication_point(t) == pytest.approx(a.at_communication_point(t), rel=1e-14, abs=1e-14)
        assert [s(t) for s in played.hold[:3]] == [s(t) for s in program.hold]
    assert all(s(1.0) == 0.0 for s in (*played.torque[3:], *played.steer[3:], *played.hold[3:]))  # the wheels it has no schedules for


@pytest.mark.parametrize("why, program", [
    ("a yaw-rate hold", DriverProgram((Schedule.constant(0.0),), (Schedule.constant(0.0),), yaw_rate=Schedule.constant(0.1),
                                      side=(Schedule.constant(1.0),))),
    ("more breakpoints", DriverProgram((Schedule(tuple(range(TABLE_POINTS + 1)), (0.0,) * (TABLE_POINTS + 1)),), (Schedule.constant(0.0),))),
    ("more wheels", DriverProgram((Schedule.constant(0.0),) * (MAX_WHEELS + 1), (Schedule.constant(0.0),) * (MAX_WHEELS + 1))),
    ("a changing share", replace(_program(), hold=(Schedule((0.0, 1.0), (1.0, 0.0)),) * 3)),
    ("a linear jump", DriverProgram((Schedule((0.0, 1.0, 1.0, 2.0), (0.0, 1.0, 0.0, 0.0), "linear"),), (Schedule.constant(0.0),))),
])
def test_what_the_table_cannot_hold_stays_a_json_schedule(why, program):
    assert tabulate(program) is None, why


@pytest.mark.parametrize("change, message", [
    ({"table.points": TABLE_POINTS + 1}, r"table\.points = 17: expected a whole number 1 to 16"),
    ({"table.points": 2.5}, r"table\.points = 2\.5: expected a whole number"),
    ({"table.wheel2.steer_interpolation": 2}, r"table\.wheel2\.steer_interpolation = 2: expected 0 \(held\) or 1 \(linear\)"),
    ({"table.time[3]": -1.0}, r"table\.time\[3\] = -1\.0: expected a finite time, not before the one ahead of it"),
    ({"table.wheel3.steer[2]": float("nan")}, r"table\.wheel3\.steer\[1\.\.9\]: schedule times and values must be finite"),
    ({"table.speed_hold": 3}, r"table\.speed_hold = 3: expected 0 \(off\) or 1 \(on\)"),
])
def test_a_bad_table_names_its_parameter(change, message):
    with pytest.raises(ValueError, match=message):
        program_from_table(_table_values({**tabulate(_program()), **change}))


def test_the_driver_fmu_plays_the_table_as_it_plays_the_json(fmu_dir):
    """The same outputs, every one of them, over 3 s with the speed hold closing its loop."""
    program = _program()
    json_form = {"schedule": encode_schedules(program.torque, program.steer, speed=program.speed, hold=program.hold)}
    gains = {"speed_gain": 300.0, "speed_integral_gain": 100.0}
    units = [Driven(fmu_dir / "DriverSchedule.fmu", name, {**form, **gains})
             for name, form in (("json", json_form), ("table", tabulate(program)))]
    outputs = [v.name for v in units[0].md.modelVariables if v.causality == "output"]
    try:
        for k in range(300):
            for unit in units:
                unit.set(vx=0.5 + 0.3 * k / 300)
            values = [unit.get(*outputs) for unit in units]
            assert values[1] == pytest.approx(values[0], rel=1e-12, abs=1e-12), k
            for unit in units:
                unit.step(0.01)
    finally:
        for unit in units:
            unit.close()


def test_the_driver_fmu_refuses_both_forms(fmu_dir):
    """Its outputs are NaN and its next step is refused (Discard): it plays neither."""
    from fmpy.fmi1 import FMICallException

    program = _program()
    both = {"schedule": encode_schedules(program.torque, program.steer), **tabulate(program)}
    unit = Driven(fmu_dir / "DriverSchedule.fmu", "both", both)
    try:
        assert math.isnan(unit.get("wheel1.torque")[0])
        with pytest.raises(FMICallException, match="discard"):
            unit.step(0.01)
    finally:
        unit.fmu.fmi2FreeInstance(unit.fmu.component)
