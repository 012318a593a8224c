"""Key figures of a run, for its summary and for comparisons, accumulated as the samples come
(a long run is held nowhere in memory) or computed from a whole result."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..cosim.results import RunResult

_BLOCK = 1024  # samples folded in at a time


class KeyFigures:
    """Distance travelled [m], final position [m], heading [deg] and speed [m/s], peak yaw
    rate [deg/s], min/max wheel load [N], peak sinkage [m], peak |slip| [-], the energy
    the motors delivered, the integral of sum(T omega) [J] (trapezoids between samples),
    that energy per metre travelled [J/m], the final sum of the motor torques [N m] and,
    once the heading has turned by 30 deg or more, the radius of the least-squares
    circle through the CoG path [m] (the turning radius of a steady turn).

    A recorder consumer: :meth:`start` with the signal names, :meth:`add` each sample.
    """

    def __init__(self, n_wheels: int) -> None:
        self.n_wheels = n_wheels
        self._rows: list[np.ndarray] = []
        self._times: list[float] = []
        self._first: float | None = None
        self._last: tuple[float, np.ndarray] | None = None
        self._distance = 0.0
        self._energy = 0.0
        self._peaks: dict[str, float] = {}
        self._circle = np.zeros((3, 4))  # normal equations of the least-squares circle through the CoG path
        self._first_yaw: float | None = None

    def start(self, names: Sequence[str]) -> None:
        index = {n: i for i, n in enumerate(names)}
        self._index = index
        wheels = range(1, self.n_wheels + 1)
        self._columns = {v: [index[f"wheel{i}.{v}"] for i in wheels if f"wheel{i}.{v}" in index] for v in ("wheel_load", "sinkage", "slip")}
        self._power = [(index[f"wheel{i}.torque"], index[f"wheel{i}.omega"]) for i in wheels
                       if f"wheel{i}.torque" in index and f"wheel{i}.omega" in index]

    def add(self, t: float, row: np.ndarray) -> None:
        self._times.append(t)
        self._rows.append(row.copy())
        if len(self._rows) >= _BLOCK:
            self._fold()

    def _fold(self) -> None:
        if not self._rows:
            return
        t = np.array(self._times)
        rows = np.array(self._rows)
        if self._last is not None:  # join to the previous block
            t = np.concatenate([[self._last[0]], t])
            rows = np.vstack([self._last[1], rows])
        elif self._first is None:
            self._first = float(t[0])
        ix = self._index
        if "chassis.X" in ix and "chassis.Y" in ix:
            x, y = rows[:, ix["chassis.X"]], rows[:, ix["chassis.Y"]]
            self._distance += float(np.sum(np.hypot(np.diff(x), np.diff(y))))
            # x^2 + y^2 + a x + b y + c = 0 (Kasa's fit); the joined sample of a previous block is counted once
            fresh = slice(1 if self._last is not None else 0, None)
            design = np.column_stack([x[fresh], y[fresh], np.ones_like(x[fresh])])
            self._circle[:, :3] += design.T @ design
            self._circle[:, 3] -= design.T @ (x[fresh] ** 2 + y[fresh] ** 2)
        if "chassis.yaw" in ix and self._first_yaw is None:
            self._first_yaw = float(rows[0, ix["chassis.yaw"]])
        if "chassis.yaw_rate" in ix:
            r = rows[:, ix["chassis.yaw_rate"]]
            peak = float(r[np.argmax(np.abs(r))])
            if abs(peak) > abs(self._peaks.get("yaw_rate", 0.0)):
                self._peaks["yaw_rate"] = peak
        for name, cols in self._columns.items():
            if cols:
                block = rows[:, cols]
                for label, value, better in ((f"min_{name}", block.min(), min), (f"max_{name}", block.max(), max),
                                             (f"abs_{name}", np.abs(block).max(), max)):
                    self._peaks[label] = better(self._peaks.get(label, float(value)), float(value))
        if self._power and len(t) > 1:
            total = np.sum([rows[:, a] * rows[:, b] for a, b in self._power], axis=0)
            self._energy += float(np.sum(0.5 * (total[1:] + total[:-1]) * np.diff(t)))
        self._last = (float(t[-1]), rows[-1].copy())
        self._rows.clear()
        self._times.clear()

    def _turning_radius(self, final_yaw: float) -> float | None:
        """The radius [m] of the least-squares circle through the CoG path, once the heading has turned 30 deg."""
        if self._first_yaw is None or abs(final_yaw - self._first_yaw) < math.radians(30.0):
            return None
        return _circle_radius(self._circle)

    def figures(self) -> dict[str, float]:
        self._fold()
        if self._last is None:
            return {"duration": 0.0}
        t_end, last = self._last
        ix, peaks = self._index, self._peaks
        figures: dict[str, float] = {"duration": t_end - self._first}
        if "chassis.X" in ix and "chassis.Y" in ix:
            figures.update(distance_travelled=self._distance, final_X=float(last[ix["chassis.X"]]), final_Y=float(last[ix["chassis.Y"]]))
        if "chassis.yaw" in ix:
            figures["final_heading_deg"] = math.degrees(float(last[ix["chassis.yaw"]]))
            radius = self._turning_radius(float(last[ix["chassis.yaw"]]))
            if radius is not None:
                figures["turning_radius"] = radius
        if "yaw_rate" in peaks:
            figures["peak_yaw_rate_deg_s"] = math.degrees(peaks["yaw_rate"])
        if "chassis.vx" in ix:
            figures["final_vx"] = float(last[ix["chassis.vx"]])
        if "min_wheel_load" in peaks:
            figures.update(min_wheel_load=peaks["min_wheel_load"], max_wheel_load=peaks["max_wheel_load"])
        if "max_sinkage" in peaks:
            figures["peak_sinkage"] = peaks["max_sinkage"]
        if "abs_slip" in peaks:
            figures["peak_slip"] = peaks["abs_slip"]
        if self._power and figures["duration"] > 0:
            figures["motor_energy"] = self._energy
            figures["final_drive_torque"] = float(sum(last[a] for a, _ in self._power))
        if self._columns["slip"]:
            figures["final_peak_slip"] = float(np.abs(last[self._columns["slip"]]).max())
            if self._distance > 0.0:
                figures["energy_per_metre"] = self._energy / self._distance
        return figures


STANDSTILL = 0.01  # [m/s] below this the rover counts as standing (the default v_eps)
SPINNING = 0.95  # |slip| from which a wheel counts as spinning (or locked, braking)


def motion(figures: dict[str, float]) -> str | None:
    """How the run ended: ``moving``, ``stalled`` (standing with torque applied), ``at rest``
    (standing, no torque) or ``sliding back`` (moving against the torque), with
    ``, wheels spinning`` when a wheel's |slip| is at least :data:`SPINNING`; None if unknown."""
    if "final_vx" not in figures:
        return None
    vx = figures["final_vx"]
    torque = figures.get("final_drive_torque", 0.0)
    if abs(vx) < STANDSTILL:
        state = "stalled" if abs(torque) > 1.0 else "at rest"
    else:
        state = "sliding back" if vx * torque < 0.0 else "moving"
    return state + (", wheels spinning" if figures.get("final_peak_slip", 0.0) >= SPINNING else "")


def _circle_radius(normal: np.ndarray) -> float | None:
    try:
        a, b, c = np.linalg.solve(normal[:, :3], normal[:, 3])
    except np.linalg.LinAlgError:
        return None
    squared = a * a / 4.0 + b * b / 4.0 - c
    return float(math.sqrt(squared)) if squared > 0.0 else None


def key_figures(result: RunResult, n_wheels: int) -> dict[str, float]:
    """The :class:`KeyFigures` of a whole result."""
    acc = KeyFigures(n_wheels)
    names = result.names()
    acc.start(names)
    table = np.column_stack([result[n] for n in names]) if names else np.empty((len(result.time), 0))
    for t, row in zip(result.time.tolist(), table):
        acc.add(t, row)
    return acc.figures()
