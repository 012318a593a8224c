"""The whole ``rover-cosim run`` process against its stepping, as a user runs it.

Runs ``rover-cosim run SCENARIO --quiet`` (default recording and report) as a
child process, pinned to one core where ``taskset`` is there, under each
``--figures`` choice in turn (the choices alternate, so that a drifting machine
moves them alike), and prints per choice the medians of the process' wall
time, of the stepping's (``summary.json``'s ``wall_time_s``: FMU
instantiation, the co-simulation and its recording) and of what is around it,
with the target of issue #34: the process within 2x its stepping plus 1 s.

    python benchmarks/bench_process.py [--scenario scenarios/front_steer.toml] [--repeats 3] [--figures key all none]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def one_run(scenario: Path, out: Path, figures: str) -> tuple[float, float]:
    """(process wall time, stepping wall time) [s] of one run."""
    command = [sys.executable, "-c", "from orchestrator.apps.cli import entry_point; entry_point()",
               "run", str(scenario), "--out", str(out), "--quiet", "--force", "--figures", figures]
    if shutil.which("taskset"):
        command = ["taskset", "-c", "0", *command]
    t0 = time.perf_counter()
    subprocess.run(command, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    return wall, json.loads((out / "summary.json").read_text())["wall_time_s"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "front_steer.toml")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--figures", nargs="+", default=["key", "all", "none"])
    args = parser.parse_args()
    times: dict[str, list[tuple[float, float]]] = {choice: [] for choice in args.figures}
    with tempfile.TemporaryDirectory(prefix="rover_process_") as tmp:
        one_run(args.scenario.resolve(), Path(tmp) / "warm-up", args.figures[0])
        for k in range(args.repeats):
            for choice in args.figures:
                times[choice].append(one_run(args.scenario.resolve(), Path(tmp) / f"{choice}{k}", choice))
    print(f"{args.scenario.name}: medians of {args.repeats} runs, one core" + ("" if shutil.which("taskset") else " (no taskset: unpinned)"))
    print("| --figures | process [s] | stepping [s] | around it [s] | 2x stepping + 1 s | within |")
    print("|---|---|---|---|---|---|")
    for choice, runs in times.items():
        wall = statistics.median(w for w, _ in runs)
        stepping = statistics.median(s for _, s in runs)
        around = statistics.median(w - s for w, s in runs)
        bound = 2.0 * stepping + 1.0
        print(f"| {choice} | {wall:.2f} | {stepping:.2f} | {around:.2f} | {bound:.2f} | {'yes' if wall <= bound else 'no'} |")


if __name__ == "__main__":
    main()
