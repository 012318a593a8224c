"""What a run's recording costs against its stepping (issue #34: at most 15 %).

Per scenario, in this process pinned to one core (where the OS allows), the
same co-simulation twice in turn: as ``rover-cosim run`` records it (every
signal of the scenario's recording into results.csv at its output interval,
with the key-figure and ride accumulators) and with almost nothing recorded
(one signal, once, in memory). Prints the medians of the wall times and the
recording's share of the stepping: (with - without) / without.

    python benchmarks/bench_recording.py [--scenarios front_steer grade_climb] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from orchestrator.apps.scenario import load_scenario
from orchestrator.rover.key_figures import KeyFigures
from orchestrator.rover.ride import RideMetrics
from orchestrator.rover.run import run_cosimulation

ROOT = Path(__file__).resolve().parent.parent


def one_run(name: str, out: Path | None) -> float:
    """Wall time [s] of one co-simulation of ``scenarios/<name>.toml``: recorded as the CLI does into ``out``, or
    (``out`` None) with one signal sampled once."""
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.toml")
    system = scenario.system(ROOT / "fmus")
    inputs = scenario.inputs(system.rover)
    if out is not None:
        settings = scenario.run_settings(output_path=out / "results.csv", keep_in_memory=False)
        settings = settings.replace(consumers=[KeyFigures(scenario.n_wheels, scenario.settling_time),
                                               RideMetrics(scenario.n_wheels, len(scenario.seats), scenario.ride_start)])
    else:
        settings = scenario.run_settings().replace(record=("chassis.X",), output_interval=scenario.duration)
    t0 = time.perf_counter()
    run_cosimulation(system, inputs, settings, events=scenario.parameter_events())
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=["front_steer", "grade_climb"])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})
    print(f"medians of {args.repeats} runs each, one core" + ("" if hasattr(os, "sched_setaffinity") else " (unpinned)"))
    print("| scenario | stepping, recorded [s] | stepping, unrecorded [s] | recording's share |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="rover_recording_") as tmp:
        for name in args.scenarios:
            one_run(name, None)  # warm-up: FMUs unpacked, imports done
            recorded, bare = [], []
            for k in range(args.repeats):
                out = Path(tmp) / f"{name}{k}"
                out.mkdir()
                recorded.append(one_run(name, out))
                bare.append(one_run(name, None))
            with_rec, without = statistics.median(recorded), statistics.median(bare)
            print(f"| {name} | {with_rec:.2f} | {without:.2f} | {(with_rec - without) / without:.1%} |")


if __name__ == "__main__":
    main()
