"""The terrain surface H(X, Y) [m] over the horizontal map (model §7), and its soil map.

A terrain is a sum of components: planes of a given grade, features across
the path along a direction (ramps, steps, bumps), craters and rocks, and
height maps on regular grids. Standard library only (the terrain FMU runs on
it); :mod:`terrain_fmu.procedural` draws lunar crater and rock fields, and the
orchestrator reads height-map files into :class:`HeightMap`.

Every component is continuous except the step, whose edge crossings along a
ray :meth:`Terrain.jumps` reports, so that the rim envelope of
:mod:`terrain_fmu.ground` stays continuous over it.

Angles in rad, lengths in m. ``direction`` angles are azimuths in the map,
counter-clockwise from the X axis (the yaw convention of model §1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

# Fresh simple craters (Pike 1977): depth 0.196 D, rim height 0.036 D.
FRESH_DEPTH_RATIO = 0.196
FRESH_RIM_RATIO = 0.036
# The raised rim decays as (R/rho)^3 (ejecta thickness, McGetchin et al. 1973),
# cut off at this many crater radii and shifted so that it reaches 0 there.
RIM_EXTENT = 3.0
_CELL = 4.0  # [m] bucket size of the spatial index of craters and rocks


def _precompute(component) -> None:
    """Cache the direction's unit vector and the slope on a frozen component (not fields: no effect on
    equality or the JSON form)."""
    object.__setattr__(component, "_ux", math.cos(component.direction))
    object.__setattr__(component, "_uy", math.sin(component.direction))
    object.__setattr__(component, "_slope", math.tan(getattr(component, "grade", 0.0)))


@dataclass(frozen=True)
class Plane:
    """A uniform grade rising at ``grade`` [rad] toward azimuth ``direction``; 0 at ``origin``."""

    grade: float
    direction: float = 0.0
    origin: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if not abs(self.grade) < math.pi / 4:
            raise ValueError(f"grade must be within +-45 deg, got {math.degrees(self.grade):.6g} deg")
        _precompute(self)

    def height(self, X: float, Y: float) -> float:
        return self._slope * ((X - self.origin[0]) * self._ux + (Y - self.origin[1]) * self._uy)


@dataclass(frozen=True)
class Ramp:
    """Along ``direction``: flat, then rising at ``grade`` over ``length`` from ``start``, then flat at the top."""

    start: float
    length: float
    grade: float
    direction: float = 0.0

    def __post_init__(self) -> None:
        if not abs(self.grade) < math.pi / 4:
            raise ValueError(f"grade must be within +-45 deg, got {math.degrees(self.grade):.6g} deg")
        if not self.length > 0.0:
            raise ValueError(f"length must be positive, got {self.length}")
        _precompute(self)

    def height(self, X: float, Y: float) -> float:
        s = X * self._ux + Y * self._uy - self.start
        return self._slope * min(max(s, 0.0), self.length)


@dataclass(frozen=True)
class Step:
    """A step of ``height`` (negative: down) at distance ``position`` along ``direction``, edge across it."""

    position: float
    height_: float
    direction: float = 0.0

    def __post_init__(self) -> None:
        _precompute(self)

    def height(self, X: float, Y: float) -> float:
        return self.height_ if X * self._ux + Y * self._uy >= self.position else 0.0

    def crossing(self, X: float, Y: float, ex: float, ey: float) -> float | None:
        """Where the ray (X, Y) + s (ex, ey) meets the edge, as s; None if parallel."""
        ux, uy = self._ux, self._uy
        rate = ex * ux + ey * uy
        if rate == 0.0:
            return None
        return (self.position - X * ux - Y * uy) / rate


@dataclass(frozen=True)
class Bump:
    """A cosine bump (or dip, negative ``height_``) across the path: ``length`` long from ``start`` along ``direction``."""

    start: float
    length: float
    height_: float
    direction: float = 0.0

    def __post_init__(self) -> None:
        if not self.length > 0.0:
            raise ValueError(f"length must be positive, got {self.length}")
        _precompute(self)

    def height(self, X: float, Y: float) -> float:
        s = X * self._ux + Y * self._uy - self.start
        if s <= 0.0 or s >= self.length:
            return 0.0
        return 0.5 * self.height_ * (1.0 - math.cos(2.0 * math.pi * s / self.length))


@dataclass(frozen=True)
class Crater:
    """A bowl with a raised rim: rim crest at radius D/2, floor ``depth_ratio`` D below the
    surroundings, crest ``rim_ratio`` D above; fresh simple-crater ratios by default."""

    x: float
    y: float
    diameter: float
    depth_ratio: float = FRESH_DEPTH_RATIO
    rim_ratio: float = FRESH_RIM_RATIO

    def __post_init__(self) -> None:
        if not self.diameter > 0.0:
            raise ValueError(f"crater diameter must be positive, got {self.diameter}")
        if not 0.0 <= self.depth_ratio <= 0.5 or not 0.0 <= self.rim_ratio <= 0.2:
            raise ValueError(f"crater depth_ratio must be within 0..0.5 and rim_ratio within 0..0.2, got {self.depth_ratio}, {self.rim_ratio}")

    @property
    def reach(self) -> float:
        """Radius beyond which the crater leaves the surface unchanged."""
        return RIM_EXTENT * self.diameter / 2.0

    def height(self, X: float, Y: float) -> float:
        R = self.diameter / 2.0
        rho2 = ((X - self.x) ** 2 + (Y - self.y) ** 2) / (R * R)
        rim = self.rim_ratio * self.diameter
        if rho2 <= 1.0:
            depth = self.depth_ratio * self.diameter
            return (depth + rim) * rho2 - depth
        if rho2 >= RIM_EXTENT * RIM_EXTENT:
            return 0.0
        floor = RIM_EXTENT**-3
        return rim * (rho2**-1.5 - floor) / (1.0 - floor)


@dataclass(frozen=True)
class Rock:
    """A half-ellipsoid rock of ``diameter`` at (x, y), ``height_`` tall (default half its diameter)."""

    x: float
    y: float
    diameter: float
    height_: float = -1.0

    def __post_init__(self) -> None:
        if not self.diameter > 0.0:
            raise ValueError(f"rock diameter must be positive, got {self.diameter}")
        if self.height_ < 0.0:
            object.__setattr__(self, "height_", 0.5 * self.diameter)

    @property
    def reach(self) -> float:
        return self.diameter / 2.0

    def height(self, X: float, Y: float) -> float:
        R = self.diameter / 2.0
        rho2 = ((X - self.x) ** 2 + (Y - self.y) ** 2) / (R * R)
        return self.height_ * math.sqrt(1.0 - rho2) if rho2 < 1.0 else 0.0


@dataclass(frozen=True)
class HeightMap:
    """Heights on a regular grid, ``heights[j][i]`` at (x0 + i dx, y0 + j dy), bilinear
    between the nodes and held at the nearest edge value outside the grid."""

    heights: tuple[tuple[float, ...], ...]
    dx: float
    dy: float
    x0: float = 0.0
    y0: float = 0.0

    def __post_init__(self) -> None:
        rows = self.heights
        if len(rows) < 2 or len(rows[0]) < 2 or any(len(r) != len(rows[0]) for r in rows):
            raise ValueError("a height map needs a rectangular grid of at least 2 x 2 heights")
        if not (self.dx > 0.0 and self.dy > 0.0 and math.isfinite(self.dx) and math.isfinite(self.dy)):
            raise ValueError(f"grid spacing must be positive and finite, got dx={self.dx}, dy={self.dy}")
        if not all(math.isfinite(h) for r in rows for h in r):
            raise ValueError("height map contains NaN or infinite heights")

    def height(self, X: float, Y: float) -> float:
        rows = self.heights
        nx, ny = len(rows[0]), len(rows)
        u = min(max((X - self.x0) / self.dx, 0.0), nx - 1.0)
        v = min(max((Y - self.y0) / self.dy, 0.0), ny - 1.0)
        i = min(int(u), nx - 2)
        j = min(int(v), ny - 2)
        fu, fv = u - i, v - j
        r0, r1 = rows[j], rows[j + 1]
        low = r0[i] + (r0[i + 1] - r0[i]) * fu
        high = r1[i] + (r1[i + 1] - r1[i]) * fu
        return low + (high - low) * fv


@dataclass(frozen=True)
class SoilRegion:
    """Soil parameters (by the wheel unit's ``soil.<name>``, SI) over the rectangle
    x_min <= X < x_max, y_min <= Y < y_max; the names it leaves out keep the soil outside."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    soil: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (self.x_max > self.x_min and self.y_max > self.y_min):
            raise ValueError(f"a soil region needs x_max > x_min and y_max > y_min, got {self}")

    def contains(self, X: float, Y: float) -> bool:
        return self.x_min <= X < self.x_max and self.y_min <= Y < self.y_max


_KINDS: dict[str, type] = {"plane": Plane, "ramp": Ramp, "step": Step, "bump": Bump, "crater": Crater, "rock": Rock, "height_map": HeightMap}


@dataclass(frozen=True)
class Terrain:
    """The sum of ``components``. Craters and rocks sit in a bucket grid, so a query
    visits only those near the point."""

    components: tuple[Any, ...] = ()
    soil_regions: tuple[SoilRegion, ...] = ()  # later regions win where they overlap
    _global: tuple[Any, ...] = field(init=False, repr=False, compare=False)
    _steps: tuple[Step, ...] = field(init=False, repr=False, compare=False)
    _buckets: dict[tuple[int, int], tuple[Any, ...]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        local = [c for c in self.components if isinstance(c, (Crater, Rock))]
        object.__setattr__(self, "_global", tuple(c for c in self.components if not isinstance(c, (Crater, Rock))))
        object.__setattr__(self, "_steps", tuple(c for c in self.components if isinstance(c, Step)))
        buckets: dict[tuple[int, int], list[Any]] = {}
        for c in local:
            reach = c.reach
            for i in range(math.floor((c.x - reach) / _CELL), math.floor((c.x + reach) / _CELL) + 1):
                for j in range(math.floor((c.y - reach) / _CELL), math.floor((c.y + reach) / _CELL) + 1):
                    buckets.setdefault((i, j), []).append(c)
        object.__setattr__(self, "_buckets", {k: tuple(v) for k, v in buckets.items()})

    @property
    def is_flat(self) -> bool:
        """No relief (the soil may still vary)."""
        return not self.components

    @property
    def is_planar(self) -> bool:
        """Inclined planes only: no relief features and one soil everywhere (nothing the rover meets suddenly)."""
        return all(isinstance(c, Plane) for c in self.components) and not self.soil_regions

    def soil_at(self, X: float, Y: float, outside: dict[str, float]) -> dict[str, float]:
        """The soil parameters at (X, Y): ``outside`` overridden by the last region holding the point."""
        for region in reversed(self.soil_regions):
            if region.contains(X, Y):
                return {**outside, **region.soil}
        return outside

    def height(self, X: float, Y: float) -> float:
        """H(X, Y) [m]; nan off the finite map."""
        if not (math.isfinite(X) and math.isfinite(Y)):
            return math.nan
        h = 0.0
        for c in self._global:
            h += c.height(X, Y)
        for c in self._buckets.get((math.floor(X / _CELL), math.floor(Y / _CELL)), ()):
            h += c.height(X, Y)
        return h

    def jumps(self, X: float, Y: float, ex: float, ey: float, reach: float) -> list[float]:
        """Distances s in (-reach, reach) along the ray (X, Y) + s (ex, ey) where the surface jumps."""
        out = []
        for step in self._steps:
            s = step.crossing(X, Y, ex, ey)
            if s is not None and -reach < s < reach:
                out.append(s)
        return out

    # --- JSON form (the terrain FMU's ``terrain`` parameter) -----------------

    def as_dict(self) -> dict[str, Any]:
        data: dict[str, Any] = {"components": [component_as_dict(c) for c in self.components]}
        if self.soil_regions:
            data["soil_regions"] = [{"region": [r.x_min, r.x_max, r.y_min, r.y_max], "soil": r.soil} for r in self.soil_regions]
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Terrain:
        regions = tuple(SoilRegion(*r["region"], dict(r["soil"])) for r in data.get("soil_regions", ()))
        return cls(tuple(component_from_dict(c) for c in data.get("components", ())), regions)


def component_as_dict(c: Any) -> dict[str, Any]:
    kind = next(k for k, t in _KINDS.items() if isinstance(c, t))
    values = {name.rstrip("_"): getattr(c, name) for name in c.__dataclass_fields__}
    if kind == "height_map":
        values["heights"] = [list(r) for r in c.heights]
    if kind == "plane":
        values["origin"] = list(c.origin)
    return {"kind": kind, **values}


def component_from_dict(data: dict[str, Any]) -> Any:
    values = dict(data)
    kind = values.pop("kind")
    cls = _KINDS[kind]
    names = set(cls.__dataclass_fields__)
    args = {(k + "_" if k + "_" in names else k): v for k, v in values.items()}
    if kind == "height_map":
        args["heights"] = tuple(tuple(float(h) for h in r) for r in args["heights"])
    if kind == "plane" and "origin" in args:
        args["origin"] = tuple(args["origin"])
    return cls(**args)
