"""Running a scenario end to end: FMUs, co-simulation (or reference), results, summary, figures."""

from __future__ import annotations

import json
import math
import platform
import sys
import time as wallclock
from dataclasses import asdict, dataclass, replace
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

from wheel_fmu.unit import has_suspension_elements

from ..cosim import ConfigurationError, CoSimulationError, RunawayError, RunResult, RunSettings, simulate
from ..cosim.checkpoints import CheckpointError, read_checkpoint
from ..cosim.run import MAX_STEPS
from ..fmi import FmuCallError, FmuError
from ..rover.figure_sets import FIGURE_POINTS, KEY_RUN_FIGURES, check_figure_choice, recorded_wheels
from ..rover.key_figures import KeyFigures, key_figures, motion
from ..rover.ride import RideMetrics, ride_figures
from ..rover.run import STEP_CONTROL, run_cosimulation
from ..rover.scenario import ParameterSetting
from ..rover.spec import BATTERY, SystemSpec, default_fmu_dir
from ..rover.static import format_static_table, static_table
from ..ssp import SspError, read_ssp
from ..tools.build import build_fmus, built_fmi_version, fmus_up_to_date
from .scenario import Scenario, ScenarioError

CHECKPOINT_FILE = "checkpoint.pkl"
STEP_KEYS = ("steps", "rejected_steps", "kept_over_tolerance", "min_step_used", "max_step_used")  # what the run's steps were, for summary.json
TERMINATION_KEYS = ("terminated_by", "terminated_at")  # where a unit ended the run
BATTERY_EMPTY = "battery empty"  # the status of a run the rover's battery ended


@dataclass
class RunOutcome:
    out_dir: Path
    status: str  # "ok", "failed", "battery empty" or "terminated by UNIT" (a unit ended the run: complete, exit 0)
    reason: str | None
    summary: dict[str, Any]
    result: RunResult | None


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for package in ("rover-cosim", "fmpy", "pythonfmu", "numpy", "scipy", "matplotlib"):
        try:
            out[package] = importlib_metadata.version(package)
        except importlib_metadata.PackageNotFoundError:
            out[package] = "not installed"
    return out


def ensure_fmus(fmu_dir: Path, log=print) -> None:
    """Build the default FMUs into ``fmu_dir`` unless they are there and current (in the FMI version
    of those there: ``build-fmus --fmi-version 3 --out DIR`` and ``ROVER_COSIM_FMUS=DIR`` run FMI 3.0)."""
    version = built_fmi_version(fmu_dir)
    if not fmus_up_to_date(fmu_dir, version):
        log(f"building the FMI {version}.0 FMUs into {fmu_dir}/ ...")
        build_fmus(fmu_dir, version)


