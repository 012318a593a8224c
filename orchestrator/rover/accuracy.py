"""How far a co-simulated run is from its monolithic reference, judged as the step-control
validation judges it: the largest deviation over the run of X, Y, yaw, v_x, pitch, roll and every
wheel load, each in % of the reference's range, the range floored at 1 m, 0.01 rad, 0.1 m/s and
10 % of the mean wheel load so that a signal that hardly moves is not judged on noise."""

from __future__ import annotations

import numpy as np

from ..cosim.results import RunResult

CHASSIS_FLOORS = {"X": 1.0, "Y": 1.0, "yaw": 0.01, "vx": 0.1, "pitch": 0.01, "roll": 0.01}  # SI units
WHEEL_LOAD_FLOOR = 0.1  # of the mean wheel load


def largest_error(run: RunResult, reference: RunResult) -> tuple[float, str]:
    """The largest deviation [% of the floored range] and the signal it is on ("-": none compared)."""
    signals = {f"chassis.{name}": floor for name, floor in CHASSIS_FLOORS.items()}
    loads = [n for n in reference.names() if n.startswith("wheel") and n.endswith(".wheel_load")]
    if loads:
        mean_load = float(np.mean([np.mean(reference[n]) for n in loads]))
        signals.update({n: WHEEL_LOAD_FLOOR * mean_load for n in loads})
    worst, where = 0.0, "-"
    for name, floor in signals.items():
        if name not in reference.signals or name not in run.signals:
            continue
        span = max(float(np.ptp(reference[name])), floor)
        error = float(np.abs(np.interp(reference.time, run.time, run[name]) - reference[name]).max()) / span * 100.0
        if error > worst:
            worst, where = error, name.removeprefix("chassis.")
    return worst, where
