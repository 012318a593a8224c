"""``rover-cosim demo``: the project as it is, in one command.

The thesis' static table and Chapter 5 maneuvers with the 6- against 8-wheel
and front- against double-steering comparisons, then what the project adds:
a crater-field traverse with its relief map and an animation, a slalom by
pure pursuit, the gradeability table, and a ride comparison of the passive
and the skyhook suspension on rough ground. Every run gets its report page;
``index.html`` links them all.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..rover.spec import default_fmu_dir
from .compare import compare_runs
from .runner import ensure_fmus, print_summary, run_scenario
from .scenario import load_scenario

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
GRADES_DEG = (0.0, 5.0, 10.0, 15.0)


@dataclass(frozen=True)
class DemoRun:
    """One run of the demo: a shipped scenario file, with overrides of its keys that keep the demo short."""

    folder: str
    scenario: str
    overrides: Mapping[str, Any] = field(default_factory=dict)
    note: str = ""  # what it shows, beside the scenario's own description
    animate: bool = False


RUNS = (
    DemoRun("static_table", "static_table"),
    DemoRun("accel_coast_6w", "accel_coast_6w"),
    DemoRun("accel_coast_8w", "accel_coast_8w"),
    DemoRun("front_steer", "front_steer"),
    DemoRun("double_steer", "double_steer"),
    DemoRun("motor_loss", "motor_loss"),
    DemoRun("crater_field", "crater_field", {"run.duration": 30.0}, "terrain: relief map, elevation, drive power, animation", animate=True),
    DemoRun("slalom_path", "slalom_path", {}, "path following by pure pursuit through five gates"),
    DemoRun("ride_passive", "rough_ride", {"run.duration": 20.0, "name": "ride_passive"}, "passive suspension on rough ground"),
    # the clipped continuous law: the on-off one's switching at the control rate shakes the seats (docs/ride.md)
    DemoRun("ride_skyhook", "rough_ride", {"run.duration": 20.0, "name": "ride_skyhook", "suspension.law": "skyhook_continuous"},
            "semi-active continuous skyhook on the same ground"),
)
COMPARISONS = {"compare_accel_coast_6w_8w": ("accel_coast_6w", "accel_coast_8w"),
               "compare_front_double_steer": ("front_steer", "double_steer"),
               "compare_ride_passive_skyhook": ("ride_passive", "ride_skyhook")}


def run_demo(out: Path, *, progress: bool = True, report: bool = True, log: Callable[[str], None] = print) -> list[str]:
    """Run the whole demo into ``out``; the folders whose runs failed."""
    ensure_fmus(default_fmu_dir())
    failed: list[str] = []
    lines: list[tuple[str, str]] = []
    for item in RUNS:
        scenario = load_scenario(SCENARIO_DIR / f"{item.scenario}.toml", overrides=item.overrides)
        log(f"== {item.folder}: {item.note or scenario.description}")
        # every figure: the demo is where the thesis' Chapter 5 figures (pitch, roll, sinkage, forces...) come from
        outcome = run_scenario(scenario, out / item.folder, progress=progress, animate=item.animate, figures="all")
        _report(report, out / item.folder)
        print_summary(outcome)
        lines.append((item.folder, f"{outcome.status}: {item.note or scenario.description or item.folder}"))
        if outcome.status != "ok":
            failed.append(item.folder)
    lines.append(("gradeability", _gradeability(out / "gradeability", report, log)))
    for name, (a, b) in COMPARISONS.items():
        if a in failed or b in failed:
            continue
        log(f"== {name}")
        log(compare_runs([out / a, out / b], out / name, report=report))
        lines.append((name, f"{a} against {b}, overlaid"))
    if report:
        from .report import demo_index

        log(f"demo index: {demo_index(out, lines)}")
    return failed


def _gradeability(folder: Path, report: bool, log: Callable[[str], None]) -> str:
    """The steady-climb table of 4, 6 and 8 wheels (model §8): ``gradeability.txt``, ``summary.json`` and its page."""
    from ..rover.static import format_grade_table, grade_table

    folder.mkdir(parents=True, exist_ok=True)
    rows = grade_table((4, 6, 8), GRADES_DEG)
    text = format_grade_table(rows)
    log("== gradeability\n" + text)
    (folder / "gradeability.txt").write_text(text + "\n")
    table = [{"n_wheels": r["n_wheels"], "grade_deg": c["grade_deg"], "T_grade_Nm": c["T_grade"], "front_wheel_load_N": c["wheel_load"][0],
              "rear_wheel_load_N": c["wheel_load"][-1], "front_slip": c["slip"][0], "rear_slip": c["slip"][-1],
              "gradeability_deg": r["gradeability_deg"]} for r in rows for c in r["grades"]]
    summary = {"status": "ok", "reason": None, "solver": "static",
               "scenario": {"name": "gradeability", "description": "steady straight climbs and the gradeability at the soil's slip limit"},
               "table": table}
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    _report(report, folder)
    return ", ".join(f"{r['n_wheels']} wheels climb {r['gradeability_deg']:.1f} deg" for r in rows)


def _report(report: bool, folder: Path) -> None:
    if report:
        from .report import run_report

        run_report(folder)
