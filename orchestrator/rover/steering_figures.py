"""Figures of a steered run: the trajectory with the wheel tracks and the wheels' steering
drawn along it, the per-wheel motor energy and torque, and a followed path's errors."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from chassis_fmu.dynamics import wheel_label

from ..cosim.results import RunResult
from .figures import DEG, _has, _save, _wheel_style, wheel_tracks

SNAPSHOTS = 12  # rover outlines drawn along the trajectory
WHEEL_DRAWN = 0.9  # [m] length of a wheel's heading mark


def _motor_energy(result: RunResult, i: int) -> np.ndarray:
    """Cumulative energy wheel i's motor delivered [J], trapezoids of T omega."""
    power = result[f"wheel{i}.torque"] * result[f"wheel{i}.omega"]
    return np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(result.time))])


def plot_steering_run(result: RunResult, positions: Sequence[tuple[float, float]], out_dir: str | Path, title: str = "",
                      path: Sequence[tuple[float, float]] | None = None) -> list[Path]:
    """``steering.png`` (path, CoG, wheel tracks, rover outlines with each wheel's heading),
    ``wheel_energy.png`` and, with a path, ``path_errors.png``; returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = len(positions)
    written = []
    if all(_has(result, f"chassis.{v}") for v in ("X", "Y", "yaw")):
        fig, ax = plt.subplots(figsize=(8, 7))
        if path is not None:
            px, py = zip(*path)
            ax.plot(px, py, "--", color="0.5", lw=1.5, label="path")
        for i, (tx, ty) in enumerate(wheel_tracks(result, positions), start=1):
            ax.plot(tx, ty, lw=0.8, alpha=0.8, **_wheel_style(i, n))
        ax.plot(result["chassis.X"], result["chassis.Y"], color="tab:red", lw=1.5, label="CoG")
        xs = np.array([p[0] for p in positions])
        ys = np.array([p[1] for p in positions])
        outline = np.array([[xs.max(), ys.max()], [xs.max(), ys.min()], [xs.min(), ys.min()], [xs.min(), ys.max()], [xs.max(), ys.max()]])
        for k in np.linspace(0, len(result.time) - 1, SNAPSHOTS).astype(int):
            X, Y, yaw = (float(result[f"chassis.{v}"][k]) for v in ("X", "Y", "yaw"))
            c, s = np.cos(yaw), np.sin(yaw)
            ax.plot(X + c * outline[:, 0] - s * outline[:, 1], Y + s * outline[:, 0] + c * outline[:, 1], color="0.3", lw=0.6)
            for i, (x, y) in enumerate(positions, start=1):
                steer = float(result[f"wheel{i}.steer"][k]) if _has(result, f"wheel{i}.steer") else 0.0
                wx, wy = X + c * x - s * y, Y + s * x + c * y
                dx, dy = 0.5 * WHEEL_DRAWN * np.cos(yaw + steer), 0.5 * WHEEL_DRAWN * np.sin(yaw + steer)
                ax.plot([wx - dx, wx + dx], [wy - dy, wy + dy], color="k", lw=2.0, solid_capstyle="butt")
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{title} — wheel tracks and steering (outlines every {result.time[-1] / (SNAPSHOTS - 1):.3g} s)".strip(" —"))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        written.append(_save(fig, out / "steering.png"))
    wheels = [i for i in range(1, n + 1) if _has(result, f"wheel{i}.torque") and _has(result, f"wheel{i}.omega")]
    if wheels:
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 7))
        energy = {i: _motor_energy(result, i) for i in wheels}
        for i in wheels:
            top.plot(result.time, energy[i] / 1e3, label=f"{i}: {wheel_label(i, n)}", **_wheel_style(i, n))
        top.set_xlabel("time [s]")
        top.set_ylabel("motor energy [kJ]")
        top.grid(True, alpha=0.3)
        top.legend(fontsize="small", ncol=2)
        top.set_title(f"{title} — motor energy and peak torque per wheel".strip(" —"))
        labels = [f"{i}\n{wheel_label(i, n)}" for i in wheels]
        bottom.bar(np.arange(len(wheels)) - 0.2, [energy[i][-1] / 1e3 for i in wheels], 0.4, label="energy [kJ]", color="tab:blue")
        twin = bottom.twinx()
        twin.bar(np.arange(len(wheels)) + 0.2, [float(np.max(np.abs(result[f"wheel{i}.torque"]))) for i in wheels], 0.4,
                 label="peak |torque| [N m]", color="tab:orange")
        bottom.set_xticks(range(len(wheels)), labels, fontsize="small")
        bottom.set_ylabel("motor energy [kJ]")
        twin.set_ylabel("peak |torque| [N m]")
        bottom.grid(True, axis="y", alpha=0.3)
        handles = bottom.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        bottom.legend(handles, [h.get_label() for h in handles], fontsize="small", loc="lower center")
        written.append(_save(fig, out / "wheel_energy.png"))
    if _has(result, "driver.cross_track_error"):
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        top.plot(result.time, result["driver.cross_track_error"], color="tab:blue")
        top.set_ylabel("cross-track error [m] (left +)")
        bottom.plot(result.time, result["driver.heading_error"] * DEG, color="tab:blue")
        bottom.set_ylabel("heading error [deg]")
        bottom.set_xlabel("time [s]")
        top.set_title(f"{title} — path following".strip(" —"))
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
        written.append(_save(fig, out / "path_errors.png"))
    return written
