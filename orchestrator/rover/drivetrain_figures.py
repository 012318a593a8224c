"""Figures of a run with a drivetrain (model §13): the battery over time and distance, the motors'
power and losses, and the power drawn along the path on the map."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection

from terrain_fmu.surface import Terrain

from ..cosim.results import RunResult
from .figures import _save, plt
from .terrain_figures import _extent, _relief


def distance_travelled(result: RunResult) -> np.ndarray:
    """Distance along the CoG's path at each sample [m]."""
    return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(result["chassis.X"]), np.diff(result["chassis.Y"])))])


def plot_drivetrain_run(result: RunResult, motored: Sequence[int], terrain: Terrain | None, positions: Sequence[tuple[float, float]],
                        out_dir: str | Path, title: str = "") -> list[Path]:
    """``battery.png`` (state of charge over time and distance, bus power, voltage), ``motor_power.png``
    (each motor's electrical power and losses) and ``power_map.png`` (the bus power along the path,
    on the terrain's relief where there is one)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if "battery.soc" not in result.signals or not all(f"chassis.{v}" in result.signals for v in ("X", "Y")):
        return []
    distance = distance_travelled(result)
    written = [_battery_figure(result, distance, out / "battery.png", title)]
    if all(f"motor{i}.power" in result.signals for i in motored):
        written.append(_motor_figure(result, motored, out / "motor_power.png", title))
    if "battery.bus_power" in result.signals:
        written.append(_power_map(result, terrain, positions, out / "power_map.png", title))
    return written


def _battery_figure(result: RunResult, distance: np.ndarray, path: Path, title: str) -> Path:
    t, soc = result.time, result["battery.soc"] * 100.0
    panels = 2 + ("battery.bus_power" in result.signals)
    fig, axes = plt.subplots(panels, 1, figsize=(8, 2.8 * panels), squeeze=False)
    axes = axes[:, 0]
    axes[0].plot(t, soc, color="tab:green")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("state of charge [%]")
    axes[1].plot(distance / 1e3, soc, color="tab:green")
    axes[1].set_xlabel("distance travelled [km]")
    axes[1].set_ylabel("state of charge [%]")
    if panels == 3:
        axes[2].plot(t, result["battery.bus_power"] / 1e3, color="tab:red", label="bus power (negative charging)")
        axes[2].set_ylabel("bus power [kW]")
        axes[2].set_xlabel("time [s]")
        if "battery.voltage" in result.signals:
            volts = axes[2].twinx()
            volts.plot(t, result["battery.voltage"], color="tab:gray", lw=0.8, label="terminal voltage")
            volts.set_ylabel("terminal voltage [V]")
        axes[2].legend(loc="upper left", fontsize="small")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"{title} — battery".strip(" —"))
    return _save(fig, path)


def _motor_figure(result: RunResult, motored: Sequence[int], path: Path, title: str) -> Path:
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, max(len(motored), 2)))
    for colour, i in zip(colours, motored):
        ax1.plot(result.time, result[f"motor{i}.power"] / 1e3, color=colour, lw=0.9, label=f"motor {i}")
        if f"motor{i}.loss_power" in result.signals:
            ax2.plot(result.time, result[f"motor{i}.loss_power"] / 1e3, color=colour, lw=0.9)
    ax1.set_ylabel("electrical power [kW]\n(negative regenerating)")
    ax2.set_ylabel("losses [kW]")
    ax2.set_xlabel("time [s]")
    ax1.legend(fontsize="small", ncol=min(len(motored), 4))
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    ax1.set_title(f"{title} — motors".strip(" —"))
    return _save(fig, path)


def _power_map(result: RunResult, terrain: Terrain | None, positions: Sequence[tuple[float, float]], path: Path, title: str) -> Path:
    x, y, power = result["chassis.X"], result["chassis.Y"], result["battery.bus_power"] / 1e3
    fig, ax = plt.subplots(figsize=(9, 6))
    if terrain is not None:
        x_range, y_range = _extent(result, positions)
        _relief(ax, terrain, x_range, y_range)
    points = np.column_stack([x, y]).reshape(-1, 1, 2)
    segments = np.concatenate([points[:-1], points[1:]], axis=1)
    limit = max(float(np.max(np.abs(power))), 1e-9)
    lines = LineCollection(segments, cmap="coolwarm", norm=plt.Normalize(-limit, limit), linewidths=2.5)
    lines.set_array(0.5 * (power[1:] + power[:-1]))
    ax.add_collection(lines)
    if terrain is None:
        ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    fig.colorbar(lines, ax=ax, label="battery bus power [kW] (negative charging)", fraction=0.03, pad=0.02)
    ax.set_title(f"{title} — power drawn along the path".strip(" —"))
    return _save(fig, path)
