"""The ``[terrain]`` section of a scenario: the components of the surface, summed.

Arrays of tables, one per component kind (``[[terrain.plane]]``,
``[[terrain.ramp]]``, ``[[terrain.step]]``, ``[[terrain.bump]]``,
``[[terrain.crater]]``, ``[[terrain.rock]]``, ``[[terrain.height_map]]``,
``[[terrain.procedural]]``), and the soil map ``[[terrain.soil]]``; angles in
degrees, lengths in m. The README documents every key.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from terrain_fmu.procedural import LunarField, lunar_field
from terrain_fmu.surface import FRESH_DEPTH_RATIO, FRESH_RIM_RATIO, Bump, Crater, Plane, Ramp, Rock, SoilRegion, Step, Terrain

from ..rover.terrain import HeightMapError, load_height_map
from .tables import ScenarioError, Table

KINDS = ("plane", "ramp", "step", "bump", "crater", "rock", "height_map", "procedural")
MAX_GRADE_DEG = 45.0


def _grade(t: Table, name: str = "grade_deg") -> float:
    value = t.number(name, required=True)
    if not abs(value) < MAX_GRADE_DEG:
        raise t.error(name, f"expected a grade within +-{MAX_GRADE_DEG:g} deg (exclusive), got {value:g}")
    return math.radians(value)


def _direction(t: Table) -> float:
    return math.radians(t.number("direction_deg", 0.0))


def _height_map(t: Table, base: Path):
    name = t.string("file", required=True)
    file = Path(name) if Path(name).is_absolute() else base / name
    if t.has("spacing") and (t.has("dx") or t.has("dy")):
        raise t.error("spacing", "give either spacing or dx and dy, not both")
    spacing = t.number("spacing", None, positive=True)
    dx = t.number("dx", spacing, positive=True)
    dy = t.number("dy", spacing, positive=True)
    if dx is None or dy is None:
        raise t.error("spacing", "missing; expected the grid spacing [m] (spacing, or dx and dy)")
    origin = t.pair("origin", (0.0, 0.0))
    scale_required = file.suffix.lower() == ".png"
    scale = t.number("height_scale", None if scale_required else 1.0, required=scale_required)
    if scale == 0.0:
        raise t.error("height_scale", "expected a non-zero scale [m per stored unit]")
    offset = t.number("height_offset", 0.0)
    try:
        return load_height_map(file, dx=dx, dy=dy, origin=origin, height_scale=scale, height_offset=offset)
    except HeightMapError as exc:
        raise ScenarioError(t.file, t.key("file"), str(exc)) from None


def _procedural(t: Table) -> list[Any]:
    seed = t.integer("seed", required=True)
    area = t.pair("area", size=4)
    defaults = LunarField(0, (0.0, 1.0, 0.0, 1.0))
    try:
        field = LunarField(
            seed, area,
            crater_density=t.number("crater_density", defaults.crater_density, minimum=0.0, maximum=1.0),
            crater_diameters=t.pair("crater_diameters", defaults.crater_diameters),
            rock_abundance=t.number("rock_abundance", defaults.rock_abundance, minimum=0.0, maximum=0.5),
            rock_diameters=t.pair("rock_diameters", defaults.rock_diameters),
        )
    except ValueError as exc:
        raise ScenarioError(t.file, t.path, str(exc)) from None
    return lunar_field(field)


def _component(kind: str, t: Table, base: Path) -> list[Any]:
    if kind == "plane":
        return [Plane(_grade(t), _direction(t), t.pair("origin", (0.0, 0.0)))]
    if kind == "ramp":
        return [Ramp(t.number("start", required=True), t.number("length", required=True, positive=True), _grade(t), _direction(t))]
    if kind == "step":
        height = t.number("height", required=True)
        if abs(height) > 2.0:
            raise t.error("height", f"expected a step within +-2 m, got {height:g}")
        return [Step(t.number("position", required=True), height, _direction(t))]
    if kind == "bump":
        return [Bump(t.number("start", required=True), t.number("length", required=True, positive=True), t.number("height", required=True),
                     _direction(t))]
    if kind == "crater":
        return [Crater(t.number("x", required=True), t.number("y", required=True), t.number("diameter", required=True, positive=True),
                       t.number("depth_ratio", FRESH_DEPTH_RATIO, minimum=0.0, maximum=0.5),
                       t.number("rim_ratio", FRESH_RIM_RATIO, minimum=0.0, maximum=0.2))]
    if kind == "rock":
        diameter = t.number("diameter", required=True, positive=True)
        return [Rock(t.number("x", required=True), t.number("y", required=True), diameter,
                     t.number("height", 0.5 * diameter, positive=True, maximum=diameter * 2.0))]
    if kind == "height_map":
        return [_height_map(t, base)]
    return _procedural(t)


def read_terrain(section: Table, soil_values: Callable[[Table], dict[str, float]]) -> tuple[Terrain | None, dict[str, Any]]:
    """The terrain of a ``[terrain]`` table (None if it is empty) and a JSON-able summary of it.

    ``[[terrain.soil]]`` entries (a ``region = [x_min, x_max, y_min, y_max]``
    and soil keys) make its soil map; ``soil_values`` checks their soil keys.
    """
    base = section.file.parent
    components: list[Any] = []
    summary: dict[str, Any] = {}
    regions = []
    for entry in section.tables("soil"):
        bounds = entry.pair("region", size=4)
        values = soil_values(Table({k: v for k, v in entry.data.items() if k != "region"}, entry.path, entry.file))
        if not values:
            raise entry.error("region", "a soil region needs at least one soil key (cohesion, friction_angle_deg, k_phi, ...)")
        try:
            regions.append(SoilRegion(*bounds, values))
        except ValueError as exc:
            raise entry.error("region", str(exc)) from None
    if regions:
        summary["soil"] = [{"region": [r.x_min, r.x_max, r.y_min, r.y_max], **r.soil} for r in regions]
    for kind in KINDS:
        entries = section.tables(kind)
        for entry in entries:
            made = _component(kind, entry, base)
            entry.done()
            components += made
            if kind == "procedural":
                summary.setdefault("procedural", []).append(
                    {"craters": sum(isinstance(c, Crater) for c in made), "rocks": sum(isinstance(c, Rock) for c in made), **entry.data})
        if entries and kind != "procedural":
            summary[kind] = [e.data for e in entries]
    section.done()
    if not components and not regions:
        return None, {}
    return Terrain(tuple(components), tuple(regions)), summary
