"""Speed-up of a study on 2 Dask workers over 1 (front steering, 10 s, 6 wheels, 8 cases of soil draws).

    python benchmarks/bench_sweep.py [--cases 8] [--workers 1 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from orchestrator.apps.study import load_study, run_study
from orchestrator.rover.spec import default_fmu_dir

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=8)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    walls = {}
    with tempfile.TemporaryDirectory(prefix="rover_sweep_bench_") as tmp:
        study_file = Path(tmp) / "bench.toml"
        study_file.write_text(f"""
name = "bench"
base = "{SCENARIOS / 'front_steer.toml'}"
[grid]
"run.duration" = [10.0]
[monte_carlo]
draws = {args.cases}
seed = 7
[monte_carlo.uniform]
"soil.friction_angle_deg" = [30.0, 40.0]
""")
        study = load_study(study_file)
        for k in args.workers:
            t0 = time.perf_counter()
            rows = run_study(study, Path(tmp) / f"w{k}", workers=k, fmu_dir=default_fmu_dir(), progress=False, log=lambda *_: None)
            walls[k] = time.perf_counter() - t0
            assert all(r["status"] == "ok" for r in rows), rows
    print(f"{args.cases} cases of 10 s front steering (6 wheels), cluster start-up included")
    print("| workers | wall [s] | cases per minute | speed-up over 1 |")
    print("|---|---|---|---|")
    for k, wall in walls.items():
        print(f"| {k} | {wall:.1f} | {args.cases / wall * 60:.1f} | {walls[min(walls)] / wall:.2f} |")


if __name__ == "__main__":
    main()
