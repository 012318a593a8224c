"""No drift with error-controlled steps: an hour of slalom driving, adaptive against fixed steps.

Two units that integrate the same quantity can drift apart when the step
changes (the chassis' heave and pitch, and each wheel's unsprung position,
meet in the suspension force). This runs the 6-wheel slalom of
``long_run.py`` (steering 0, +5, 0, -5 deg, switching every 10 s) for an
hour twice, through ``rover-cosim run``: with adaptive steps (``--step-control adaptive``) and
with fixed 5 ms steps, a sample a second, each process pinned to its own core.
It prints, for heave, pitch, roll and every unsprung position, the largest
magnitude over the hour in each run, the largest magnitude in the last ten
minutes (bounded: no growth) and the largest difference between the runs;
and each run's wall time, steps and largest resident size.

    python benchmarks/drift.py [--seconds 3600] [--wheels 6]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from long_run import rss_mib, write_slalom  # noqa: E402

from orchestrator.cosim import RunResult  # noqa: E402


def run(scenario: Path, out: Path, core: int, extra: list[str]) -> subprocess.Popen:
    command = [sys.executable, "-m", "orchestrator.apps.cli", "run", str(scenario), "--out", str(out), "--quiet", "--no-report", *extra]
    if hasattr(os, "sched_setaffinity") and os.cpu_count() and os.cpu_count() > core:
        command = ["taskset", "-c", str(core), *command]
    return subprocess.Popen(command, stdout=subprocess.DEVNULL)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3600.0)
    parser.add_argument("--wheels", type=int, default=6)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="rover_drift_") as tmp:
        work = Path(tmp)
        scenario = write_slalom(work / "slalom.toml", args.seconds, args.wheels, output_interval=1.0)
        runs = {"adaptive": (work / "adaptive", ["--step-control", "adaptive"]), "fixed 5 ms": (work / "fixed", ["--step-control", "fixed"])}
        t0 = time.perf_counter()
        procs = {label: run(scenario, out, core, extra) for core, (label, (out, extra)) in enumerate(runs.items())}
        rss = {label: 0.0 for label in runs}
        walls: dict[str, float] = {}
        while len(walls) < len(procs):
            for label, proc in procs.items():
                if label in walls:
                    continue
                if proc.poll() is None:
                    rss[label] = max(rss[label], rss_mib(proc.pid))
                else:
                    if proc.returncode != 0:
                        raise RuntimeError(f"the {label} run failed with exit code {proc.returncode}")
                    walls[label] = time.perf_counter() - t0
            time.sleep(1.0)
        results = {label: RunResult.from_file(out / "results.csv") for label, (out, _) in runs.items()}
        summaries = {label: json.loads((out / "summary.json").read_text()) for label, (out, _) in runs.items()}
    a, f = results["adaptive"], results["fixed 5 ms"]
    print(f"{args.wheels}-wheel slalom, {args.seconds:g} s simulated, a sample a second\n")
    print("| run | wall [s] | real-time factor | steps | rejected | shortest step [ms] | longest step [ms] | largest resident size [MiB] |")
    print("|---|---|---|---|---|---|---|---|")
    for label, s in summaries.items():
        print(f"| {label} | {walls[label]:.0f} | {args.seconds / walls[label]:.1f} | {s['steps']} | {s['rejected_steps']} | "
              f"{s['min_step_used'] * 1e3:.2f} | {s['max_step_used'] * 1e3:.1f} | {rss[label]:.0f} |")
    signals = [("chassis.z", "heave [mm]", 1e3), ("chassis.pitch", "pitch [mrad]", 1e3), ("chassis.roll", "roll [mrad]", 1e3)]
    signals += [(f"wheel{i}.z_unsprung", f"wheel {i} unsprung z [mm]", 1e3) for i in range(1, args.wheels + 1)]
    last = a.time >= a.time[-1] - 600.0
    print("\n| signal | largest, adaptive | largest, fixed | last 10 min, adaptive | last 10 min, fixed | largest difference |")
    print("|---|---|---|---|---|---|")
    for name, label, scale in signals:
        if name not in a.names() or name not in f.names():
            continue
        xa, xf = a[name] * scale, np.interp(a.time, f.time, f[name]) * scale
        print(f"| {label} | {np.abs(xa).max():.3f} | {np.abs(xf).max():.3f} | {np.abs(xa[last]).max():.3f} | "
              f"{np.abs(xf[last]).max():.3f} | {np.abs(xa - xf).max():.4f} |")


if __name__ == "__main__":
    main()
