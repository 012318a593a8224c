"""Figures of a run with suspension elements or an active suspension (model §14): each wheel's travel
against its stops and the stops' forces, the cabin's tilt against local gravity over time, and the
actuators' forces and power."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from wheel_fmu.unit import WheelUnitParams

from ..cosim.results import RunResult
from .figures import _save, plt
from .key_figures import cabin_tilt


def plot_suspension_run(result: RunResult, wheels: Sequence[WheelUnitParams], labels: Sequence[str], out_dir: str | Path,
                        title: str = "", tilt_from: float | None = None) -> list[Path]:
    """``travel.png`` (compression per wheel with its travel limits; stop forces), ``cabin_tilt.png`` (the
    cabin's tilt against gravity, and its pitch and roll parts, from the chassis and the ground's grades;
    ``tilt_from`` marks the settling time) and ``actuators.png`` (each actuator's force and power)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    n = len(wheels)
    if all(f"wheel{i}.compression" in result.signals for i in range(1, n + 1)):
        written.append(_travel_figure(result, wheels, labels, out / "travel.png", title))
    if tilt_from is not None and all(f"chassis.{a}" in result.signals for a in ("pitch", "roll")):
        written.append(_tilt_figure(result, out / "cabin_tilt.png", title, tilt_from))
    if all(f"wheel{i}.actuator_force" in result.signals for i in range(1, n + 1)) and any(w.actuator.fitted for w in wheels):
        written.append(_actuator_figure(result, n, labels, out / "actuators.png", title))
    return written


def _per_wheel_pair(result: RunResult, labels: Sequence[str], top: tuple[str, float, str], bottom: tuple[str, float, str],
                    heading: str, title: str):
    """A figure of two per-wheel signals over time, each ``(signal, scale, axis label)``, one colour per wheel."""
    t = result.time
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, label in enumerate(labels, start=1):
        line, = axes[0].plot(t, result[f"wheel{i}.{top[0]}"] * top[1], lw=0.9, label=label)
        axes[1].plot(t, result[f"wheel{i}.{bottom[0]}"] * bottom[1], lw=0.9, color=line.get_color())
    axes[0].set_ylabel(top[2])
    axes[0].set_title(f"{title}: {heading}" if title else heading)
    axes[0].legend(fontsize=7, ncol=4)
    axes[1].set_ylabel(bottom[2])
    axes[1].set_xlabel("time [s]")
    return fig, axes


def _travel_figure(result: RunResult, wheels: Sequence[WheelUnitParams], labels: Sequence[str], path: Path, title: str) -> Path:
    fig, axes = _per_wheel_pair(result, labels[: len(wheels)], ("compression", 1e3, "compression [mm] (bound +)"),
                                ("stop_force", 1e-3, "stop force [kN]"), "suspension travel, stops at the dashed lines", title)
    for limit in (min(w.bump_travel for w in wheels), -min(w.rebound_travel for w in wheels)):
        axes[0].axhline(limit * 1e3, color="k", ls="--", lw=0.8)
    return _save(fig, path)


def _tilt_figure(result: RunResult, path: Path, title: str, tilt_from: float) -> Path:
    t = result.time
    zero = np.zeros_like(t)
    grade_pitch = result["terrain.grade_pitch"] if "terrain.grade_pitch" in result.signals else zero
    grade_roll = result["terrain.grade_roll"] if "terrain.grade_roll" in result.signals else zero
    pitch, roll = result["chassis.pitch"], result["chassis.roll"]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, np.degrees(cabin_tilt(pitch, roll, grade_pitch, grade_roll)), color="k", label="tilt against gravity")
    ax.plot(t, np.degrees(pitch + grade_pitch), lw=0.8, label="pitch against gravity (nose down +)")
    ax.plot(t, np.degrees(roll + grade_roll), lw=0.8, label="roll against gravity (left up +)")
    ax.axvline(tilt_from, color="gray", ls=":", lw=0.8, label="settling time")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("cabin attitude [deg]")
    ax.set_title(f"{title}: cabin attitude" if title else "cabin attitude")
    ax.legend(fontsize=7)
    return _save(fig, path)


def _actuator_figure(result: RunResult, n: int, labels: Sequence[str], path: Path, title: str) -> Path:
    fig, _ = _per_wheel_pair(result, labels[:n], ("actuator_force", 1e-3, "actuator force [kN] (body up +)"),
                             ("actuator_power", 1e-3, "power drawn [kW]"), "active actuators", title)
    return _save(fig, path)
