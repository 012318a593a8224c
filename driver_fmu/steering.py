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
- ``crab``: every wheel at δ.

Standard library only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

GEOMETRIES = ("front", "double", "ackermann", "double_ackermann", "crab")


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
