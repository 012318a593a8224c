"""Cost of the terrain, the transient slip model and the Wong-Reece soil model: per-call figures and whole runs.

    python benchmarks/bench_terrain.py            # unit costs and the terrain scenarios
    python benchmarks/bench_terrain.py --stall    # also stall.toml with both slip models (the steady one takes minutes)

Prints microseconds per call of the terrain unit's ground evaluation (6 wheels) and
of one wheel step (5 ms: the state advanced and the outputs computed, as the FMU does) for the
steady and transient slip models and the Wong-Reece soil model, then the real-time factor of each
scenario run at its default step. Pin it to one core (``taskset -c 0``) to compare runs.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from orchestrator.apps.runner import run_scenario
from orchestrator.apps.scenario import load_scenario
from orchestrator.rover.vehicle import Rover
from terrain_fmu.ground import GroundPlane, ground
from terrain_fmu.procedural import LunarField, lunar_field
from terrain_fmu.surface import Plane, Step, Terrain
from wheel_fmu.unit import WheelInputs, advance, initial_state, outputs, wheel_unit_defaults

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def per_call(fn, calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls * 1e6


def ground_costs() -> None:
    plane = GroundPlane(Rover.default(6).positions())
    field = Terrain((Plane(math.radians(3)), *lunar_field(LunarField(2026, (0.0, 140.0, -20.0, 20.0), rock_abundance=0.02,
                                                                            rock_diameters=(0.2, 0.8)))))
    cases = {"level (no components)": Terrain(), "plane 8 deg": Terrain((Plane(math.radians(8)),)),
             "step 0.15 m": Terrain((Step(10.0, 0.15),)), "crater field + plane": field}
    print("terrain unit, ground() for 6 wheels [us per call]")
    for label, terrain in cases.items():
        print(f"  {label:<24} {per_call(lambda t=terrain: ground(t, plane, 40.0, 1.0, 0.05, 0.5, 1.62), 2000):8.1f}")


def wheel_costs() -> None:
    print("one wheel step of 5 ms, advance + outputs [us per step; ratio to the steady thesis model]")
    for label, u, v0 in (("rolling 10 km/h, T_min", WheelInputs(hub_vx=10 / 3.6, torque=238.4), 10 / 3.6),
                         ("standing, 80 N m", WheelInputs(torque=80.0), 0.0)):
        costs = {}
        for model in ("steady", "transient", "wong_reece"):
            p = wheel_unit_defaults(6, transient_slip=model == "transient", soil_model="wong_reece" if model == "wong_reece" else "thesis")
            state = [initial_state(p, v0 / 0.5), 0.0, None]

            def step(p=p, u=u, state=state):
                state[:] = advance(p, state[0], u, 0.005, state[1], state[2])
                outputs(p, state[0], u, state[2])

            for _ in range(400):  # settle first (and build the Wong-Reece table)
                step()
            costs[model] = per_call(step, 2000)
            print(f"  {label:<24} {model:<10} {costs[model]:8.1f}   {costs[model] / costs['steady']:5.2f}")


def scenario_runs(names: list[tuple[str, str | None]]) -> None:
    print("scenarios at their default step [real-time factor]")
    for name, model in names:
        slip = model if model in ("steady", "transient") else None
        scenario = load_scenario(SCENARIOS / f"{name}.toml", slip_model=slip, soil_model="wong_reece" if model == "wong_reece" else None)
        with tempfile.TemporaryDirectory() as out:
            outcome = run_scenario(scenario, out, progress=False, figures="none", log=lambda *a: None)
        print(f"  {name:<16} {model or 'steady':<10} {outcome.summary['real_time_factor']:6.1f}"
              f"   ({outcome.summary['wall_time_s']:.1f} s for {scenario.duration:g} s, motion: {outcome.summary['motion']})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stall", action="store_true", help="also stall.toml, steady and transient")
    args = parser.parse_args()
    ground_costs()
    wheel_costs()
    runs = [("accel_coast_6w", None), ("accel_coast_6w", "transient"), ("accel_coast_6w", "wong_reece"), ("grade_climb", None),
            ("ramp_profile", None),
            ("step_obstacle", None), ("crater_field", None), ("park_on_grade", "transient"), ("hill_start", "transient")]
    if args.stall:
        runs += [("stall", "transient"), ("stall", None)]
    scenario_runs(runs)


if __name__ == "__main__":
    main()
