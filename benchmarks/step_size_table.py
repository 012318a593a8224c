"""Accuracy against cost: every thesis maneuver at fixed steps and with error-controlled steps.

For each maneuver (N = 6 and 8), the largest deviation of X, Y, yaw and v_x
from the monolithic reference over the run, in % of that signal's range in
the reference (– where the signal stays at zero), the wall time, the steps
taken and the rejected ones; fixed steps of 1, 2, 5, 10 and 20 ms and
adaptive steps at three tolerances (the scenarios' default max_step and
min_step). Prints a Markdown table and, per setting, the worst error and
the summed wall time.

    python benchmarks/step_size_table.py [--steps 0.001 0.002 0.005 0.01 0.02] [--tolerances 0.003 0.01 0.03] [--wheels 6 8]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from orchestrator.rover.maneuvers import MANEUVERS, thesis_maneuver
from orchestrator.rover.reference import simulate_reference
from orchestrator.rover.run import STEP_CONTROL, run_cosimulation
from orchestrator.rover.spec import SystemSpec, default_fmu_dir
from orchestrator.rover.vehicle import Rover
from orchestrator.tools.build import build_fmus, fmus_up_to_date

SIGNALS = ("X", "Y", "yaw", "vx")
FIRST_STEP = 0.005  # adaptive runs start with the thesis step


def relative_errors(result, reference) -> dict[str, float | None]:
    """Largest deviation in % of the reference range; None where the signal stays
    at zero (range below 1e-6: a straight run's Y and yaw)."""
    errors: dict[str, float | None] = {}
    for name in SIGNALS:
        ref = reference[f"chassis.{name}"]
        cosim = np.interp(reference.time, result.time, result[f"chassis.{name}"])
        span = float(np.ptp(ref))
        errors[name] = None if span < 1e-6 else float(np.abs(cosim - ref).max() / span * 100.0)
    return errors


def _cell(value: float | None) -> str:
    return "–" if value is None else f"{value:.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=float, nargs="*", default=[0.001, 0.002, 0.005, 0.01, 0.02])
    parser.add_argument("--tolerances", type=float, nargs="*", default=[0.003, 0.01, 0.03])
    parser.add_argument("--wheels", type=int, nargs="+", default=[6, 8])
    parser.add_argument("--maneuvers", nargs="+", default=list(MANEUVERS))
    args = parser.parse_args()
    fmu_dir = default_fmu_dir()
    if not fmus_up_to_date(fmu_dir):
        build_fmus(fmu_dir)
    settings = [(f"fixed {h * 1e3:g} ms", h, None) for h in args.steps]
    settings += [(f"adaptive {tol:g}", FIRST_STEP, replace(STEP_CONTROL, tolerance=tol)) for tol in args.tolerances]
    totals: dict[str, list[float]] = {label: [0.0, 0.0] for label, _, _ in settings}  # worst error, wall time
    print(f"adaptive: min_step {STEP_CONTROL.min_step:g} s, max_step {STEP_CONTROL.max_step:g} s, first step {FIRST_STEP:g} s, "
          f"rejection {'on' if STEP_CONTROL.reject else 'off'}\n")
    print("| maneuver | N | steps | X [%] | Y [%] | yaw [%] | vx [%] | wall [s] | steps taken | rejected |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.maneuvers:
        for n in args.wheels:
            rover = Rover.default(n)
            m = thesis_maneuver(name, rover)
            reference = simulate_reference(rover, m.inputs, initial_speed=m.initial_speed, stop_time=m.duration, output_interval=0.01)
            system = SystemSpec(rover, initial_speed=m.initial_speed, fmu_dir=default_fmu_dir())
            for label, h, control in settings:
                t0 = time.perf_counter()
                result = run_cosimulation(system, m.inputs, stop_time=m.duration, step_size=h, step_control=control)
                wall = time.perf_counter() - t0
                e = relative_errors(result, reference)
                cells = " | ".join(_cell(e[s]) for s in SIGNALS)
                meta = result.metadata
                print(f"| {name} | {n} | {label} | {cells} | {wall:.2f} | {meta['steps']} | {meta['rejected_steps']} |", flush=True)
                totals[label][0] = max(totals[label][0], *(v for v in e.values() if v is not None))
                totals[label][1] += wall
    print("\n| steps | worst error [% of range] | wall time, all runs [s] |")
    print("|---|---|---|")
    for label, (worst, wall) in totals.items():
        print(f"| {label} | {worst:.3f} | {wall:.1f} |")


if __name__ == "__main__":
    main()
