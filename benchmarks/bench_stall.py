"""Standstill with torque applied: stall, park and hill start with both slip models (issue #22).

    taskset -c 1 python benchmarks/bench_stall.py                 # the scenarios as they are
    taskset -c 1 python benchmarks/bench_stall.py --held-forces   # also the steady stall without the forces' law (minutes)

For each run: wall time, real-time factor, steps, the final v_x, the creep once settled
(|X(end) - X(settled)| per minute) and, for the hill start, the largest backward travel.
The steady runs use the scenario's default steps (adaptive for stall.toml, fixed 5 ms on the
grades); accel_coast_6w gives the rolling real-time factor to compare with.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np

from orchestrator.apps.runner import ensure_fmus, run_scenario
from orchestrator.apps.scenario import load_scenario
from orchestrator.cosim.results import RunResult
from orchestrator.rover.run import run_cosimulation
from orchestrator.rover.spec import default_fmu_dir

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
SETTLED = {"stall": 60.0, "park_on_grade": 10.0, "hill_start": None, "accel_coast_6w": None}


def row(label: str, wall: float, duration: float, steps, r: RunResult, name: str) -> None:
    settled = SETTLED[name]
    creep = ""
    if settled is not None:
        i = np.searchsorted(r.time, settled)
        creep = f"{abs(r['chassis.X'][-1] - r['chassis.X'][i]) * 60.0 / (r.time[-1] - r.time[i]) * 1e3:10.4f}"
    back = f"{max(0.0, -r['chassis.X'].min()) * 1e3:8.2f}" if name == "hill_start" else ""
    print(f"  {label:<34} {wall:7.2f} {duration / wall:7.1f} {steps!s:>7} {r['chassis.vx'][-1]:10.5f} {creep:>10} {back:>8}")


def scenario_run(name: str, slip_model: str | None, step_control: str | None = None) -> None:
    scenario = load_scenario(SCENARIOS / f"{name}.toml", slip_model=slip_model, step_control=step_control)
    with tempfile.TemporaryDirectory() as out:
        outcome = run_scenario(scenario, out, progress=False, figures="none", log=lambda *a: None)
        r = RunResult.from_file(Path(out) / "results.csv")
    label = f"{name} {slip_model or 'steady'}" + (f" {step_control}" if step_control else "")
    row(label, outcome.summary["wall_time_s"], scenario.duration, outcome.summary.get("steps"), r, name)


def held_forces_stall() -> None:
    """stall.toml with the steady model and the forces held over each 5 ms step (no forces' law)."""
    scenario = load_scenario(SCENARIOS / "stall.toml", step_control="fixed")
    fmu_dir = default_fmu_dir()
    ensure_fmus(fmu_dir, log=lambda *a: None)
    spec = dataclasses.replace(scenario.system(fmu_dir), force_law=False)
    start = time.perf_counter()
    r = run_cosimulation(spec, scenario.inputs(spec.rover), stop_time=scenario.duration, step_size=scenario.step_size,
                         output_interval=scenario.output_interval, events=scenario.parameter_events())
    row("stall steady, held forces, fixed", time.perf_counter() - start, scenario.duration, r.metadata.get("steps"), r, "stall")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--held-forces", action="store_true", help="also the steady stall with held forces (slow: minutes)")
    args = parser.parse_args()
    print(f"  {'run':<34} {'wall[s]':>7} {'RTF':>7} {'steps':>7} {'final vx':>10} {'creep':>10} {'back':>8}")
    print(f"  {'':<34} {'':>7} {'':>7} {'':>7} {'[m/s]':>10} {'[mm/min]':>10} {'[mm]':>8}")
    scenario_run("accel_coast_6w", None)
    scenario_run("accel_coast_6w", "transient")
    scenario_run("stall", None)
    scenario_run("stall", None, "fixed")
    scenario_run("stall", "transient")
    for name in ("park_on_grade", "hill_start"):
        scenario_run(name, None)
        scenario_run(name, "transient")
    if args.held_forces:
        held_forces_stall()


if __name__ == "__main__":
    main()
