"""Procedural lunar terrain: craters and rocks drawn from published size-frequency
distributions, reproducibly from a seed (sources and their numbers: docs/terrain.md).

- Craters: the equilibrium population of small lunar craters, cumulative
  N(>D) = density * 1.54 D^-2 per m^2 (D in m): the D^-2 law (Trask 1966) at a
  fraction ``density`` of geometric saturation 1.54 D^-2 (Gault 1970); the
  observed equilibrium is "a few percent" of it (Minton et al. 2019), 3 % by
  default. Depth-to-diameter ratios are spread uniformly over 0.5..1.5 times
  the 0.061 measured for decimetre-to-metre craters at the Chang'E-4 site
  (Wu et al. 2021); rims scale with depth as for fresh craters (Pike 1977).
- Rocks: cumulative fractional area covered by rocks of diameter >= D,
  F(D) = k exp(-q D), q = 1.79 + 0.152 / k (Golombek & Rapp 1997; the same
  exponential form fits the Chang'E-3 site, Di et al. 2016, and lunar
  orbital counts, Li & Wu 2018). Default k = 0.0021, the rock abundance of
  the Chang'E-4 site (Wu et al. 2021). Heights are half the diameter.

Standard library only; the same seed gives the same field on every machine.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from .surface import FRESH_DEPTH_RATIO, FRESH_RIM_RATIO, Crater, Rock

GEOMETRIC_SATURATION = 1.54  # N(>D) D^2 at geometric saturation (Gault 1970)
SMALL_CRATER_DEPTH_RATIO = 0.061  # mean d/D of small craters at the Chang'E-4 site (Wu et al. 2021)


@dataclass(frozen=True)
class LunarField:
    """What to draw over ``area`` = (x_min, x_max, y_min, y_max) [m]."""

    seed: int
    area: tuple[float, float, float, float]
    crater_density: float = 0.03  # fraction of geometric saturation
    crater_diameters: tuple[float, float] = (1.0, 10.0)  # [m]
    rock_abundance: float = 0.0021  # k, cumulative fractional area of all rocks
    rock_diameters: tuple[float, float] = (0.1, 1.0)  # [m]

    def __post_init__(self) -> None:
        x0, x1, y0, y1 = self.area
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f"area must be (x_min, x_max, y_min, y_max) with x_max > x_min and y_max > y_min, got {self.area}")
        for name in ("crater_diameters", "rock_diameters"):
            low, high = getattr(self, name)
            if not 0.0 < low < high:
                raise ValueError(f"{name} must be (smallest, largest) with 0 < smallest < largest, got {(low, high)}")
        if not 0.0 <= self.crater_density <= 1.0:
            raise ValueError(f"crater_density must be within 0..1 (of geometric saturation), got {self.crater_density}")
        if not 0.0 <= self.rock_abundance < 1.0:
            raise ValueError(f"rock_abundance must be within 0..1, got {self.rock_abundance}")

    @property
    def surface_area(self) -> float:
        x0, x1, y0, y1 = self.area
        return (x1 - x0) * (y1 - y0)


def expected_craters(field: LunarField) -> float:
    low, high = field.crater_diameters
    return field.surface_area * field.crater_density * GEOMETRIC_SATURATION * (low**-2 - high**-2)


def _rock_count_density(k: float, diameter: float) -> float:
    """Rocks per m^2 per m of diameter: -dF/dD divided by one rock's area."""
    q = 1.79 + 0.152 / k
    return k * q * math.exp(-q * diameter) / (math.pi * diameter * diameter / 4.0)


def _rock_table(field: LunarField, points: int = 400) -> tuple[list[float], list[float]]:
    """Diameters on a log grid and the cumulative number of rocks per m^2 up to each."""
    low, high = field.rock_diameters
    grid = [low * (high / low) ** (i / (points - 1)) for i in range(points)]
    cumulative = [0.0]
    for a, b in zip(grid, grid[1:]):
        cumulative.append(cumulative[-1] + 0.5 * (b - a) * (_rock_count_density(field.rock_abundance, a)
                                                            + _rock_count_density(field.rock_abundance, b)))
    return grid, cumulative


def expected_rocks(field: LunarField) -> float:
    if field.rock_abundance == 0.0:
        return 0.0
    return field.surface_area * _rock_table(field)[1][-1]


def lunar_field(field: LunarField) -> list[Crater | Rock]:
    """The craters and rocks of ``field``: counts are the expected numbers, rounded."""
    rng = random.Random(field.seed)
    x0, x1, y0, y1 = field.area
    features: list[Crater | Rock] = []
    low, high = field.crater_diameters
    for _ in range(round(expected_craters(field))):
        u = rng.random()
        diameter = (low**-2 - u * (low**-2 - high**-2)) ** -0.5  # inverse of the truncated D^-2 law
        depth = SMALL_CRATER_DEPTH_RATIO * rng.uniform(0.5, 1.5)
        features.append(Crater(rng.uniform(x0, x1), rng.uniform(y0, y1), diameter, depth, FRESH_RIM_RATIO * depth / FRESH_DEPTH_RATIO))
    n_rocks = round(expected_rocks(field))
    if n_rocks:
        grid, cumulative = _rock_table(field)
        total = cumulative[-1]
        for _ in range(n_rocks):
            target = rng.random() * total
            i = min(max(1, next(j for j, c in enumerate(cumulative) if c >= target)), len(grid) - 1)
            frac = (target - cumulative[i - 1]) / (cumulative[i] - cumulative[i - 1]) if cumulative[i] > cumulative[i - 1] else 0.0
            diameter = grid[i - 1] + frac * (grid[i] - grid[i - 1])
            features.append(Rock(rng.uniform(x0, x1), rng.uniform(y0, y1), diameter))
    return features