def _write_json(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_suffix(".json.part")
    tmp.write_text(json.dumps(data, indent=2, default=_json_default) + "\n")
    tmp.replace(path)


def _json_default(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    raise TypeError(f"not JSON serialisable: {value!r}")


def run_scenario(scenario: Scenario, out_dir: str | Path, *, reference: bool = False, fmu_dir: Path | None = None, progress: bool = True,
                 figures: str = "key", log=print, force: bool = False, animate: bool = False, resume: dict | None = None) -> RunOutcome:
    """Run ``scenario`` and write ``results.csv`` (or ``results.parquet``), ``summary.json`` and
    ``figures/`` into ``out_dir``: ``figures`` "key" (those a user looks at first), "all" or "none"
    (:data:`~orchestrator.rover.figure_sets.FIGURE_CHOICES`).

    The samples are streamed to the file and held nowhere else: the key
    figures are accumulated as the run goes and the figures drawn from the
    file afterwards, decimated to at most ``FIGURE_POINTS`` samples per
    signal (``orchestrator.rover.figures``), so memory stays flat whatever the
    duration. A run of more than ``MAX_STEPS`` steps
    (``orchestrator.cosim.run``), or whose output would not fit on the disk,
    is refused before its first step unless ``force``. The summary is written
    whatever happens: a failed run is marked ``status = "failed"`` with its
    reason, and the file holds every step up to the failure.

    With ``[run] checkpoint_interval`` the run writes ``checkpoint.pkl`` into
    ``out_dir`` as it goes (removed when it completes); :func:`resume_run`
    continues it from there after a kill. ``resume`` is that checkpoint's data.
    """
    check_figure_choice(figures)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if scenario.kind == "static":
        return _run_static(scenario, out, log)
    if reference and scenario.checkpoint_interval is not None:
        raise ScenarioError(scenario.file, "run.checkpoint_interval", "checkpoints are for co-simulation runs; --reference solves in one go")
    checkpoint = out / CHECKPOINT_FILE
    if resume is None:
        checkpoint.unlink(missing_ok=True)  # a killed earlier run's: this run starts afresh
    _clear_figures(out)
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    summary: dict[str, Any] = {"status": "running", "reason": None, "solver": "reference" if reference else "co-simulation",
                               "scenario": scenario.as_dict(), "versions": versions(), "step_size": scenario.step_size,
                               "stop_time": scenario.duration, "figures": figures}
    csv = out / f"results.{scenario.record_format}"
    system = scenario.system(fmu_dir)
    inputs = scenario.inputs(system.rover)
    if resume is not None:
        summary["resumed_at"] = resume["execution"].time
    if scenario.checkpoint_interval is not None:
        summary["checkpoint"] = str(checkpoint)
        if resume is None:
            _write_json(out / "summary.json", summary)  # a killed run's folder says what it was
    result: RunResult | None = None
    status, reason = "ok", None
    t0 = wallclock.perf_counter()
    try:
        if reference:
            result = _solve_reference(scenario, system, inputs, csv, summary)
        else:
            if system.chassis.fmu is None or any(w.fmu is None for w in system.wheels):
                ensure_fmus(fmu_dir, log)
            settings = scenario.run_settings(
                output_path=csv, progress=progress, keep_in_memory=False, max_steps=None if force else MAX_STEPS, check_disk=not force,
                checkpoint_path=checkpoint, checkpoint_data={"scenario": scenario, "fmu_dir": str(fmu_dir), "force": force}, resume=resume,
            )
            result = _cosimulate(scenario, system, inputs, settings, summary)
            status, reason = run_status(summary)
            if system.drivetrain is not None and summary.get("terminated_by") == BATTERY:  # it ends a run only when empty (model §13)
                status, reason = BATTERY_EMPTY, f"the battery was empty at t = {summary['terminated_at']:.6g} s"
    except CoSimulationError as exc:
        status, reason = "failed", str(exc)
        summary["fmus"] = exc.result.metadata.get("fmus")
        if isinstance(exc.cause, FmuCallError):
            summary["failed_unit"], summary["failed_call"] = exc.cause.unit, exc.cause.function
        result = RunResult.from_file(csv, max_points=FIGURE_POINTS) if csv.is_file() else exc.result
    except (ScenarioError, ConfigurationError, FmuError, CheckpointError):
        raise  # found before the first step: nothing was computed
    except KeyboardInterrupt:
        status, reason = "failed", "interrupted"
    except Exception as exc:  # anything else still leaves a summary behind
        status, reason = "failed", f"{type(exc).__name__}: {exc}"
    # a resumed run's wall time is that of every segment: the real-time factor is the whole run's
    summary["wall_time_s"] = wallclock.perf_counter() - t0 + (resume["wall_time_s"] if resume is not None else 0.0)
    outcome = _finish(out, summary, result, status, reason, scenario.duration, figures, scenario.n_wheels)
    _scenario_figures(scenario, system, result, outcome, out, figures, animate, log)
    return outcome


def _solve_reference(scenario: Scenario, system: SystemSpec, inputs, csv: Path, summary: dict[str, Any]) -> RunResult:
    """The monolithic reference of ``scenario``, written to ``csv``; its key figures into ``summary``."""
    from ..rover.reference import simulate_reference  # scipy's integrators: imported only where a reference is solved

    if any(isinstance(e, ParameterSetting) for e in scenario.events):
        raise ScenarioError(scenario.file, "events", "parameter events are not supported by --reference (motor failures are)")
    if any(u.get("fmu") for u in scenario.units.values()):
        raise ScenarioError(scenario.file, "units", "--reference solves the project's own equations; it cannot stand in for third-party FMUs")
    result = simulate_reference(
        system.rover, inputs, initial_speed=scenario.initial_speed, stop_time=scenario.duration,
        output_interval=scenario.output_interval or scenario.step_size, terrain=scenario.terrain, suspension=system.suspension,
        seats=scenario.seats, drivetrain=system.drivetrain, active_suspension=system.active_suspension,
        motor_failures={f.wheel_index: (f.time, f.locked) for f in scenario.motor_failures()},
    )
    result.to_csv(csv)
    seat_figures, summary["ride_note"] = ride_figures(result, scenario.n_wheels, len(scenario.seats), scenario.ride_start)
    summary["key_figures"] = {**key_figures(result, scenario.n_wheels, scenario.settling_time), **seat_figures}
    summary["steps"] = None
    return result


def _cosimulate(scenario: Scenario, system: SystemSpec, inputs, settings: RunSettings, summary: dict[str, Any]) -> RunResult:
    """The co-simulation of ``scenario`` under ``settings`` (streaming to its output file), its key figures and ride
    figures accumulated as it goes into ``summary``, even when it fails; the result read back for the figures."""
    accumulated = KeyFigures(scenario.n_wheels, scenario.settling_time)
    ride = RideMetrics(scenario.n_wheels, len(scenario.seats), scenario.ride_start)
    try:
        done = run_cosimulation(system, inputs, settings.replace(consumers=[accumulated, ride]), events=scenario.parameter_events())
    except RunawayError as exc:
        raise ScenarioError(scenario.file, "run.duration, run.step, run.output_interval", f"{exc}; change them or pass --force") from None
    finally:
        seat_figures, summary["ride_note"] = ride.figures()
        summary["key_figures"] = {**accumulated.figures(), **seat_figures}
    summary.update({key: done.metadata.get(key) for key in STEP_KEYS}, fmus=done.metadata.get("fmus"),
                   skipped_parameters=done.metadata.get("skipped_parameters"))
    summary.update({key: done.metadata[key] for key in TERMINATION_KEYS if key in done.metadata})
    return RunResult.from_file(settings.output_path, max_points=FIGURE_POINTS)


def _scenario_figures(scenario: Scenario, system: SystemSpec, result: RunResult | None, outcome: RunOutcome, out: Path,
                      figures: str, animate: bool, log) -> None:
    """The figures of a terrain, a steered, a suspension or a drivetrain run beside the common ones (under ``figures``
    "key" as under "all": they are what such a run is about), and the animation."""
    draw = figures != "none"
    steered = scenario.path is not None or scenario.yaw_rate is not None or scenario.steering not in ("front", "double", "none")
    elements = any(has_suspension_elements(w) for w in system.rover.wheels)
    extra = scenario.terrain is not None or steered or scenario.suspension is not None or system.drivetrain is not None or elements
    if result is None or len(result.time) <= 1 or not (draw and extra or animate):
        return
    # matplotlib and the figure modules: imported only where figures are drawn
    from ..rover.drivetrain_figures import plot_drivetrain_run
    from ..rover.figures import plot_ride
    from ..rover.steering_figures import plot_steering_run
    from ..rover.suspension_figures import plot_suspension_run
    from ..rover.terrain_figures import animate_run, plot_terrain_run

    positions = system.rover.positions()
    title = f"{scenario.name} ({scenario.n_wheels} wheels)"
    if draw and scenario.terrain is not None:
        plot_terrain_run(result, scenario.terrain, positions, out / "figures", title)
    if draw and steered:
        plot_steering_run(result, positions, out / "figures", title, path=None if scenario.path is None else scenario.path.points)
    if draw and scenario.suspension is not None:
        plot_ride(result, scenario.n_wheels, out / "figures", title, outcome.summary.get("key_figures"))
    if draw and system.drivetrain is not None:
        plot_drivetrain_run(result, system.motored(), scenario.terrain, positions, out / "figures", title)
    if draw and (elements or scenario.suspension is not None):
        plot_suspension_run(result, system.rover.wheels, system.rover.labels(), out / "figures", title, scenario.settling_time)
    if animate:
        log(f"animation: {animate_run(result, scenario.terrain, positions, out / 'figures' / 'animation.mp4')}")


def _clear_figures(out: Path) -> None:
    """Remove the PNG figures an earlier run left in ``out/figures``: a run under another ``figures`` choice
    (or another scenario) would otherwise leave them beside this run's, and its report would show them."""
    for png in (out / "figures").glob("*.png"):
        png.unlink()


def resume_run(run_dir: str | Path, *, progress: bool = True, figures: str = "key", log=print) -> RunOutcome:
    """Continue the run in ``run_dir`` that was killed, from its last checkpoint: the same scenario,
    FMUs and settings; ``results.csv`` then ends as the uninterrupted run's would (byte for byte)."""
    folder = Path(run_dir)
    data = read_checkpoint(folder / CHECKPOINT_FILE)
    caller = data["caller"]
    if not isinstance(caller, dict) or not isinstance(caller.get("scenario"), Scenario):
        raise CheckpointError(f"{folder / CHECKPOINT_FILE}: not the checkpoint of a scenario run")
    log(f"resuming {caller['scenario'].name} in {folder}/ from t = {data['execution'].time:g} s")
    return run_scenario(caller["scenario"], folder, fmu_dir=Path(caller["fmu_dir"]), progress=progress, figures=figures, log=log,
                        force=caller["force"], resume=data)


def _finish(out: Path, summary: dict[str, Any], result: RunResult | None, status: str, reason: str | None, duration: float,
            figures: str, n_wheels: int | None) -> RunOutcome:
    """Complete and write the summary, draw the common ``figures`` of a rover run."""
    wall = summary["wall_time_s"]
    if "terminated_at" in summary and result is not None and len(result.time):
        duration = float(result.time[-1] - result.time[0])
    summary.update(status=status, reason=reason, real_time_factor=duration / wall if finished(status) and wall > 0 else None)
    if result is not None:
        if n_wheels is not None and "key_figures" not in summary:
            summary["key_figures"] = key_figures(result, n_wheels)
        summary["motion"] = motion(summary.get("key_figures") or {})
        summary["recorded_until"] = float(result.time[-1]) if len(result.time) else None
    _write_json(out / "summary.json", summary)
    if figures != "none" and n_wheels is not None and result is not None and len(result.time) > 1:
        from ..rover.figures import plot_run

        plot_run(result, n_wheels, out / "figures", title=f"{summary['scenario']['name']} ({n_wheels} wheels)",
                 only=KEY_RUN_FIGURES if figures == "key" else None)
    return RunOutcome(out, status, reason, summary, result)


def run_ssp(
    path: Path, out_dir: str | Path, *, stop_time: float | None = None, step_size: float | None = None, progress: bool = True,
    figures: str = "key", step_control: str | None = None, tolerance: float | None = None, loops: str = "auto",
) -> RunOutcome:
    """Run the SSP archive at ``path`` (its default experiment, coupling and step control unless
    ``stop_time``, ``step_size``, ``step_control`` ("fixed" or "adaptive") or ``tolerance`` say otherwise;
    ``loops``: what becomes of algebraic loops, :class:`~orchestrator.cosim.System`'s) and write
    ``results.csv``, ``summary.json`` and, for a rover, ``figures/`` (``figures`` as :func:`run_scenario`'s)."""
    check_figure_choice(figures)
    out = Path(out_dir)
    with read_ssp(path) as archive:
        stop = stop_time if stop_time is not None else archive.stop_time
        step = step_size if step_size is not None else archive.step_size
        control = archive.step_control
        if step_control == "fixed":
            control = None
        elif step_control == "adaptive" or (tolerance is not None and control is not None):
            control = replace(control or STEP_CONTROL, **({"tolerance": tolerance} if tolerance is not None else {}))
        elif tolerance is not None:
            raise ValueError(f"{path}: --tolerance applies to error-controlled steps; the archive steps fixed (add --step-control adaptive)")
        if stop is None:
            raise SspError(f"{path}: SystemStructure.ssd: DefaultExperiment: no stopTime; give --stop")
        if step is None:
            raise SspError(f"{path}: SystemStructure.ssd: DefaultExperiment: no step size (no FixedStepAlgorithm annotation); give --step")
        created = not out.exists()
        out.mkdir(parents=True, exist_ok=True)
        _clear_figures(out)
        summary: dict[str, Any] = {
            "status": "running", "reason": None, "solver": "co-simulation", "ssp": str(path),
            "scenario": {"name": archive.name, "file": str(path)}, "versions": versions(), "step_size": step, "stop_time": stop,
            "coupling": archive.algorithm, "step_control": "fixed" if control is None else {"adaptive": asdict(control)},
            "figures": figures,
        }
        interval = archive.output_interval if archive.output_interval and step_size is None else None
        t0 = wallclock.perf_counter()
        try:
            result = simulate(replace(archive.system, loops=loops), stop_time=stop, step_size=step, start_time=archive.start_time,
                              output_interval=interval, output_path=out / "results.csv", progress=progress, algorithm=archive.algorithm,
                              predictor=archive.predictor, step_control=control)
            status, reason = run_status(result.metadata)
            summary.update({key: result.metadata.get(key) for key in STEP_KEYS}, fmus=result.metadata["fmus"])
            summary.update({key: result.metadata[key] for key in (*TERMINATION_KEYS, "warnings") if key in result.metadata})
        except CoSimulationError as exc:
            result, status, reason = exc.result, "failed", str(exc)
        except BaseException as exc:  # refused before the first step: leave no empty output folder behind
            if created and out.is_dir() and not any(out.iterdir()):
                out.rmdir()
            if isinstance(exc, ConfigurationError):
                raise ConfigurationError([f"{path}: {p}" for p in exc.problems]) from None
            if isinstance(exc, RunawayError):
                raise SspError(f"{path}: SystemStructure.ssd: DefaultExperiment: {exc}; give a shorter --stop or a longer --step") from None
            if isinstance(exc, ValueError):
                raise SspError(f"{path}: {exc}") from None
            raise
        summary["wall_time_s"] = wallclock.perf_counter() - t0
    return _finish(out, summary, result, status, reason, stop - archive.start_time, figures, _rover_wheels(result))


def run_status(metadata: dict[str, Any]) -> tuple[str, str | None]:
    """A finished run's status and reason from its metadata: ``"ok"``, or ``"terminated by UNIT"`` where a unit ended it."""
    unit = metadata.get("terminated_by")
    if unit is None:
        return "ok", None
    return f"terminated by {unit}", f"{unit} asked to end the simulation at t = {metadata['terminated_at']:.6g} s"


def finished(status: str) -> bool:
    """Whether a run of ``status`` ran as it should: to its end, or to where a unit ended it."""
    return status in ("ok", BATTERY_EMPTY) or status.startswith("terminated by ")


def _rover_wheels(result: RunResult) -> int | None:
    """The wheel count of a run that records the rover's signals, else None."""
    n = recorded_wheels(result)
    return n if n >= 2 and "chassis.X" in result.names() else None


def _run_static(scenario: Scenario, out: Path, log) -> RunOutcome:
    rows = static_table(scenario.static_wheels)
    with (out / "static.csv").open("w") as f:
        f.write(",".join(rows[0]) + "\n")
        for row in rows:
            f.write(",".join(repr(v) for v in row.values()) + "\n")
    log(format_static_table(rows))
    summary = {"status": "ok", "reason": None, "solver": "static", "scenario": scenario.as_dict(), "versions": versions(), "table": rows}
    _write_json(out / "summary.json", summary)
    return RunOutcome(out, "ok", None, summary, None)


def print_summary(outcome: RunOutcome, stream=None) -> None:
    s = outcome.summary
    if s.get("solver") == "static":
        return
    lines = [f"{s['scenario']['name']}: {outcome.status}" + (f" ({outcome.reason})" if outcome.reason else "")]
    if s.get("wall_time_s") is not None:
        rtf = s.get("real_time_factor")
        steps = s.get("steps")
        lines.append(
            f"  wall time {s['wall_time_s']:.2f} s" + (f", {steps} steps" if steps else "") + (f", real-time factor {rtf:.1f}" if rtf else "")
        )
    lines += [f"  warning: {w}" for w in s.get("warnings") or []]
    if s.get("motion"):
        lines.append(f"  {'motion at the end':<22} {s['motion']}")
    for key, value in s.get("key_figures", {}).items():
        lines.append(f"  {key:<22} {value:.6g}")
    lines.append(f"  results in {outcome.out_dir}/")
    print("\n".join(lines), file=stream or sys.stdout)  # the stream of now, not of the import (a test's capture)
