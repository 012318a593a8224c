"""The driver-schedule unit's FMI variables: per-wheel torque and steering outputs.

The schedule outputs are sampled at each communication point and held over
the step (FMI variability ``discrete``), which is what a master holds for
them: a schedule switching at a communication point is then exact. The
speed hold's ``drive_torque`` varies continuously with the chassis speed and
is declared so, for the master to predict it over the step like any
continuous signal; so do the path follower's ``drive_steer`` and errors,
functions of the chassis pose.
"""

from __future__ import annotations

from fmu_common.ports import Port

from .holds import DEFAULT_TORQUE_LIMIT
from .traction import DEFAULT_GAIN, DEFAULT_RATE, DEFAULT_SLIP_TARGET, FULL_GAIN_SPIN

MAX_WHEELS = 12
TABLE_POINTS = 16  # breakpoints of the schedules' Real-parameter form
INTERPOLATIONS = ("hold", "linear")  # the table's interpolation codes 0, 1


def table_variable(name: str, wheel: int | None = None, point: int | None = None) -> str:
    """The name of a parameter of the schedules' table: ``table.<name>``, ``table.wheel<i>.<name>``, ``...[k]``."""
    base = f"table.wheel{wheel}.{name}" if wheel is not None else f"table.{name}"
    return base if point is None else f"{base}[{point}]"

SPEED_HOLD_PARAMETERS = ("speed_gain", "speed_integral_gain", "torque_limit", "hold_torque0")
YAW_HOLD_PARAMETERS = ("yaw_rate_gain", "yaw_rate_integral_gain", "heading_gain")
DEFAULT_HEADING_GAIN = 0.5  # [1/s]
PATH_PARAMETERS = ("lookahead", "max_steer")
TRACTION_PARAMETERS = ("traction_control", "slip_target", "traction_control_rate", "traction_control_gain")
POSE_INPUTS = ("X", "Y", "yaw")
DEFAULT_LOOKAHEAD = 4.0  # [m]
DEFAULT_MAX_STEER = 0.7853981633974483  # [rad], 45 deg
PATH_OUTPUTS = {
    "cross_track_error": ("m", "Signed distance of the CoG from the path, positive to its left (0 without a path)"),
    "heading_error": ("rad", "Heading minus the path's heading at the CoG, in (-pi, pi] (0 without a path)"),
    "path_progress": ("m", "Arc length along the path of the follower's reference point (0 without a path)"),
    "yaw_rate_target": ("rad/s", "Target of the yaw-rate hold: the schedule's, or a skid-steered path's (0 without a yaw-rate hold)"),
}
_CLOSED_LOOP = ("vx", "vy", "yaw_rate", *POSE_INPUTS)
TRACTION_INPUTS = (("slip", "1", "longitudinal slip ratio"), ("omega", "rad/s", "spin rate"))  # per wheel
NEXT_EVENT = "next_event_time"
NO_EVENT = 1e300  # [s] next_event_time without a breakpoint ahead and without a stop time

