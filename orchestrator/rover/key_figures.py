"""Key figures of a run, for its summary and for comparisons."""

from __future__ import annotations

import math

import numpy as np

from ..cosim.results import RunResult


def key_figures(result: RunResult, n_wheels: int) -> dict[str, float]:
    """Distance travelled [m], final position [m] and heading [deg], peak yaw rate
    [deg/s], min/max wheel load [N], peak sinkage [m], peak |slip| [-], and the
    energy the motors delivered, the integral of sum(T omega) [J]."""
    t = result.time
    figures: dict[str, float] = {"duration": float(t[-1] - t[0]) if len(t) else 0.0}
    if len(t) == 0:
        return figures
    names = set(result.names())

    def has(name: str) -> bool:
        return name in names

    if has("chassis.X") and has("chassis.Y"):
        x, y = result["chassis.X"], result["chassis.Y"]
        figures["distance_travelled"] = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
        figures["final_X"] = float(x[-1])
        figures["final_Y"] = float(y[-1])
    if has("chassis.yaw"):
        figures["final_heading_deg"] = math.degrees(float(result["chassis.yaw"][-1]))
    if has("chassis.yaw_rate"):
        r = result["chassis.yaw_rate"]
        figures["peak_yaw_rate_deg_s"] = math.degrees(float(r[np.argmax(np.abs(r))]))
    if has("chassis.vx"):
        figures["final_vx"] = float(result["chassis.vx"][-1])
    per_wheel = {v: [result[f"wheel{i}.{v}"] for i in range(1, n_wheels + 1) if has(f"wheel{i}.{v}")] for v in ("wheel_load", "sinkage", "slip")}
    if per_wheel["wheel_load"]:
        loads = np.array(per_wheel["wheel_load"])
        figures["min_wheel_load"] = float(loads.min())
        figures["max_wheel_load"] = float(loads.max())
    if per_wheel["sinkage"]:
        figures["peak_sinkage"] = float(np.max(per_wheel["sinkage"]))
    if per_wheel["slip"]:
        figures["peak_slip"] = float(np.max(np.abs(per_wheel["slip"])))
    power = [
        result[f"wheel{i}.torque"] * result[f"wheel{i}.omega"]
        for i in range(1, n_wheels + 1)
        if has(f"wheel{i}.torque") and has(f"wheel{i}.omega")
    ]
    if power and len(t) > 1:
        total = np.sum(power, axis=0)
        figures["motor_energy"] = float(np.sum(0.5 * (total[1:] + total[:-1]) * np.diff(t)))
    return figures
