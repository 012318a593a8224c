"""The thesis' figures for a run, and overlays of several runs (Chapter 5)."""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
# long decimated signals are min/max zig-zags: drawn in chunks, Agg's rasteriser needs bounded memory (270 -> 149 MiB for 4 h)
matplotlib.rcParams["agg.path.chunksize"] = 1000
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from chassis_fmu.dynamics import wheel_label  # noqa: E402

from ..cosim.observers import Recorder  # noqa: E402
from ..cosim.results import RunResult  # noqa: E402

STEP_COLUMN = Recorder.STEP_COLUMN

DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Signal:
    """A plotted quantity: its recorded name, axis label and display scale."""

    variable: str
    label: str
    scale: float = 1.0


CHASSIS_FIGURES: dict[str, list[Signal]] = {
    "velocity": [Signal("vx", "longitudinal velocity $v_x$ [m/s]"), Signal("vy", "lateral velocity $v_y$ [m/s]")],
    "acceleration": [Signal("ax", "longitudinal acceleration $a_x$ [m/s²]"), Signal("ay", "lateral acceleration $a_y$ [m/s²]")],
    "pitch": [Signal("pitch", "pitch θ [deg] (nose down +)", DEG)],
    "roll": [Signal("roll", "roll φ [deg] (left side up +)", DEG)],
    "yaw": [Signal("yaw", "yaw ψ [deg]", DEG), Signal("yaw_rate", "yaw rate r [deg/s]", DEG)],
}

WHEEL_FIGURES: dict[str, Signal] = {
    "wheel_load": Signal("wheel_load", "vertical wheel load W [N]"),
    "sinkage": Signal("sinkage", "sinkage z [mm]", 1e3),
    "Fx_wheel": Signal("Fx_wheel", "net longitudinal force $F_{x,net}$ (wheel frame) [N]"),
    "Fy_wheel": Signal("Fy_wheel", "net lateral force $F_{y,net}$ (wheel frame) [N]"),
    "slip": Signal("slip", "slip ratio s [-]"),
    "slip_angle": Signal("slip_angle", "slip angle α [deg]", DEG),
    "traction": Signal("traction", "gross traction H [N]"),
    "omega": Signal("omega", "wheel angular velocity ω [rad/s]"),
    "terrain_z": Signal("terrain_z", "terrain height under the wheel above the ground plane [mm]", 1e3),
}


