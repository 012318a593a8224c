"""Path following by pure pursuit (Coulter 1992) for any steering geometry.

A path is a polyline through waypoints (X, Y) [m] in the world frame, followed
past its ends along its first and last segments. At a pose the follower finds
the reference point's place on the path (its arc length s, searched near the
place found before, so a path may cross itself), takes the goal point a
look-ahead distance L_d further along, and asks for the arc through the goal
tangent to the heading: curvature κ = 2 sin α / l, α the goal's bearing from
the heading and l its distance. A steered geometry turns κ into a command
(:func:`.steering.pursuit_command`); ``skid`` asks the yaw-rate hold for
κ v_x; ``crab`` points every wheel at the goal (command α), the heading held.

The errors are the CoG's, whatever the reference point: the cross-track
error is its signed distance from the path (positive when the rover is left
of it) and the heading error its heading minus the path's, in (-π, π].

Standard library only.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from .steering import pursuit_command, reference_x

MIN_SPACING = 1e-3  # [m] between consecutive waypoints: closer ones leave the path's direction undefined
SEARCH_WINDOW = 3.0  # look-ahead distances either side of the last place searched for the next one


class PathError(ValueError):
    """A path or a look-ahead the follower cannot use."""


@dataclass(frozen=True)
class Path:
    """A polyline through ``points`` ((X, Y) [m]), at least two, consecutive ones apart."""

    points: tuple[tuple[float, float], ...]
    arc: tuple[float, ...] = field(init=False, repr=False, compare=False)  # arc length [m] at every point

    def __post_init__(self) -> None:
        points = tuple((float(x), float(y)) for x, y in self.points)
        if len(points) < 2:
            raise PathError(f"a path needs at least two points, got {len(points)}")
        if not all(math.isfinite(c) for p in points for c in p):
            raise PathError("path points must be finite")
        arc = [0.0]
        for i, (a, b) in enumerate(zip(points, points[1:])):
            d = math.dist(a, b)
            if d < MIN_SPACING:
                raise PathError(f"path points {i} and {i + 1} are {d:.3g} m apart; expected distinct points at least {MIN_SPACING} m apart")
            arc.append(arc[-1] + d)
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "arc", tuple(arc))

    @property
    def length(self) -> float:
        return self.arc[-1]

    def check_lookahead(self, lookahead: float) -> None:
        """Raise :class:`PathError` unless 0 < ``lookahead`` < the path's length."""
        if not lookahead > 0.0:
            raise PathError(f"the look-ahead must be > 0 m, got {lookahead}")
        if lookahead >= self.length:
            raise PathError(f"the path is {self.length:.3g} m long, not longer than the look-ahead of {lookahead:.3g} m")

    def _segment(self, s: float) -> int:
        return min(max(bisect.bisect_right(self.arc, s) - 1, 0), len(self.points) - 2)

    def point_at(self, s: float) -> tuple[float, float]:
        """The point at arc length ``s`` [m], on the end segments' extensions outside [0, length]."""
        i = self._segment(s)
        (x0, y0), (x1, y1) = self.points[i], self.points[i + 1]
        u = (s - self.arc[i]) / (self.arc[i + 1] - self.arc[i])
        return x0 + u * (x1 - x0), y0 + u * (y1 - y0)

    def locate(self, x: float, y: float, near: float, window: float) -> tuple[float, float, float]:
        """(s [m], signed offset [m], path heading [rad]) of the point of the path closest to
        (x, y) among the segments within ``window`` [m] of arc length ``near``; the offset is
        positive to the left of the path."""
        first, last = self._segment(near - window), self._segment(near + window)
        best = None
        for i in range(first, last + 1):
            (x0, y0), (x1, y1) = self.points[i], self.points[i + 1]
            dx, dy = x1 - x0, y1 - y0
            length = self.arc[i + 1] - self.arc[i]
            u = ((x - x0) * dx + (y - y0) * dy) / (length * length)
            lo = -math.inf if i == 0 else 0.0
            hi = math.inf if i == len(self.points) - 2 else 1.0
            u = min(max(u, lo), hi)
            px, py = x0 + u * dx, y0 + u * dy
            distance = math.hypot(x - px, y - py)
            if best is None or distance < best[0]:
                offset = (dx * (y - py) - dy * (x - px)) / length
                best = (distance, self.arc[i] + u * length, offset, math.atan2(dy, dx))
        _, s, offset, heading = best
        return s, offset, heading


@dataclass(frozen=True)
class Pursuit:
    """What the follower asks for at one pose: the steering ``command`` [rad] (0 for skid),
    the ``yaw_rate`` [rad/s] for skid steering (else 0), the CoG's ``cross_track`` [m] and
    ``heading_error`` [rad], and ``progress``, the reference point's arc length [m]."""

    command: float
    yaw_rate: float
    cross_track: float
    heading_error: float
    progress: float


def wrapped(angle: float) -> float:
    """``angle`` [rad] in (-π, π]."""
    return angle - 2.0 * math.pi * math.ceil((angle - math.pi) / (2.0 * math.pi))


def pursue(path: Path, geometry: str, positions: Sequence[tuple[float, float]], lookahead: float, max_command: float,
           pose: tuple[float, float, float], vx: float, near: float) -> Pursuit:
    """Pure pursuit at ``pose`` (X, Y, yaw) and speed ``vx`` [m/s], the reference point last
    found at arc length ``near`` [m]."""
    X, Y, yaw = pose
    cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
    x_ref = reference_x(geometry, positions)
    px, py = X + x_ref * cos_yaw, Y + x_ref * sin_yaw
    window = SEARCH_WINDOW * lookahead
    s, _, _ = path.locate(px, py, near, window)
    gx, gy = path.point_at(s + lookahead)
    bearing = wrapped(math.atan2(gy - py, gx - px) - yaw)
    curvature = 2.0 * math.sin(bearing) / max(math.hypot(gx - px, gy - py), 1e-9)
    if geometry == "crab":
        command, yaw_rate = min(max(bearing, -max_command), max_command), 0.0
    elif geometry == "skid":
        command, yaw_rate = 0.0, curvature * vx
    else:
        command, yaw_rate = pursuit_command(geometry, curvature, positions, max_command), 0.0
    _, offset, heading = path.locate(X, Y, s - x_ref, window)
    return Pursuit(command, yaw_rate, offset, wrapped(yaw - heading), s)
