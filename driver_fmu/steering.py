"""Steering geometries: each wheel's angle for a steering command (thesis §1.2).

The command δ [rad] is the angle of a virtual wheel at the centre of the
front axle (positive to the left). Wheel positions (x_i, y_i) are the
chassis' (x forward, y left, CoG at the origin), wheel 1 front-left.

- ``front``, ``double``: parallel steering as in the thesis (§5.3): the front
  axle at δ, and with ``double`` the rear axle at −δ; other axles straight.
- ``ackermann``: every wheel tangent to a circle about a centre on the rear
  axle's line, the front axle's centre at δ (so R = L / tan δ from the rear
  axle, L the front-to-rear axle distance); the middle axles steered as the
  geometry requires, the rear axle straight.
- ``double_ackermann``: the centre on the line x = (x_front − x_rear)/2 (the
  middle of the axles), front and rear axles steered opposite, an axle on
  that line straight; R = (L/2) / tan δ from it.
- ``crab``: every wheel at δ: the rover translates at δ to its heading.
- ``point_turn``: every wheel tangent to a circle about the CoG
  (−atan(x_i / y_i), whatever the command); driven opposite on the two sides
  (:func:`torque_sides`), the rover turns in place.
- ``skid``: no wheel steered; the rover turns by the torque difference between
  its sides.

A path follower (:mod:`.path`) asks for a curvature κ [1/m] of the path of a
reference point (:func:`reference_x`); :func:`pursuit_command` turns it into
the command δ = atan(L κ), L from that point to the front axle: the rear
axle's centre for ``ackermann`` and ``front`` (exact for the one, the
kinematic approximation of the thesis' parallel steering for the other), the
middle of the axles for ``double_ackermann`` and ``double``.

Standard library only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

GEOMETRIES = ("front", "double", "ackermann", "double_ackermann", "crab", "point_turn", "skid")
TORQUE_STEERED = ("point_turn", "skid")  # turned by the torque difference between the sides, not by a command


def _axles(positions: Sequence[tuple[float, float]]) -> tuple[float, float]:
    xs = [x for x, _ in positions]
    return max(xs), min(xs)


def _centre(geometry: str, command: float, positions: Sequence[tuple[float, float]]) -> tuple[float, float]:
    """The centre of rotation (x_c, y_c) of a single-centre geometry, y_c positive in a left turn."""
    x_front, x_rear = _axles(positions)
    x_c = x_rear if geometry == "ackermann" else 0.5 * (x_front + x_rear)
    return x_c, (x_front - x_c) / math.tan(command)


def wheel_angles(geometry: str, command: float, positions: Sequence[tuple[float, float]]) -> list[float]:
    """Steering angle [rad] of every wheel for the command ``command`` [rad], within +-90 deg."""
    if geometry not in GEOMETRIES:
        raise ValueError(f"steering geometry must be one of {', '.join(GEOMETRIES)}, got {geometry!r}")
    if geometry == "crab":
        return [command] * len(positions)
    if geometry == "skid":
        return [0.0] * len(positions)
    if geometry == "point_turn":
        return [-math.atan(x / y) for x, y in positions]
    if geometry in ("front", "double"):
        x_front, x_rear = _axles(positions)
        angles = []
        for x, _ in positions:
            if x == x_front:
                angles.append(command)
            elif x == x_rear and geometry == "double":
                angles.append(-command)
            else:
                angles.append(0.0)
        return angles
    if command == 0.0:
        return [0.0] * len(positions)
    x_c, y_c = _centre(geometry, command, positions)
    return [math.atan((x - x_c) / (y_c - y)) for x, y in positions]


def turning_radius(geometry: str, command: float, positions: Sequence[tuple[float, float]]) -> float:
    """The kinematic radius of the CoG's path [m] for a geometry with one centre of rotation
    (``ackermann``, ``double_ackermann``), positive in a left turn; inf when straight."""
    if geometry not in ("ackermann", "double_ackermann"):
        raise ValueError(f"{geometry!r} steering has no single centre of rotation")
    if command == 0.0:
        return math.inf
    x_c, y_c = _centre(geometry, command, positions)
    return math.copysign(math.hypot(x_c, y_c), y_c)


def torque_sides(positions: Sequence[tuple[float, float]]) -> list[float]:
    """+1 for a right wheel, -1 for a left one: the sign of its share of a left-turning
    torque difference."""
    return [-math.copysign(1.0, y) for _, y in positions]


def yaw_moment_arms(geometry: str, positions: Sequence[tuple[float, float]]) -> list[float]:
    """The arm [m] about the CoG of each wheel's tractive force: its distance to the CoG in a
    point turn (the wheel is tangent), its lateral offset |y| when skid steering."""
    if geometry not in TORQUE_STEERED:
        raise ValueError(f"{geometry!r} steering does not turn by torque")
    return [math.hypot(x, y) if geometry == "point_turn" else abs(y) for x, y in positions]


def reference_x(geometry: str, positions: Sequence[tuple[float, float]]) -> float:
    """Body x [m] of the point whose path a path follower steers: see the module's text;
    the CoG (0) for ``crab`` and ``skid``."""
    x_front, x_rear = _axles(positions)
    if geometry in ("ackermann", "front"):
        return x_rear
    if geometry in ("double_ackermann", "double"):
        return 0.5 * (x_front + x_rear)
    if geometry in ("crab", "skid"):
        return 0.0
    raise ValueError(f"{geometry!r} steering cannot follow a path")


def pursuit_command(geometry: str, curvature: float, positions: Sequence[tuple[float, float]], max_command: float) -> float:
    """The command [rad] that puts the reference point on a path of ``curvature`` [1/m]
    (positive to the left), within +-``max_command``."""
    x_front, _ = _axles(positions)
    command = math.atan((x_front - reference_x(geometry, positions)) * curvature)
    return min(max(command, -max_command), max_command)
