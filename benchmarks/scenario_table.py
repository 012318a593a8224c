"""Every shipped scenario as a user runs it, against its monolithic reference.

Per scenario: ``rover-cosim run SCENARIO --quiet --no-report`` (default
settings, recording and figures) and ``rover-cosim run SCENARIO --reference``,
each a child process pinned to one core (``--jobs 2`` runs two scenarios at a
time, one per core); then the steps, the real-time factor of the stepping
(``summary.json``), that of the whole process, and the largest deviation
from the reference over the run on X, Y, yaw, v_x, pitch, roll and every
wheel load, in % of the reference's range, the range floored at 1 m, 0.01
rad, 0.1 m/s and 10 % of the mean wheel load so that a signal that hardly
moves is not judged on noise. Prints a Markdown table, worst signal named.

    python benchmarks/scenario_table.py [--jobs 2] [--only NAME ...] [--with-long] [--run-args ARGS]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from orchestrator.cosim.results import RunResult
from orchestrator.rover.accuracy import largest_error

ROOT = Path(__file__).resolve().parent.parent
SKIPPED = {"static_table", "turn_comparison"}  # a table, and a comparison of steering geometries
LONG = {"traverse"}  # 950 s of simulated time: only with --with-long


def _run(args: list[str], core: int) -> tuple[float, str]:
    command = [sys.executable, "-c", "from orchestrator.apps.cli import entry_point; entry_point()", "run", *args]
    if shutil.which("taskset"):
        command = ["taskset", "-c", str(core), *command]
    t0 = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    return wall, "" if done.returncode == 0 else (done.stderr.strip().splitlines() or [f"exit {done.returncode}"])[-1]


def one_scenario(scenario: Path, out: Path, core: int, extra: list[str]) -> dict:
    row: dict = {"scenario": scenario.stem}
    wall, failure = _run([str(scenario), "--out", str(out / "cosim"), "--quiet", "--no-report", "--force", *extra], core)
    summary = json.loads((out / "cosim" / "summary.json").read_text()) if (out / "cosim" / "summary.json").is_file() else {}
    duration = summary.get("stop_time") or 0.0
    control = summary.get("scenario", {}).get("step_control")
    row.update(wheels=summary.get("scenario", {}).get("n_wheels"), status=failure or summary.get("status"), steps=summary.get("steps"),
               step="adaptive" if isinstance(control, dict) else "fixed", rtf=summary.get("real_time_factor"),
               process_rtf=duration / wall if wall > 0 else None)
    ref_wall, ref_failure = _run([str(scenario), "--reference", "--out", str(out / "reference"), "--quiet", "--no-report", "--figures", "none"], core)
    row["reference_wall"] = ref_wall
    if ref_failure:
        row["error"], row["worst"] = None, f"reference: {ref_failure}"
        return row
    files = sorted((out / "cosim").glob("results.*"))
    if not files:
        row["error"], row["worst"] = None, "no co-simulation results"
        return row
    cosim = RunResult.from_file(files[0])
    ref = RunResult.from_file(next((out / "reference").glob("results.*")))
    row["error"], row["worst"] = largest_error(cosim, ref)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", nargs="+", help="scenario names (default: every shipped one)")
    parser.add_argument("--with-long", action="store_true", help="also the 950 s traverse")
    parser.add_argument("--run-args", default="", help="more arguments of the co-simulated runs, e.g. '--step-control adaptive'")
    args = parser.parse_args()
    scenarios = sorted(p for p in (ROOT / "scenarios").glob("*.toml")
                       if p.stem not in SKIPPED and (args.with_long or p.stem not in LONG) and (not args.only or p.stem in args.only))
    with tempfile.TemporaryDirectory(prefix="rover_scenarios_") as tmp, ThreadPoolExecutor(args.jobs) as pool:
        futures = [pool.submit(one_scenario, s, Path(tmp) / s.stem, k % args.jobs, args.run_args.split()) for k, s in enumerate(scenarios)]
        rows = [f.result() for f in futures]
    print("| scenario | N | steps | step | RTF (stepping) | RTF (process) | largest error [% of range] | on | status |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        def fmt(value, spec):
            return "–" if value is None else format(value, spec)
        print(f"| {r['scenario']} | {r['wheels']} | {r['steps']} | {r['step']} | {fmt(r['rtf'], '.1f')} | {fmt(r['process_rtf'], '.1f')} |"
              f" {fmt(r['error'], '.2f')} | {r['worst']} | {r['status']} |")


if __name__ == "__main__":
    main()
