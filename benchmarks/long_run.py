"""Memory of long runs through the command line: ``rover-cosim run`` of a slalom for 1 min, 1 h
and 4 h simulated (6 wheels, default 5 ms step, samples every 0.1 s), each in its own process.

Prints per run the wall time, the resident size of the process sampled every second
(largest and last), and the size of results.csv: flat means no growth with the duration.

    python benchmarks/long_run.py [--durations 60 3600 14400] [--wheels 6]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENARIO = """
name = "slalom_{seconds:g}s"
description = "T = 1.05 T_min, front wheels 5 deg left and right every 20 s, {seconds:g} s"
[vehicle]
wheels = {wheels}
initial_speed_kmh = 10.0
[run]
duration = {seconds!r}
output_interval = 0.1
[inputs.torque]
times = [0.0]
values = [1.05]
[inputs.steer]
times = {times}
values_deg = {values}
"""


def rss_mib(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except FileNotFoundError:
        pass
    return float("nan")


def write_slalom(path: Path, seconds: float, wheels: int, output_interval: float = 0.1, run_keys: str = "") -> Path:
    """The slalom scenario of ``seconds`` [s] at ``path``; ``run_keys`` are added to its [run] table."""
    times = [float(t) for t in range(0, int(seconds), 10)]
    values = [(0.0, 5.0, 0.0, -5.0)[k % 4] for k in range(len(times))]
    text = SCENARIO.format(seconds=float(seconds), wheels=wheels, times=times, values=values)
    path.write_text(text.replace("output_interval = 0.1", f"output_interval = {output_interval!r}\n{run_keys}".rstrip()))
    return path


def measure(seconds: float, wheels: int, work: Path) -> tuple[float, float, float, float]:
    scenario = write_slalom(work / f"slalom_{seconds:g}.toml", seconds, wheels)
    out = work / f"run_{seconds:g}"
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.apps.cli", "run", str(scenario), "--out", str(out), "--quiet"],
                            stdout=subprocess.DEVNULL)
    samples = []
    while proc.poll() is None:
        samples.append(rss_mib(proc.pid))
        time.sleep(1.0)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"rover-cosim run failed with exit code {proc.returncode}")
    samples = [s for s in samples if s == s]
    size = (out / "results.csv").stat().st_size / 2**20
    return wall, max(samples), samples[-1], size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--durations", type=float, nargs="+", default=[60.0, 3600.0, 14400.0], help="simulated seconds")
    parser.add_argument("--wheels", type=int, default=6)
    args = parser.parse_args()
    print("| simulated | wall [s] | largest RSS [MiB] | last RSS [MiB] | results.csv [MiB] |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="rover_long_") as tmp:
        for seconds in args.durations:
            wall, peak, last, size = measure(seconds, args.wheels, Path(tmp))
            print(f"| {seconds / 60:g} min | {wall:.0f} | {peak:.1f} | {last:.1f} | {size:.1f} |", flush=True)


if __name__ == "__main__":
    main()
