"""The cross-tool table: other FMI tools on our FMUs and our exported SSP, against our own master.

    taskset -c 0 python benchmarks/cross_tool.py [--wheels 6 8] [--out runs/cross_tool]

Exports ``scenarios/front_steer.toml`` for each wheel count, runs it with our master and with
every other master installed here (libcosim through libcosimpy, Ecos through ecospy, OMSimulator
built by ``benchmarks/build_omsimulator.sh`` with ``$ROVER_COSIM_OMSIMULATOR`` set to its install
prefix, CoFmuPy in a venv of its own named by ``$ROVER_COSIM_COFMUPY_PYTHON``), and
checks every built FMU with FMPy's validation and, when ``fmuCheck.linux64`` is on PATH, the
FMI Compliance Checker. A tool that is not installed is reported as not run, never as passed.
Prints a Markdown table (tool, version, what was run, result, wall time). Pin it to one core:
masters that step units on threads otherwise fight over Python's interpreter lock.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestrator.apps.export import export_ssp  # noqa: E402
from orchestrator.apps.runner import ensure_fmus, run_scenario  # noqa: E402
from orchestrator.apps.scenario import load_scenario  # noqa: E402
from orchestrator.tools.compliance import FAIL, check_fmu  # noqa: E402
from tests.third_party import masters  # noqa: E402

FMUS = ("Chassis", "WheelSuspension", "DriverSchedule", "Terrain", "SuspensionController")


def version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def omsimulator_version() -> str:
    prefix = os.environ.get(masters.OMSIMULATOR_ENV)
    if not prefix:
        return version("OMSimulator")
    return f"built from sources ({prefix})"


def cofmupy_version() -> str:
    try:
        python = masters.cofmupy_python()
    except masters.NotInstalled:
        return "not installed"
    run = subprocess.run([python, "-c", "import importlib.metadata as m; print(m.version('cofmupy'))"], capture_output=True, text=True)
    return run.stdout.strip() or "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheels", type=int, nargs="+", default=[6, 8])
    parser.add_argument("--out", type=Path, default=None, help="keep the archives and our runs here")
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="cross_tool_"))
    out.mkdir(parents=True, exist_ok=True)
    fmu_dir = ROOT / "fmus"
    ensure_fmus(fmu_dir, lambda *a: None)
    rows = []
    for n in args.wheels:
        scenario = load_scenario(ROOT / "scenarios" / "front_steer.toml", n_wheels=n)
        ssp = export_ssp(scenario, out / f"front_steer_{n}w.ssp", fmu_dir=fmu_dir)
        t0 = time.perf_counter()
        outcome = run_scenario(scenario, out / f"ours_{n}w", fmu_dir=fmu_dir, progress=False, figures="none", log=lambda *a: None)
        wall = time.perf_counter() - t0
        rows.append(("rover-cosim (ours)", version("rover-cosim"),
                     f"front_steer, {n} wheels, 30 s, default step control ({outcome.summary['steps']} steps)", "the reference row",
                     f"{wall:.2f} s"))
        from orchestrator.cosim.results import RunResult

        ours = RunResult.from_file(out / f"ours_{n}w" / "results.csv")
        for label, package, run, how in (
            ("libcosim (libcosimpy)", version("libcosimpy"), masters.libcosim, "the exported SSP as it is"),
            ("Ecos (ecospy)", version("ecospy"), masters.ecos, "the exported SSP as it is"),
            ("OMSimulator (Python API)", omsimulator_version(), masters.omsimulator, "the exported SSP as it is"),
            ("CoFmuPy", cofmupy_version(), masters.cofmupy, "a configuration made from the exported SSP"),
        ):
            what = f"{how}, front_steer, {n} wheels"
            t0 = time.perf_counter()
            try:
                theirs = run(ssp, scenario.step_size, scenario.duration)
            except masters.NotInstalled as exc:
                rows.append((label, package, what, f"not run: {exc}", ""))
                continue
            except Exception as exc:  # a master that fails is a result too
                rows.append((label, package, what, f"failed: {type(exc).__name__}: {exc}", ""))
                continue
            wall = time.perf_counter() - t0
            d = masters.largest_difference(ours, theirs)
            rows.append((label, package, what, "within " + ", ".join(f"{k} {v:.3f} %" for k, v in d.items()) + " of range",
                         f"{wall:.2f} s"))
    problems = {}
    from fmpy.validation import validate_fmu

    for name in FMUS:
        problems[name] = validate_fmu(str(fmu_dir / f"{name}.fmu"))
    bad = {k: v for k, v in problems.items() if v}
    rows.append(("FMPy", version("fmpy"), f"validate_fmu on the {len(FMUS)} FMUs", "no problem" if not bad else f"problems: {bad}", ""))
    fcc = shutil.which("fmuCheck.linux64") or shutil.which("fmuCheck")
    if fcc is None:
        rows.append(("FMI Compliance Checker", "not installed", "fmuCheck on every FMU", "not run: fmuCheck.linux64 not on PATH", ""))
    else:
        verdicts = {name: next(c for c in check_fmu(fmu_dir / f"{name}.fmu") if c.name == "FMI Compliance Checker") for name in FMUS}
        failed = [f"{k}: {v.reason}" for k, v in verdicts.items() if v.status == FAIL]
        rows.append(("FMI Compliance Checker", Path(fcc).name, "fmuCheck on every FMU", "; ".join(failed) or "0 warnings, 0 errors", ""))
    print("| tool | version | what was run | result | wall time |")
    print("|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
