"""Height maps from files: NumPy ``.npy``, CSV grids and 16-bit grayscale PNG.

Row j of the file holds the heights at Y = y0 + j dy, column i those at
X = x0 + i dx, for every format. Heights are ``height_scale`` * value +
``height_offset`` [m] (a PNG stores counts 0..65535, so it needs a scale).
Problems raise :class:`HeightMapError` naming the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from terrain_fmu.surface import HeightMap

FORMATS = (".npy", ".csv", ".png")


class HeightMapError(ValueError):
    def __init__(self, file: Path, expected: str) -> None:
        self.file = file
        super().__init__(f"{file}: {expected}")


def read_grid(file: Path) -> np.ndarray:
    """The 2-D array of values in ``file`` (by its extension)."""
    suffix = file.suffix.lower()
    if suffix not in FORMATS:
        raise HeightMapError(file, f"expected a height map as {', '.join(FORMATS)}, got {suffix or 'no extension'}")
    if not file.is_file():
        raise HeightMapError(file, "no such height-map file")
    try:
        if suffix == ".npy":
            grid = np.load(file, allow_pickle=False)
        elif suffix == ".csv":
            grid = np.loadtxt(file, delimiter=",", ndmin=2)
        else:
            from PIL import Image

            with Image.open(file) as image:
                if image.mode not in ("I;16", "I;16B", "I;16L", "I"):
                    raise HeightMapError(file, f"expected a 16-bit grayscale PNG, got mode {image.mode}")
                grid = np.asarray(image, dtype=float)
    except HeightMapError:
        raise
    except Exception as exc:  # numpy and Pillow raise many kinds for a bad file
        raise HeightMapError(file, f"cannot be read as {suffix}: {type(exc).__name__}: {exc}") from None
    if grid.ndim != 2:
        raise HeightMapError(file, f"expected a 2-D grid of heights, got an array of shape {grid.shape}")
    if not np.issubdtype(grid.dtype, np.number) or np.issubdtype(grid.dtype, np.complexfloating):
        raise HeightMapError(file, f"expected real numbers, got {grid.dtype}")
    if grid.shape[0] < 2 or grid.shape[1] < 2:
        raise HeightMapError(file, f"expected at least 2 x 2 heights, got {grid.shape[0]} x {grid.shape[1]}")
    grid = grid.astype(float)
    bad = np.argwhere(~np.isfinite(grid))
    if len(bad):
        j, i = bad[0]
        raise HeightMapError(file, f"{len(bad)} heights are NaN or infinite, the first at row {j}, column {i}")
    return grid


def load_height_map(file: str | Path, *, dx: float, dy: float, origin: tuple[float, float] = (0.0, 0.0),
                    height_scale: float = 1.0, height_offset: float = 0.0) -> HeightMap:
    """The height map in ``file`` on a grid of spacing ``dx``, ``dy`` [m] from ``origin``."""
    file = Path(file)
    with np.errstate(over="ignore", invalid="ignore"):
        grid = read_grid(file) * height_scale + height_offset
    if not np.isfinite(grid).all():
        raise HeightMapError(file, f"height_scale {height_scale:g} and height_offset {height_offset:g} make heights overflow")
    try:
        return HeightMap(tuple(tuple(row) for row in grid.tolist()), dx, dy, *origin)
    except ValueError as exc:
        raise HeightMapError(file, str(exc)) from None