PORTS: list[Port] = [
    *(
        Port(f"wheel{i}.{signal}", "output", unit, f"Wheel {i} {desc} of the schedules, sampled at each communication point",
             variability="discrete")
        for i in range(1, MAX_WHEELS + 1)
        for signal, unit, desc in (("torque", "N.m", "driving torque"), ("steer", "rad", "steering angle, positive to the left"))
    ),
    *(
        Port(f"wheel{i}.drive_torque", "output", "N.m",
             f"Wheel {i} driving torque with the holds: the schedule plus its share of the speed hold's torque and its side's"
             " of the yaw-rate hold's, less the traction control's cut, continuous in time",
             depends_on=(*_CLOSED_LOOP, *(f"wheel{i}.{signal}" for signal, _, _ in TRACTION_INPUTS)))
        for i in range(1, MAX_WHEELS + 1)
    ),
    *(
        Port(f"wheel{i}.drive_steer", "output", "rad",
             f"Wheel {i} steering angle with the path follower (the schedule's without a path), continuous in time",
             depends_on=POSE_INPUTS)
        for i in range(1, MAX_WHEELS + 1)
    ),
    *(Port(name, "output", unit, desc, depends_on=_CLOSED_LOOP) for name, (unit, desc) in PATH_OUTPUTS.items()),
    Port(NEXT_EVENT, "output", "s",
         "Time of the schedules' next breakpoint after the current communication point (the stop time, or 1e300, when none"
         " is ahead): a master with variable steps ends a step there", variability="discrete"),
    *(Port(f"wheel{i}.{signal}", "input", unit, f"Wheel {i} {desc}, for the traction control", 0.0)
      for i in range(1, MAX_WHEELS + 1) for signal, unit, desc in TRACTION_INPUTS),
    Port("vx", "input", "m/s", "Chassis longitudinal speed, for the speed hold", 0.0),
    Port("vy", "input", "m/s", "Chassis lateral speed, for the speed hold of a crab-steered rover", 0.0),
    Port("yaw_rate", "input", "rad/s", "Chassis yaw rate, for the yaw-rate hold", 0.0),
    Port("X", "input", "m", "Chassis CoG position X, for the path follower", 0.0),
    Port("Y", "input", "m", "Chassis CoG position Y, for the path follower", 0.0),
    Port("yaw", "input", "rad", "Chassis heading, for the path follower", 0.0),
    Port(
        "schedule", "parameter", "1",
        'Per-wheel schedules as JSON: {"wheels": [{"torque": {"times", "values", "interpolation"}, "steer": {...}, "hold": {...},'
        ' "side": {...}}, ...], "speed": {...}, "yaw_rate": {...}, "path": {"points": [[X, Y], ...], "steering", "positions"}};'
        ' "speed" (target [m/s]) turns the speed hold on, "hold" is a wheel\'s share of its torque; "yaw_rate" (target [rad/s])'
        ' turns the yaw-rate hold on, "side" is a wheel\'s share of its torque (+1 right, -1 left); "path" is followed by pure'
        ' pursuit with the steering geometry of wheels at "positions" [m]',
        "", variability="fixed", type="String",
    ),
    Port(table_variable("points"), "parameter", "1",
         "Breakpoints used of the schedules' Real-parameter form (the table.* parameters), for tools that cannot set the"
         f" String 'schedule': 0 (default) plays 'schedule', 1 to {TABLE_POINTS} the table; both set is an error. The table's"
         " counts, codes and switches are Real parameters too, whole numbers: some tools set every parameter as a Real",
         0.0, variability="fixed"),
    *(Port(table_variable("time", point=k), "parameter", "s", f"Schedule table: breakpoint {k}, shared by every signal of the table"
           " (non-decreasing, finite)", 0.0, variability="fixed") for k in range(1, TABLE_POINTS + 1)),
    *(Port(table_variable(signal, i, k), "parameter", unit, f"Schedule table: wheel {i} {desc} at breakpoint {k}", 0.0,
           variability="fixed")
      for i in range(1, MAX_WHEELS + 1)
      for signal, unit, desc in (("torque", "N.m", "driving torque"), ("steer", "rad", "steering angle"))
      for k in range(1, TABLE_POINTS + 1)),
    *(Port(table_variable(f"{signal}_interpolation", i), "parameter", "1",
           f"Schedule table: wheel {i} {signal} between breakpoints, 0 held from each one, 1 linear", 0.0, variability="fixed")
      for i in range(1, MAX_WHEELS + 1) for signal in ("torque", "steer")),
    Port(table_variable("speed_hold"), "parameter", "1", "Schedule table: 1 turns the speed hold on, to the target table.speed[k]", 0.0,
         variability="fixed"),
    *(Port(table_variable("speed", point=k), "parameter", "m/s", f"Schedule table: speed-hold target at breakpoint {k}", 0.0,
           variability="fixed") for k in range(1, TABLE_POINTS + 1)),
    Port(table_variable("speed_interpolation"), "parameter", "1", "Schedule table: speed target between breakpoints, 0 held, 1 linear", 0.0,
         variability="fixed"),
    Port(table_variable("speed_along_wheels"), "parameter", "1", "Schedule table: 1 holds the speed along wheel 1's heading (crab steering)",
         0.0, variability="fixed"),
    *(Port(table_variable("hold_share", i), "parameter", "1", f"Schedule table: wheel {i}'s share of the speed hold's torque", 0.0,
           variability="fixed") for i in range(1, MAX_WHEELS + 1)),
    Port("speed_gain", "parameter", "N.s", "Speed hold proportional gain Kp [N m per m/s]", 0.0, variability="fixed"),
    Port("speed_integral_gain", "parameter", "N", "Speed hold integral gain Ki [N m per m]", 0.0, variability="fixed"),
    Port("torque_limit", "parameter", "N.m", "Largest motor torque of the speed hold, per motor", DEFAULT_TORQUE_LIMIT, variability="fixed"),
    Port("hold_torque0", "parameter", "N.m", "Initial value of the speed hold's integral (the torque it starts from)", 0.0, variability="fixed"),
    Port("yaw_rate_gain", "parameter", "N.m.s/rad", "Yaw-rate hold proportional gain [N m per rad/s]", 0.0, variability="fixed"),
    Port("yaw_rate_integral_gain", "parameter", "N.m/rad", "Yaw-rate hold integral gain [N m per rad]", 0.0, variability="fixed"),
    Port("heading_gain", "parameter", "1/s", "Yaw-rate hold: target increase per rad of heading behind the scheduled rate's integral",
         DEFAULT_HEADING_GAIN, variability="fixed"),
    Port("traction_control", "parameter", "1",
         "1 turns the traction control on: each wheel's drive_torque is cut while its slip ratio in the torque's direction runs"
         " past slip_target (a Real, whole number: some tools set every parameter as a Real)", 0.0, variability="fixed"),
    Port("slip_target", "parameter", "1", "Traction control: the slip ratio each wheel is held below", DEFAULT_SLIP_TARGET,
         variability="fixed"),
    Port("traction_control_rate", "parameter", "1/s",
         "Traction control: rate of the cut's integral, the fraction of the command cut per second per unit of slip past the target",
         DEFAULT_RATE, variability="fixed"),
    Port("traction_control_gain", "parameter", "1",
         "Traction control: the cut's proportional part, the fraction of the command cut per unit of slip past the target (fading"
         f" below a spin of {FULL_GAIN_SPIN:g} rad/s)", DEFAULT_GAIN, variability="fixed"),
    Port("lookahead", "parameter", "m", "Path follower's look-ahead distance along the path", DEFAULT_LOOKAHEAD, variability="fixed"),
    Port("max_steer", "parameter", "rad", "Largest steering command of the path follower", DEFAULT_MAX_STEER, variability="fixed"),
]

