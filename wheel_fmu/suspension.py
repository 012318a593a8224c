"""The suspension's elements (model §14): spring and damper, linear or from a table, and the bump and
rebound stops at the ends of the travel, and an active actuator. Standard library only.

Signs: the compression x = z_u - z_hub [m] is positive in bound (the wheel moving up towards the
body) and 0 at the static ride height; its rate v = vz_u - vz_hub [m/s] positive in bound too. Each
element's force [N] pushes the body up and the wheel down when positive, so the suspension force on
the chassis is F_s = W_s0 + spring(x) + damper(v) + stop(x) (+ an actuator's force, model §14).

A table is (x, f) pairs with x strictly increasing and f non-decreasing, through (0, 0): a spring's
force beyond the static load over the compression from the ride height, a damper's force over the
compression rate, bound positive, rebound negative (asymmetric as measured). Between the points it
is interpolated linearly, beyond them extrapolated along its end segments.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

MIN_TABLE_POINTS = 2
MAX_TABLE_POINTS = 16  # per table: the FMU's parameters spring.deflection[1..16] and so on
ORIGIN_TOLERANCE = 1e-9  # of the table's largest |f|: how close to (0, 0) the table must pass


@dataclass(frozen=True)
class ForceTable:
    """A piecewise-linear force law f(x) from its points (see the module docstring)."""

    x: tuple[float, ...]
    f: tuple[float, ...]

    @classmethod
    def of(cls, points: tuple[tuple[float, float], ...] | list[tuple[float, float]]) -> ForceTable:
        return cls(tuple(float(p[0]) for p in points), tuple(float(p[1]) for p in points))

    def __post_init__(self) -> None:
        x, f = self.x, self.f
        if len(x) != len(f):
            raise ValueError(f"expected as many forces as abscissae, got {len(f)} and {len(x)}")
        if not MIN_TABLE_POINTS <= len(x) <= MAX_TABLE_POINTS:
            raise ValueError(f"expected {MIN_TABLE_POINTS} to {MAX_TABLE_POINTS} points, got {len(x)}")
        for i in range(1, len(x)):
            if not x[i] > x[i - 1]:
                raise ValueError(f"expected strictly increasing abscissae, got {x[i]:g} after {x[i - 1]:g} (point {i + 1})")
            if not f[i] >= f[i - 1]:
                raise ValueError(f"expected non-decreasing forces (an element that resists), got {f[i]:g} after {f[i - 1]:g}"
                                 f" (point {i + 1})")
        at_zero = self.value(0.0)
        if abs(at_zero) > ORIGIN_TOLERANCE * max(abs(v) for v in f):
            raise ValueError(f"expected the table to pass through (0, 0) (0 at the static ride height, at rest), it gives {at_zero:g} N at 0")

    def segment(self, x: float) -> int:
        """The index i of the segment [x_i, x_i+1] that carries ``x`` (the end ones extended)."""
        return min(max(bisect.bisect_right(self.x, x) - 1, 0), len(self.x) - 2)

    def line(self, i: int) -> tuple[float, float]:
        """(slope, value at 0) of segment ``i``'s line: f = value + slope x on it."""
        slope = (self.f[i + 1] - self.f[i]) / (self.x[i + 1] - self.x[i])
        return slope, self.f[i] - slope * self.x[i]

    def value(self, x: float) -> float:
        """f(x) [N]."""
        i = self.segment(x)
        x0, x1, f0, f1 = self.x[i], self.x[i + 1], self.f[i], self.f[i + 1]
        return f0 + (f1 - f0) * (x - x0) / (x1 - x0)

    @property
    def points(self) -> tuple[tuple[float, float], ...]:
        return tuple(zip(self.x, self.f))


@dataclass(frozen=True)
class Stops:
    """Bump and rebound stops at ``bump_travel`` [m] of compression and ``rebound_travel`` [m] of
    extension from the ride height: beyond either, the force ``stiffness`` d^2 [N/m^2 * m^2] on the
    penetration d [m], pushing the wheel back into the travel."""

    bump_travel: float
    rebound_travel: float
    stiffness: float

    def __post_init__(self) -> None:
        if not (self.bump_travel > 0.0 and self.rebound_travel > 0.0):
            raise ValueError(f"expected a travel > 0 m both ways, got bump {self.bump_travel:g} m and rebound {self.rebound_travel:g} m")
        if not self.stiffness >= 0.0:
            raise ValueError(f"expected a stop stiffness >= 0 N/m^2, got {self.stiffness:g}")

    def penetration(self, compression: float) -> float:
        """How far [m] ``compression`` lies beyond a stop: > 0 into the bump stop, < 0 into the rebound stop, else 0."""
        if compression > self.bump_travel:
            return compression - self.bump_travel
        if compression < -self.rebound_travel:
            return compression + self.rebound_travel
        return 0.0

    def force(self, compression: float) -> float:
        """The stops' force [N] (bump positive, rebound negative)."""
        d = self.penetration(compression)
        return self.stiffness * d * abs(d)

    def slope(self, compression: float) -> float:
        """d force / d compression [N/m]."""
        return 2.0 * self.stiffness * abs(self.penetration(compression))


@dataclass(frozen=True)
class Actuator:
    """An active suspension's force actuator in parallel with spring and damper (model §14): its force u [N]
    follows the command through a first-order lag ``lag`` [s] within |u| <= ``force_max`` [N]; it draws
    P = max(u v_ext, 0) / ``efficiency`` + ``idle_power`` [W], v_ext the suspension's extension rate
    [m/s] (u v_ext > 0: the actuator does work; the work done on it is not recovered)."""

    force_max: float
    lag: float
    efficiency: float
    idle_power: float

    def __post_init__(self) -> None:
        if not self.force_max >= 0.0:
            raise ValueError(f"expected an actuator force limit >= 0 N, got {self.force_max:g}")
        if not self.lag > 0.0:
            raise ValueError(f"expected an actuator lag > 0 s, got {self.lag:g}")
        if not 0.0 < self.efficiency <= 1.0:
            raise ValueError(f"expected an actuator efficiency in (0, 1], got {self.efficiency:g}")
        if not self.idle_power >= 0.0:
            raise ValueError(f"expected an actuator idle power >= 0 W, got {self.idle_power:g}")

    @property
    def fitted(self) -> bool:
        return self.force_max > 0.0

    def target(self, command: float) -> float:
        """The force [N] the lag tends to: the command within the limit."""
        return min(max(command, -self.force_max), self.force_max)

    def after(self, force: float, command: float, h: float) -> float:
        """The force [N] ``h`` [s] after ``force`` under a held ``command``."""
        target = self.target(command)
        return target + (force - target) * math.exp(-h / self.lag)

    def mean(self, force: float, command: float, h: float) -> float:
        """The mean force [N] over those ``h`` [s]."""
        target = self.target(command)
        ratio = h / self.lag
        share = -math.expm1(-ratio) / ratio if ratio > 1e-8 else 1.0 - 0.5 * ratio
        return target + (force - target) * share

    def power(self, force: float, extension_rate: float) -> float:
        """The power it draws [W] at ``force`` [N] and the suspension's ``extension_rate`` [m/s]."""
        return max(force * extension_rate, 0.0) / self.efficiency + self.idle_power
