"""The cost of ``isolate = true``: the front steering (6 wheels, 5 ms) stepped for ``--seconds``
with wheel 3 as the project's Python unit or the C wheel unit of tests/third_party, each in the
master's process and in a child process, and with every wheel isolated.

Prints the time per communication step (after initialization; the best of ``--repeats``) and the
extra time per step and isolated unit against the same system in process. Run it pinned to one
core (``taskset -c 0``) to compare with the other benchmarks; the children then share that core.

    taskset -c 0 python benchmarks/bench_isolation.py [--seconds 5] [--repeats 3]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.apps.scenario import load_scenario  # noqa: E402
from orchestrator.cosim import Execution, System  # noqa: E402
from orchestrator.rover.spec import UnitSpec  # noqa: E402
from orchestrator.rover.topology import rover_system  # noqa: E402
from tests.third_party.c_wheel import PORT_MAP, build_c_wheel  # noqa: E402

STEP = 0.005


def per_step(system: System, files, seconds: float, repeats: int) -> float:
    """Best wall time per step [s] over ``repeats`` runs of ``seconds``, initialization excluded."""
    best = float("inf")
    for _ in range(repeats):
        with Execution(system, files=files) as execution:
            execution.initialize()
            t0 = time.perf_counter()
            execution.step_until(seconds, STEP)
            best = min(best, (time.perf_counter() - t0) / round(seconds / STEP))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    scenario = load_scenario(ROOT / "scenarios" / "front_steer.toml")
    with tempfile.TemporaryDirectory() as tmp:
        c_fmu = build_c_wheel(Path(tmp))
        rows = []
        for label, c_wheel, isolated in (
            ("Python wheel 3, in process", False, ()), ("Python wheel 3, isolated", False, ("wheel3",)),
            ("C wheel 3, in process", True, ()), ("C wheel 3, isolated", True, ("wheel3",)),
            ("every wheel isolated (Python)", False, tuple(f"wheel{i}" for i in range(1, 7))),
        ):
            spec = scenario.system()
            if c_wheel:
                wheels = list(spec.wheels)
                wheels[2] = UnitSpec(fmu=c_fmu, port_map=PORT_MAP)
                spec = replace(spec, wheels=tuple(wheels))
            rover = rover_system(spec, scenario.inputs(spec.rover))
            try:
                system = rover.system
                system = System([replace(u, isolate=u.name in isolated) for u in system.units], system.connections, system.signals,
                                system.bounds)
                rows.append((label, len(isolated), c_wheel, per_step(system, rover.files, args.seconds, args.repeats)))
            finally:
                rover.close()
    baseline = {False: rows[0][3], True: rows[2][3]}
    print(f"front steering, 6 wheels, {STEP * 1e3:g} ms steps, {args.seconds:g} s, best of {args.repeats}")
    print("| system | per step [µs] | extra per step and isolated unit [µs] |")
    print("|---|---|---|")
    for label, n, c_wheel, t in rows:
        extra = f"{(t - baseline[c_wheel]) / n * 1e6:.0f}" if n else "-"
        print(f"| {label} | {t * 1e6:.0f} | {extra} |")


if __name__ == "__main__":
    main()