def _wheel_style(index: int, n_wheels: int) -> dict:
    axle = (index - 1) // 2
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, max(n_wheels // 2, 2)))
    return {"color": colours[axle], "linestyle": "-" if index % 2 else "--"}


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _has(result: RunResult, name: str) -> bool:
    return name in result.signals


def wheel_tracks(result: RunResult, positions: Sequence[tuple[float, float]]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Map paths of the wheel contact points, (X_i, Y_i) = (X, Y) + R(yaw)(x_i, y_i)."""
    X, Y, yaw = result["chassis.X"], result["chassis.Y"], result["chassis.yaw"]
    c, s = np.cos(yaw), np.sin(yaw)
    return [(X + c * x - s * y, Y + s * x + c * y) for x, y in positions]


def plot_run(result: RunResult, n_wheels: int, out_dir: str | Path, title: str = "", only: Collection[str] | None = None) -> list[Path]:
    """Write the run's figures into ``out_dir`` (those named in ``only``, if given); returns their paths."""
    def wanted(name: str) -> bool:
        return only is None or name in only

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = result.time
    written: list[Path] = []
    if wanted("trajectory") and _has(result, "chassis.X") and _has(result, "chassis.Y"):
        fig, ax = plt.subplots(figsize=(7, 5))
        ax.plot(result["chassis.X"], result["chassis.Y"], color="tab:blue")
        ax.plot(result["chassis.X"][0], result["chassis.Y"][0], "o", color="tab:green", label="start")
        ax.plot(result["chassis.X"][-1], result["chassis.Y"][-1], "s", color="tab:red", label="end")
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{title} — trajectory of the CoG".strip(" —"))
        ax.grid(True, alpha=0.3)
        ax.legend()
        written.append(_save(fig, out / "trajectory.png"))
    for name, signals in CHASSIS_FIGURES.items():
        present = [s for s in signals if _has(result, f"chassis.{s.variable}")]
        if not present or not wanted(name):
            continue
        fig, axes = plt.subplots(len(present), 1, figsize=(8, 3.2 * len(present)), sharex=True, squeeze=False)
        for ax, s in zip(axes[:, 0], present):
            ax.plot(t, result[f"chassis.{s.variable}"] * s.scale, color="tab:blue")
            ax.set_ylabel(s.label)
            ax.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel("time [s]")
        axes[0, 0].set_title(f"{title} — {name}".strip(" —"))
        written.append(_save(fig, out / f"{name}.png"))
    for name, s in WHEEL_FIGURES.items():
        indices = [i for i in range(1, n_wheels + 1) if _has(result, f"wheel{i}.{s.variable}")]
        if not indices or not wanted(name):
            continue
        fig, ax = plt.subplots(figsize=(8, 4.5))
        for i in indices:
            ax.plot(t, result[f"wheel{i}.{s.variable}"] * s.scale, label=f"{i}: {wheel_label(i, n_wheels)}", **_wheel_style(i, n_wheels))
        ax.set_xlabel("time [s]")
        ax.set_ylabel(s.label)
        ax.set_title(f"{title} — {s.label.split(' [')[0]}".strip(" —"))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", ncol=2)
        written.append(_save(fig, out / f"{name}.png"))
    if wanted("inputs") and any(_has(result, f"wheel{i}.torque") for i in range(1, n_wheels + 1)):
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for i in range(1, n_wheels + 1):
            style = _wheel_style(i, n_wheels)
            label = f"{i}: {wheel_label(i, n_wheels)}"
            if _has(result, f"wheel{i}.torque"):
                ax1.plot(t, result[f"wheel{i}.torque"], label=label, **style)
            if _has(result, f"wheel{i}.steer"):
                ax2.plot(t, result[f"wheel{i}.steer"] * DEG, label=label, **style)
        ax1.set_ylabel("driving torque T [N m]")
        ax2.set_ylabel("steering angle δ [deg]")
        ax2.set_xlabel("time [s]")
        ax1.set_title(f"{title} — inputs".strip(" —"))
        for ax in (ax1, ax2):
            ax.grid(True, alpha=0.3)
        ax1.legend(fontsize="small", ncol=2)
        written.append(_save(fig, out / "inputs.png"))
    if wanted("step_size") and _has(result, STEP_COLUMN):
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.step(t, result[STEP_COLUMN] * 1e3, where="pre", color="tab:blue")
        ax.set_yscale("log")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("communication step [ms]")
        ax.set_title(f"{title} — error-controlled steps (the step each sample falls in)".strip(" —"))
        ax.grid(True, which="both", alpha=0.3)
        written.append(_save(fig, out / "step_size.png"))
    return written


def plot_comparison(runs: Sequence[tuple[str, RunResult, int]], out_dir: str | Path) -> list[Path]:
    """Overlay runs (label, result, wheel count): chassis signals on shared axes,
    per-wheel signals side by side, one panel per run (as Fig. 5.8-5.13)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    colours = plt.get_cmap("tab10")
    if all(_has(r, "chassis.X") for _, r, _ in runs):
        fig, ax = plt.subplots(figsize=(7, 5))
        for k, (label, r, _) in enumerate(runs):
            ax.plot(r["chassis.X"], r["chassis.Y"], label=label, color=colours(k))
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend()
        ax.set_title("trajectory")
        written.append(_save(fig, out / "trajectory.png"))
    for name, signals in CHASSIS_FIGURES.items():
        fig, axes = plt.subplots(len(signals), 1, figsize=(8, 3.2 * len(signals)), sharex=True, squeeze=False)
        for ax, s in zip(axes[:, 0], signals):
            for k, (label, r, _) in enumerate(runs):
                if _has(r, f"chassis.{s.variable}"):
                    ax.plot(r.time, r[f"chassis.{s.variable}"] * s.scale, label=label, color=colours(k))
            ax.set_ylabel(s.label)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small")
        axes[-1, 0].set_xlabel("time [s]")
        axes[0, 0].set_title(name)
        written.append(_save(fig, out / f"{name}.png"))
    for name, s in WHEEL_FIGURES.items():
        if not any(_has(r, f"wheel{i}.{s.variable}") for _, r, n in runs for i in range(1, n + 1)):
            continue
        fig, axes = plt.subplots(1, len(runs), figsize=(6 * len(runs), 4.5), sharey=True, squeeze=False)
        for ax, (label, r, n) in zip(axes[0], runs):
            for i in range(1, n + 1):
                if _has(r, f"wheel{i}.{s.variable}"):
                    ax.plot(r.time, r[f"wheel{i}.{s.variable}"] * s.scale, label=f"{i}: {wheel_label(i, n)}", **_wheel_style(i, n))
            ax.set_title(label)
            ax.set_xlabel("time [s]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="x-small", ncol=2)
        axes[0, 0].set_ylabel(s.label)
        written.append(_save(fig, out / f"{name}.png"))
    return written


def plot_ride(result: RunResult, n_wheels: int, out_dir: str | Path, title: str = "", figures: dict | None = None) -> Path | None:
    """``ride.png``: every seat's accelerations (its weighted r.m.s. values from ``figures`` in the
    legend) and, with a semi-active suspension, the damping commands; None without seats."""
    seats = [k for k in range(1, 5) if _has(result, f"chassis.seat{k}.az")]
    if not seats:
        return None
    figures = figures or {}
    damped = [i for i in range(1, n_wheels + 1) if _has(result, f"wheel{i}.damping")]
    panels = 3 + bool(damped)
    fig, axes = plt.subplots(panels, 1, figsize=(9, 2.6 * panels), sharex=True)
    t = result.time
    for row, (axis, label, weighted) in enumerate((("az", "vertical", "awz"), ("ax", "longitudinal", "awx"), ("ay", "lateral", "awy"))):
        for k in seats:
            value = figures.get(f"seat{k}_{weighted}")
            note = f" (weighted r.m.s. {value:.3g} m/s²)" if value is not None else ""
            axes[row].plot(t, result[f"chassis.seat{k}.{axis}"], lw=0.6, label=f"seat {k}{note}")
        axes[row].set_ylabel(f"{label} [m/s²]")
        axes[row].grid(True, alpha=0.3)
        axes[row].legend(fontsize="small", loc="upper right")
    if damped:
        for i in damped:
            axes[3].plot(t, result[f"wheel{i}.damping"], lw=0.6, label=f"{i}: {wheel_label(i, n_wheels)}", **_wheel_style(i, n_wheels))
        axes[3].set_ylabel("damping [N s/m]")
        axes[3].grid(True, alpha=0.3)
        axes[3].legend(fontsize="small", ncol=3, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(f"{title} — crew seats (ISO 2631-1 weighted values in the legend)".strip(" —"))
    return _save(fig, Path(out_dir) / "ride.png")
