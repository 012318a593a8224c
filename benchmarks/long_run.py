"""Memory over a long run: an hour of driving at the default step, samples streamed to CSV only.

Prints the resident set size every simulated 5 minutes; flat means no growth
beyond noise. 1 h at 5 ms with 6 wheels takes a few minutes here.

    python benchmarks/long_run.py [--hours 1] [--wheels 6]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from orchestrator.rover.inputs import DriveInputs, Schedule, uniform
from orchestrator.rover.run import run_cosimulation
from orchestrator.rover.spec import SystemSpec, default_fmu_dir
from orchestrator.rover.vehicle import Rover
from orchestrator.tools.build import build_fmus, fmus_up_to_date


def rss_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0)
    parser.add_argument("--wheels", type=int, default=6)
    args = parser.parse_args()
    fmu_dir = default_fmu_dir()
    if not fmus_up_to_date(fmu_dir):
        build_fmus(fmu_dir)
    rover = Rover.default(args.wheels)
    t_min = rover.minimum_torque()
    # a slalom at T_min: 5 deg left and right every 20 s, for the whole run
    stop = args.hours * 3600.0
    times = tuple(float(t) for t in range(0, int(stop), 10))
    steer = Schedule(times, tuple((0.0, 0.0873, 0.0, -0.0873)[k % 4] for k in range(len(times))))
    inputs = DriveInputs(uniform(args.wheels, Schedule.constant(1.05 * t_min)), uniform(args.wheels, steer, wheels=(1, 2)))
    system = SystemSpec(rover, initial_speed=10 / 3.6, fmu_dir=fmu_dir)
    samples: list[tuple[float, float, float]] = []
    wall0 = time.perf_counter()
    next_sample = [0.0]

    def watch(t: float) -> None:
        if t >= next_sample[0]:
            samples.append((t, time.perf_counter() - wall0, rss_mib()))
            next_sample[0] += 300.0

    with tempfile.TemporaryDirectory(prefix="rover_long_") as tmp:
        csv = Path(tmp) / "long.csv"
        run_cosimulation(system, inputs, stop_time=stop, output_interval=0.1, csv_path=csv, keep_in_memory=False, on_step=watch)
        size = csv.stat().st_size
    samples.append((stop, time.perf_counter() - wall0, rss_mib()))
    print(f"{args.hours:g} h simulated, {args.wheels} wheels, CSV {size / 2**20:.0f} MiB")
    print("| simulated [min] | wall [s] | RSS [MiB] |")
    print("|---|---|---|")
    for t, wall, rss in samples:
        print(f"| {t / 60:.0f} | {wall:.0f} | {rss:.1f} |")
    print(f"RSS growth from 5 min to the end: {samples[-1][2] - samples[1][2]:+.1f} MiB")


if __name__ == "__main__":
    main()
