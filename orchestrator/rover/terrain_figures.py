"""Figures of a run on a terrain: the relief with the CoG path and the wheel tracks,
elevation and grade along the path, drive power and energy per metre, and an
animation of the rover crossing the terrain."""

from __future__ import annotations

import math
import shutil
from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import animation
from matplotlib.colors import LightSource

from terrain_fmu.surface import Terrain

from ..cosim.results import RunResult
from .figures import DEG, _save, wheel_tracks

RELIEF_POINTS = 300  # grid nodes along the longer side of the relief
MARGIN = 5.0  # [m] around the path


def height_grid(terrain: Terrain, x_range: tuple[float, float], y_range: tuple[float, float],
                points: int = RELIEF_POINTS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X, Y, H) on a grid over the ranges, ``points`` nodes along the longer side."""
    (x0, x1), (y0, y1) = x_range, y_range
    step = max(x1 - x0, y1 - y0) / (points - 1)
    xs = np.arange(x0, x1 + 0.5 * step, step)
    ys = np.arange(y0, y1 + 0.5 * step, step)
    heights = np.array([[terrain.height(float(x), float(y)) for x in xs] for y in ys])
    return xs, ys, heights


def _extent(result: RunResult, positions: Sequence[tuple[float, float]]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The map window around the wheel tracks, no narrower than half its length either way."""
    tracks = wheel_tracks(result, positions)
    xs = np.concatenate([t[0] for t in tracks])
    ys = np.concatenate([t[1] for t in tracks])
    x0, x1 = float(xs.min()) - MARGIN, float(xs.max()) + MARGIN
    y0, y1 = float(ys.min()) - MARGIN, float(ys.max()) + MARGIN
    width = max(x1 - x0, 0.5 * (y1 - y0))
    height = max(y1 - y0, 0.5 * (x1 - x0))
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return (cx - width / 2, cx + width / 2), (cy - height / 2, cy + height / 2)


def _relief(ax, terrain: Terrain, x_range, y_range):
    xs, ys, heights = height_grid(terrain, x_range, y_range)
    dx = xs[1] - xs[0] if len(xs) > 1 else 1.0
    shade = LightSource(azdeg=315, altdeg=35).shade(heights, cmap=plt.get_cmap("gist_earth"), vert_exag=3.0, blend_mode="soft", dx=dx, dy=dx)
    ax.imshow(shade, extent=(xs[0], xs[-1], ys[0], ys[-1]), origin="lower", interpolation="bilinear")
    mappable = plt.cm.ScalarMappable(cmap="gist_earth", norm=plt.Normalize(float(heights.min()), float(heights.max())))
    return mappable


