"""``simulate``: a whole run from start to stop on fixed steps, as a plain function.

It wraps an :class:`~.execution.Execution` with a recorder (in memory and/or
a streamed CSV), the signal guard and an optional progress bar; Ctrl-C stops
it between two steps. On any failure the instances are freed and
:class:`CoSimulationError` carries the results up to the last good step.
"""

from __future__ import annotations

import hashlib
import math
import signal
import threading
import time as wallclock
from collections.abc import Callable, Sequence
from pathlib import Path

from ..fmi import FmuCallError, FmuFile
from .execution import Execution, Manipulator
from .observers import Progress, Recorder, SignalError, SignalGuard
from .results import RunResult
from .system import System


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
    csv_path: str | Path | None = None,
    keep_in_memory: bool = True,
    progress: bool = False,
    on_step: Callable[[float], None] | None = None,
    files: dict[Path, FmuFile] | None = None,
) -> RunResult:
    """Co-simulate ``system`` from ``start_time`` to ``stop_time`` [s] on steps of ``step_size``.

    ``output_interval`` (a multiple of the step; default every step) sets how
    often the system's signals are recorded, ``record`` keeps those matching
    any of its patterns (``mass*.x``). With ``csv_path`` the rows are
    written as the run goes; with ``keep_in_memory=False`` too they are only
    written there. ``on_step(t)`` is called after each step with the time
    reached (its exceptions stop the run like any failure). The result's metadata holds the FMUs (path and sha256),
    the step, the steps taken, the wall time and the real-time factor.
    """
    if not keep_in_memory and csv_path is None:
        raise ValueError("keep_in_memory=False needs a csv_path: the samples must go somewhere")
    n_steps, every = check_grid(start_time, stop_time, step_size, output_interval)
    execution = Execution(system, algorithm=algorithm, predictor=predictor, start_time=start_time, stop_time=stop_time,
                          manipulators=manipulators, files=files)
    metadata: dict = {
        "coupling": algorithm, "predictor": predictor, "step_size": step_size, "stop_time": stop_time, "start_time": start_time,
        "fmus": {u.name: {"path": str(u.fmu.path), "sha256": _sha256(u.fmu.path)} for u in execution.bound.units},
    }
    recorder = Recorder(execution.signal_names, interval=every * step_size, start_time=start_time, csv_path=csv_path,
                        keep_in_memory=keep_in_memory, select=record)
    bar = Progress(n_steps) if progress else None
    # Ctrl-C sets a flag checked between steps: raised asynchronously, the
    # KeyboardInterrupt could land inside a Python unit's code, where
    # pythonfmu turns it into a fatal error of that unit.
    interrupted: list[bool] = []
    previous_handler = None
    if threading.current_thread() is threading.main_thread():
        previous_handler = signal.signal(signal.SIGINT, lambda *_: interrupted.append(True))
    t_wall = wallclock.perf_counter()
    execution.observers = [SignalGuard(execution), recorder, *([bar] if bar else [])]
    try:
        execution.initialize()
        for _ in range(n_steps):
            if interrupted:
                raise KeyboardInterrupt
            execution.step(step_size)
            if on_step is not None:
                on_step(execution.time)
        recorder.finish(execution)
    except (FmuCallError, SignalError, KeyboardInterrupt, ValueError, RuntimeError) as exc:
        recorder.close()
        metadata["wall_time_s"] = wallclock.perf_counter() - t_wall
        metadata["steps"] = execution.steps
        was_interrupted = isinstance(exc, KeyboardInterrupt) or "KeyboardInterrupt" in str(exc)
        raise CoSimulationError("interrupted" if was_interrupted else str(exc), recorder.result(metadata), exc) from exc
    finally:
        if previous_handler is not None:
            signal.signal(signal.SIGINT, previous_handler)
        if bar is not None:
            bar.close()
        execution.terminate()
    wall = wallclock.perf_counter() - t_wall
    metadata.update(wall_time_s=wall, steps=n_steps, real_time_factor=(stop_time - start_time) / wall if wall > 0 else math.inf)
    return recorder.result(metadata)


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
