"""The driver-schedule unit's FMI variables: per-wheel torque and steering outputs.

The schedule outputs are sampled at each communication point and held over
the step (FMI variability ``discrete``), which is what a master holds for
them: a schedule switching at a communication point is then exact. The
speed hold's ``drive_torque`` varies continuously with the chassis speed and
is declared so, for the master to predict it over the step like any
continuous signal.
"""

from __future__ import annotations

from fmu_common.ports import Port

from .speed_hold import DEFAULT_TORQUE_LIMIT

MAX_WHEELS = 12
SPEED_HOLD_PARAMETERS = ("speed_gain", "speed_integral_gain", "torque_limit", "hold_torque0")

PORTS: list[Port] = [
    *(
        Port(f"wheel{i}.{signal}", "output", unit, f"Wheel {i} {desc} of the schedules, sampled at each communication point",
             variability="discrete")
        for i in range(1, MAX_WHEELS + 1)
        for signal, unit, desc in (("torque", "N.m", "driving torque"), ("steer", "rad", "steering angle, positive to the left"))
    ),
    *(
        Port(f"wheel{i}.drive_torque", "output", "N.m",
             f"Wheel {i} driving torque with the speed hold: the schedule plus its share of the PI torque, continuous in time",
             depends_on=("vx",))
        for i in range(1, MAX_WHEELS + 1)
    ),
    Port("vx", "input", "m/s", "Chassis longitudinal speed, for the speed hold", 0.0),
    Port(
        "schedule", "parameter", "1",
        'Per-wheel schedules as JSON: {"wheels": [{"torque": {"times", "values", "interpolation"}, "steer": {...}, "hold": {...}}, ...],'
        ' "speed": {...}}; "speed" (target [m/s]) turns the speed hold on, "hold" is a wheel\'s share of its torque',
        "", variability="fixed", type="String",
    ),
    Port("speed_gain", "parameter", "N.s", "Speed hold proportional gain Kp [N m per m/s]", 0.0, variability="fixed"),
    Port("speed_integral_gain", "parameter", "N", "Speed hold integral gain Ki [N m per m]", 0.0, variability="fixed"),
    Port("torque_limit", "parameter", "N.m", "Largest motor torque of the speed hold, per motor", DEFAULT_TORQUE_LIMIT, variability="fixed"),
    Port("hold_torque0", "parameter", "N.m", "Initial value of the speed hold's integral (the torque it starts from)", 0.0, variability="fixed"),
]

