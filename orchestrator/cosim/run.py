"""``simulate``: a whole run from start to stop on fixed steps, as a plain function.

It wraps an :class:`~.execution.Execution` with a recorder (in memory and/or
a streamed CSV), the signal guard and an optional progress bar; Ctrl-C stops
it between two steps. On any failure the instances are freed and
:class:`CoSimulationError` carries the results up to the last good step.
With a checkpoint interval the whole run is written to a checkpoint file as
it goes (:mod:`.checkpoints`), and ``resume`` continues it from there in a
new process: the results file then ends as an uninterrupted run's would.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import shutil
import signal
import threading
import time as wallclock
from collections.abc import Callable, Sequence
from pathlib import Path

from ..fmi import FmuCallError, FmuFile
from .checkpoints import CheckpointError, write_checkpoint
from .execution import Execution, Manipulator
from .observers import Progress, Recorder, SignalError, SignalGuard, on_grid
from .results import RunResult
from .stepping import AdaptiveSteps, StepController
from .system import ConfigurationError, System

MAX_STEPS = 10**8  # beyond this a run is refused unless forced: hours of wall time per 1e7 steps
BYTES_PER_CSV_VALUE = 22  # what repr() of a double and its comma take, on average
BYTES_PER_PARQUET_VALUE = 8


class RunawayError(ValueError):
    """A run refused before its first step: too many steps, or more output than the disk holds."""


class CoSimulationError(RuntimeError):
    """A run that stopped early; ``result`` holds everything up to the last good step."""

    def __init__(self, message: str, result: RunResult, cause: BaseException | None = None) -> None:
        super().__init__(message)
        self.result = result
        self.cause = cause


def check_grid(start_time: float, stop_time: float, step_size: float, output_interval: float | None) -> tuple[int, int]:
    """(steps, steps per recorded sample) of a fixed-step run; ValueError naming the bad argument."""
    if not (math.isfinite(step_size) and step_size > 0.0):
        raise ValueError(f"step_size must be a positive number of seconds, got {step_size!r}")
    if not (math.isfinite(stop_time) and stop_time > start_time):
        raise ValueError(f"stop_time ({stop_time!r}) must be after start_time ({start_time!r})")
    n_steps = int(round((stop_time - start_time) / step_size))
    if abs(n_steps * step_size - (stop_time - start_time)) > 1e-9 * max(1.0, stop_time):
        raise ValueError(f"the run length {stop_time - start_time} s is not a whole number of steps of {step_size} s")
    every = 1 if output_interval is None else int(round(output_interval / step_size))
    if every < 1 or abs(every * step_size - (output_interval or step_size)) > 1e-9:
        raise ValueError(f"output_interval ({output_interval}) must be a positive multiple of step_size ({step_size})")
    return n_steps, every


def check_adaptive_grid(start_time: float, stop_time: float, step_size: float, control: AdaptiveSteps,
                        output_interval: float | None) -> tuple[int, int]:
    """(steps of ``step_size`` the run spans, rows it records) of an error-controlled run; ValueError naming the bad argument."""
    if not (math.isfinite(step_size) and step_size > 0.0):
        raise ValueError(f"step_size must be a positive number of seconds, got {step_size!r}")
    if not (math.isfinite(stop_time) and stop_time > start_time):
        raise ValueError(f"stop_time ({stop_time!r}) must be after start_time ({start_time!r})")
    quanta = (stop_time - start_time) / control.min_step
    if abs(quanta - round(quanta)) > 1e-9 * max(1.0, quanta):
        raise ValueError(f"the run length {stop_time - start_time} s is not a whole number of min_step ({control.min_step} s)")
    if output_interval is not None and not (math.isfinite(output_interval) and output_interval > 0.0):
        raise ValueError(f"output_interval must be a positive number of seconds, got {output_interval!r}")
    n_steps = max(1, round((stop_time - start_time) / step_size))
    return n_steps, n_steps if output_interval is None else int((stop_time - start_time) / output_interval)


def simulate(
    system: System,
    *,
    stop_time: float,
    step_size: float,
    start_time: float = 0.0,
    output_interval: float | None = None,
    algorithm: str = "gauss-seidel",
    predictor: str = "linear",
    manipulators: Sequence[Manipulator] = (),
    record: Sequence[str] | None = None,
    output_path: str | Path | None = None,
    keep_in_memory: bool = True,
    consumers: Sequence = (),
    progress: bool = False,
    on_step: Callable[[float], None] | None = None,
    files: dict[Path, FmuFile] | None = None,
    max_steps: int | None = MAX_STEPS,
    check_disk: bool = True,
    checkpoint_interval: float | None = None,
    checkpoint_path: str | Path | None = None,
    checkpoint_data: object = None,
    resume: dict | None = None,
    step_control: AdaptiveSteps | None = None,
) -> RunResult:
    """Co-simulate ``system`` from ``start_time`` to ``stop_time`` [s] on steps of ``step_size``.

    ``output_interval`` (a multiple of the step; default every step) sets how
    often the system's signals are recorded, ``record`` keeps those matching
    any of its patterns (``mass*.x``). With ``output_path`` (.csv or
    .parquet) the rows are written as the run goes; with
    ``keep_in_memory=False`` they are only written there (and handed to
    ``consumers``), so memory stays flat however long the run. A run of more
    than ``max_steps`` steps (None: no limit), or whose output would not fit
    on the disk (with ``check_disk``), is refused before anything is instantiated
    (:class:`RunawayError`). ``on_step(t)`` is called after each step with the time
    reached (its exceptions stop the run like any failure). The result's metadata holds the FMUs (path and sha256),
    the step, the steps taken, the wall time and the real-time factor.

    With ``checkpoint_interval`` [s of simulated time, a multiple of the step]
    the run writes ``checkpoint_path`` (atomically) at every multiple of it,
    holding also ``checkpoint_data`` (the caller's, e.g. what it needs to set
    the run up again); every unit must be able to serialize its state, which
    is checked before the first step. ``resume`` (a checkpoint file's data, see
    :func:`~.checkpoints.read_checkpoint`) continues such a run: the same system,
    FMUs and settings, the results file cut back to the checkpoint and continued.

    With ``step_control`` (:class:`~.stepping.AdaptiveSteps`) the steps are
    error-controlled: ``step_size`` is the first one (and the one after every
    breakpoint), the run length and ``checkpoint_interval`` must be multiples of
    its ``min_step``, ``output_interval`` may be any interval (the samples are
    interpolated between communication points, with the column
    ``master.step_size``), and ``max_steps`` counts steps of ``step_size``. The
    metadata's ``steps``, ``rejected_steps``, ``min_step_used`` and
    ``max_step_used`` say what the controller did.
    """
    if not keep_in_memory and output_path is None and not consumers:
        raise ValueError("keep_in_memory=False needs an output_path or consumers: the samples must go somewhere")
    adaptive = step_control is not None
    grid_step = step_control.min_step if adaptive else step_size
    if adaptive:
        n_steps, rows = check_adaptive_grid(start_time, stop_time, step_size, step_control, output_interval)
    else:
        n_steps, every = check_grid(start_time, stop_time, step_size, output_interval)
        rows = n_steps // every
    if max_steps is not None and n_steps > max_steps:
        raise RunawayError(f"{n_steps:.3g} steps ({stop_time - start_time:g} s in steps of {step_size:g} s) exceed the limit of {max_steps:.3g}")
    checkpoint_every = _checkpoint_steps(checkpoint_interval, checkpoint_path, grid_step, output_path)
    settings = {"start_time": start_time, "stop_time": stop_time, "step_size": step_size, "output_interval": output_interval,
                "algorithm": algorithm, "predictor": predictor, "record": None if record is None else list(record),
                "output_path": None if output_path is None else Path(output_path).name,
                "step_control": None if step_control is None else dataclasses.asdict(step_control)}
    execution = Execution(system, algorithm=algorithm, predictor=predictor, start_time=start_time, stop_time=stop_time,
                          manipulators=manipulators, files=files)
    controller: StepController | None = None
    metadata: dict = {
        "coupling": algorithm, "predictor": predictor, "step_size": step_size, "stop_time": stop_time, "start_time": start_time,
        "step_control": "fixed" if step_control is None else {"adaptive": dataclasses.asdict(step_control)},
        "fmus": {u.name: {"path": str(u.fmu.path), "sha256": _sha256(u.fmu.path)} for u in execution.bound.units},
    }
    try:
        unserializable = execution.serialization_problems() if checkpoint_every is not None else []
        if unserializable:
            raise ConfigurationError([f"checkpoint_interval: {p}" for p in unserializable])
        if resume is not None:
            _check_resumable(resume, settings, metadata["fmus"])
        interval = output_interval if adaptive else every * step_size
        recorder = Recorder(execution.signal_names, interval=interval, start_time=start_time, path=output_path,
                            keep_in_memory=keep_in_memory, select=record, consumers=consumers,
                            resume=None if resume is None else resume["recorder"], variable_steps=adaptive)
        if output_path is not None and check_disk:
            _check_disk(Path(output_path), rows + 2, len(recorder.names) + 1, keep=resume is not None)
    except BaseException:
        execution.terminate()
        raise
    wall_before = 0.0 if resume is None else resume["wall_time_s"]
    if resume is not None:
        metadata["resumed_at"] = resume["execution"].time
    bar = Progress(start_time, stop_time) if progress else None
    # Ctrl-C sets a flag checked between steps: raised asynchronously, the
    # KeyboardInterrupt could land inside a Python unit's code, where
    # pythonfmu turns it into a fatal error of that unit.
    interrupted: list[bool] = []
    previous_handler = None
    if threading.current_thread() is threading.main_thread():
        previous_handler = signal.signal(signal.SIGINT, lambda *_: interrupted.append(True))
    t_wall = wallclock.perf_counter()
    observers = [SignalGuard(execution), recorder, *([bar] if bar else [])]
    try:
        execution.observers = observers if resume is None else []  # a resumed run's start was recorded before
        execution.initialize()
        if resume is not None:
            execution.resume(resume["execution"])
            execution.observers = observers
        def write(**extra) -> None:
            write_checkpoint(checkpoint_path, {
                "caller": checkpoint_data, "settings": settings, "fmus": metadata["fmus"], "execution": execution.checkpoint(),
                "recorder": recorder.checkpoint(), "wall_time_s": wall_before + wallclock.perf_counter() - t_wall, **extra,
            })

        if adaptive:
            every_checkpoint = None if checkpoint_every is None else checkpoint_every * grid_step
            controller = StepController(execution, step_control, stop_time, step_size,
                                        breaks=None if every_checkpoint is None else _next_multiple(start_time, every_checkpoint))
            if resume is not None:
                controller.restore(resume["stepper"])
            while not controller.done():
                if interrupted:
                    raise KeyboardInterrupt
                controller.step()
                if on_step is not None:
                    on_step(execution.time)
                if every_checkpoint is not None and not controller.done() and on_grid(execution.time, start_time, every_checkpoint):
                    write(stepper=controller.state())
        else:
            for _ in range(n_steps - execution.steps):
                if interrupted:
                    raise KeyboardInterrupt
                execution.step(step_size)
                if on_step is not None:
                    on_step(execution.time)
                if checkpoint_every is not None and execution.steps % checkpoint_every == 0 and execution.steps < n_steps:
                    write()
        recorder.finish(execution)
    except (FmuCallError, SignalError, KeyboardInterrupt, ValueError, RuntimeError) as exc:
        recorder.close()
        metadata["wall_time_s"] = wall_before + wallclock.perf_counter() - t_wall
        metadata.update(_step_metadata(execution, controller, step_size))
        was_interrupted = isinstance(exc, KeyboardInterrupt) or "KeyboardInterrupt" in str(exc)
        raise CoSimulationError("interrupted" if was_interrupted else str(exc), recorder.result(metadata), exc) from exc
    finally:
        if previous_handler is not None:
            signal.signal(signal.SIGINT, previous_handler)
        if bar is not None:
            bar.close()
        execution.terminate()
    wall = wall_before + wallclock.perf_counter() - t_wall
    metadata.update(wall_time_s=wall, real_time_factor=(stop_time - start_time) / wall if wall > 0 else math.inf)
    metadata.update(_step_metadata(execution, controller, step_size))
    if checkpoint_every is not None:
        Path(checkpoint_path).unlink(missing_ok=True)  # the run is complete: nothing to resume
    return recorder.result(metadata)


def _step_metadata(execution: Execution, controller: StepController | None, step_size: float) -> dict:
    if controller is not None:
        return {**controller.stats.as_metadata(), "rejection": controller.reject}
    return {"steps": execution.steps, "rejected_steps": 0, "min_step_used": step_size if execution.steps else None,
            "max_step_used": step_size if execution.steps else None}


def _next_multiple(origin: float, interval: float) -> Callable[[float], float]:
    """The next multiple of ``interval`` after ``origin`` past a time (checkpoint times, as breakpoints)."""
    return lambda t: origin + (math.floor((t - origin) / interval + 1e-9) + 1) * interval


def _checkpoint_steps(interval: float | None, path: str | Path | None, step_size: float, output_path: str | Path | None) -> int | None:
    """Steps between two checkpoints (None: no checkpoints); ValueError naming the bad argument."""
    if interval is None:
        return None
    every = int(round(interval / step_size)) if math.isfinite(interval) else 0
    if every < 1 or abs(every * step_size - interval) > 1e-9 * max(1.0, interval):
        raise ValueError(f"checkpoint_interval ({interval!r}) must be a positive multiple of step_size ({step_size})")
    if path is None:
        raise ValueError("checkpoint_interval needs a checkpoint_path to write to")
    if output_path is not None and Path(output_path).suffix != ".csv":
        raise ValueError(f"checkpoint_interval: {Path(output_path).name}: a run with checkpoints writes its results as .csv "
                         "(a parquet file is unreadable until it is closed)")
    return every


def _check_resumable(checkpoint: dict, settings: dict, fmus: dict) -> None:
    """The checkpoint was taken of this run: the same settings and the same FMUs (by content)."""
    for key, value in settings.items():
        if checkpoint["settings"].get(key) != value:
            raise CheckpointError(f"the checkpoint was taken with {key} = {checkpoint['settings'].get(key)!r}, this run has {value!r}")
    for name, fmu in fmus.items():
        taken = checkpoint["fmus"].get(name)
        if taken is None:
            raise CheckpointError(f"the checkpoint holds no unit {name!r}")
        if taken["sha256"] != fmu["sha256"]:
            raise CheckpointError(f"{name}: {fmu['path']} is not the FMU the checkpoint was taken with (its content changed)")


def _check_disk(path: Path, rows: int, columns: int, keep: bool = False) -> None:
    per_value = BYTES_PER_PARQUET_VALUE if path.suffix == ".parquet" else BYTES_PER_CSV_VALUE
    expected = rows * columns * per_value
    free = shutil.disk_usage(path.parent).free
    if expected > free:
        if not keep:
            path.unlink(missing_ok=True)
        raise RunawayError(f"{rows:.3g} rows of {columns} columns need about {expected / 2**30:.3g} GiB in {path.name}, "
                           f"the disk has {free / 2**30:.3g} GiB free")


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
