"""Co-simulation error against the monolithic reference, per communication step.

For each maneuver and wheel count, the largest deviation of X, Y, yaw and v_x
from the reference solution over the run, in % of that signal's range in the
reference, and the run's wall time. Prints a Markdown table.

    python benchmarks/step_size_table.py [--steps 0.001 0.002 0.005 0.01 0.02] [--wheels 6 8]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from orchestrator.rover.maneuvers import MANEUVERS, thesis_maneuver
from orchestrator.rover.reference import simulate_reference
from orchestrator.rover.run import run_cosimulation
from orchestrator.rover.spec import SystemSpec, default_fmu_dir
from orchestrator.rover.vehicle import Rover
from orchestrator.tools.build import build_fmus, fmus_up_to_date

SIGNALS = ("X", "Y", "yaw", "vx")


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
    parser.add_argument("--steps", type=float, nargs="+", default=[0.001, 0.002, 0.005, 0.01, 0.02])
    parser.add_argument("--wheels", type=int, nargs="+", default=[6, 8])
    parser.add_argument("--maneuvers", nargs="+", default=list(MANEUVERS))
    parser.add_argument("--extrapolation", default="linear")
    args = parser.parse_args()
    fmu_dir = default_fmu_dir()
    if not fmus_up_to_date(fmu_dir):
        build_fmus(fmu_dir)
    print(f"| maneuver | N | step [ms] | X [%] | Y [%] | yaw [%] | vx [%] | wall [s] |   (extrapolation: {args.extrapolation})")
    print("|---|---|---|---|---|---|---|---|")
    for name in args.maneuvers:
        for n in args.wheels:
            rover = Rover.default(n)
            m = thesis_maneuver(name, rover)
            reference = simulate_reference(rover, m.inputs, initial_speed=m.initial_speed, stop_time=m.duration, output_interval=0.01)
            system = SystemSpec(rover, initial_speed=m.initial_speed, fmu_dir=Path(fmu_dir))
            for h in args.steps:
                t0 = time.perf_counter()
                result = run_cosimulation(system, m.inputs, stop_time=m.duration, step_size=h, extrapolation=args.extrapolation)
                wall = time.perf_counter() - t0
                e = relative_errors(result, reference)
                cells = " | ".join(_cell(e[s]) for s in SIGNALS)
                print(f"| {name} | {n} | {h * 1e3:g} | {cells} | {wall:.1f} |", flush=True)


if __name__ == "__main__":
    main()