def plot_terrain_run(result: RunResult, terrain: Terrain, positions: Sequence[tuple[float, float]], out_dir: str | Path,
                     title: str = "") -> list[Path]:
    """``terrain.png``, ``elevation.png`` and, with the motor torques recorded, ``drive_power.png``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not all(f"chassis.{v}" in result.signals for v in ("X", "Y", "yaw")):
        return []
    distance = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(result["chassis.X"]), np.diff(result["chassis.Y"])))])
    written = [_relief_figure(result, terrain, positions, out / "terrain.png", title),
               _elevation_figure(result, terrain, distance, out / "elevation.png", title)]
    power_signals = [(f"wheel{i}.torque", f"wheel{i}.omega") for i in range(1, len(positions) + 1)]
    if all(a in result.signals and b in result.signals for a, b in power_signals):
        power = np.sum([result[a] * result[b] for a, b in power_signals], axis=0)
        written.append(_power_figure(result.time, power, distance, out / "drive_power.png", title))
    return written


def _relief_figure(result: RunResult, terrain: Terrain, positions, path: Path, title: str) -> Path:
    x_range, y_range = _extent(result, positions)
    fig, ax = plt.subplots(figsize=(9, 6))
    mappable = _relief(ax, terrain, x_range, y_range)
    for i, (tx, ty) in enumerate(wheel_tracks(result, positions), start=1):
        ax.plot(tx, ty, color="white", lw=0.6, alpha=0.8, label="wheel tracks" if i == 1 else None)
    ax.plot(result["chassis.X"], result["chassis.Y"], color="tab:red", lw=1.5, label="CoG path")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_aspect("equal")
    fig.colorbar(mappable, ax=ax, label="terrain height H [m]", fraction=0.03, pad=0.02)
    ax.legend(loc="upper left", fontsize="small")
    ax.set_title(f"{title} — terrain, path and wheel tracks".strip(" —"))
    return _save(fig, path)


def _elevation_figure(result: RunResult, terrain: Terrain, distance: np.ndarray, path: Path, title: str) -> Path:
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    if "terrain.ground_z" in result.signals:
        ax1.plot(distance, result["terrain.ground_z"], color="tab:brown", label="ground plane under the CoG")
    ax1.plot(distance, [terrain.height(float(x), float(y)) for x, y in zip(result["chassis.X"], result["chassis.Y"])],
             color="tab:gray", lw=0.8, label="terrain H at the CoG")
    ax1.set_ylabel("elevation [m]")
    ax1.legend(fontsize="small")
    for name, label, colour in (("grade_pitch", "grade ahead (uphill +)", "tab:blue"), ("grade_roll", "grade to the left (left up +)", "tab:orange")):
        if f"terrain.{name}" in result.signals:
            sign = -1.0 if name == "grade_pitch" else 1.0
            ax2.plot(distance, sign * result[f"terrain.{name}"] * DEG, label=label, color=colour)
    ax2.set_ylabel("ground grade [deg]")
    ax2.set_xlabel("distance along the path [m]")
    ax2.legend(fontsize="small")
    for a in (ax1, ax2):
        a.grid(True, alpha=0.3)
    ax1.set_title(f"{title} — elevation and grade along the path".strip(" —"))
    return _save(fig, path)


def _power_figure(time: np.ndarray, power: np.ndarray, distance: np.ndarray, path: Path, title: str) -> Path:
    energy = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(time))])
    per_metre = np.divide(energy, distance, out=np.full_like(energy, np.nan), where=distance > 1.0)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax1.plot(distance, power / 1e3, color="tab:red")
    ax1.set_ylabel("drive power Σ T ω [kW]")
    ax2.plot(distance, per_metre / 1e3, color="tab:purple")
    ax2.set_ylabel("energy per metre [kJ/m]")
    ax2.set_xlabel("distance along the path [m]")
    for a in (ax1, ax2):
        a.grid(True, alpha=0.3)
    ax1.set_title(f"{title} — drive power and energy per metre".strip(" —"))
    return _save(fig, path)


def animate_run(result: RunResult, terrain: Terrain | None, positions: Sequence[tuple[float, float]], path: str | Path, *,
                body: tuple[float, float] = (5.2, 3.6), frames: int = 150, fps: int = 15) -> Path:
    """An animation of the rover (body outline, wheels, path so far) over the terrain's relief, top view.

    ``path`` ending in ``.mp4`` needs ffmpeg (otherwise a ``.gif`` is written beside it, through Pillow).
    Returns the file written.
    """
    path = Path(path)
    if path.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        path = path.with_suffix(".gif")
    X, Y, yaw, t = result["chassis.X"], result["chassis.Y"], result["chassis.yaw"], result.time
    x_range, y_range = _extent(result, positions)
    fig, ax = plt.subplots(figsize=(8, 5.5))
    if terrain is not None:
        _relief(ax, terrain, x_range, y_range)
    ax.set_xlim(*x_range)
    ax.set_ylim(*y_range)
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    trail, = ax.plot([], [], color="tab:red", lw=1.2)
    outline, = ax.plot([], [], color="black", lw=1.5)
    wheels, = ax.plot([], [], "o", color="black", ms=5)
    stamp = ax.text(0.02, 0.95, "", transform=ax.transAxes, color="white", fontsize="small",
                    bbox={"facecolor": "black", "alpha": 0.5, "pad": 2})
    half_l, half_w = body[0] / 2.0, body[1] / 2.0
    corners = np.array([(half_l, half_w), (half_l, -half_w), (-half_l, -half_w), (-half_l, half_w), (half_l, half_w)])
    local = np.array(positions, dtype=float)
    picks = np.linspace(0, len(t) - 1, min(frames, len(t))).astype(int)

    def draw(k: int):
        i = picks[k]
        c, s = math.cos(yaw[i]), math.sin(yaw[i])
        rot = np.array([[c, -s], [s, c]])
        box = corners @ rot.T + (X[i], Y[i])
        ws = local @ rot.T + (X[i], Y[i])
        trail.set_data(X[: i + 1], Y[: i + 1])
        outline.set_data(box[:, 0], box[:, 1])
        wheels.set_data(ws[:, 0], ws[:, 1])
        stamp.set_text(f"t = {t[i]:6.1f} s   v_x = {result['chassis.vx'][i] * 3.6:5.2f} km/h")
        return trail, outline, wheels, stamp

    movie = animation.FuncAnimation(fig, draw, frames=len(picks), blit=True)
    writer = animation.FFMpegWriter(fps=fps) if path.suffix == ".mp4" else animation.PillowWriter(fps=fps)
    movie.save(path, writer=writer, dpi=80)
    plt.close(fig)
    return path
