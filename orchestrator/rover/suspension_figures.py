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


def _travel_figure(result: RunResult, wheels: Sequence[WheelUnitParams], labels: Sequence[str], path: Path, title: str) -> Path:
    t = result.time
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, label in enumerate(labels[: len(wheels)], start=1):
        line, = top.plot(t, result[f"wheel{i}.compression"] * 1e3, lw=0.9, label=label)
        bottom.plot(t, result[f"wheel{i}.stop_force"] / 1e3, lw=0.9, color=line.get_color(), label=label)
    bump = min(w.bump_travel for w in wheels)
    rebound = min(w.rebound_travel for w in wheels)
    for limit in (bump, -rebound):
        top.axhline(limit * 1e3, color="k", ls="--", lw=0.8)
    top.set_ylabel("compression [mm] (bound +)")
    top.set_title(f"{title}: suspension travel, stops at the dashed lines" if title else "suspension travel")
    top.legend(fontsize=7, ncol=4)
    bottom.set_ylabel("stop force [kN]")
    bottom.set_xlabel("time [s]")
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
    t = result.time
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, label in zip(range(1, n + 1), labels):
        line, = top.plot(t, result[f"wheel{i}.actuator_force"] / 1e3, lw=0.9, label=label)
        bottom.plot(t, result[f"wheel{i}.actuator_power"] / 1e3, lw=0.9, color=line.get_color())
    top.set_ylabel("actuator force [kN] (body up +)")
    top.set_title(f"{title}: active actuators" if title else "active actuators")
    top.legend(fontsize=7, ncol=4)
    bottom.set_ylabel("power drawn [kW]")
    bottom.set_xlabel("time [s]")
    return _save(fig, path)
