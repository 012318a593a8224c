"""``run_cosimulation``: the rover of a :class:`~.spec.SystemSpec` under its driver inputs, through the engine."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from ..cosim import CoSimulationError, ParameterEvents, RunResult, simulate
from ..cosim.run import MAX_STEPS
from ..cosim.stepping import AdaptiveSteps
from .inputs import DriveInputs
from .spec import SystemSpec
from .topology import ParameterChange, rover_system

# The settings of adaptive steps when a scenario asks for them (step_control = "adaptive"), chosen
# from the accuracy-cost table (docs/step_size_table.md): every thesis maneuver (N = 6, 8) within
# 0.1 % of range of the monolithic reference. max_step stays below the ~66 ms where the coupled
# vertical motion of chassis and wheels turns unstable.
STEP_CONTROL = AdaptiveSteps(tolerance=0.01, min_step=1e-4, max_step=0.05)

COUPLINGS = ("gauss-seidel", "jacobi")
EXTRAPOLATIONS = ("hold", "linear")


def run_cosimulation(
    system: SystemSpec,
    inputs: DriveInputs,
    *,
    stop_time: float,
    step_size: float = 0.005,
    start_time: float = 0.0,
    output_interval: float | None = None,
    coupling: str = "gauss-seidel",
    extrapolation: str = "linear",
    events: Sequence[ParameterChange] = (),
    record: Sequence[str] | None = None,
    output_path: str | Path | None = None,
    progress: bool = False,
    on_step: Callable[[float], None] | None = None,
    keep_in_memory: bool = True,
    consumers: Sequence = (),
    max_steps: int | None = MAX_STEPS,
    check_disk: bool = True,
    checkpoint_interval: float | None = None,
    checkpoint_path: str | Path | None = None,
    checkpoint_data: object = None,
    resume: dict | None = None,
    step_control: AdaptiveSteps | None = None,
) -> RunResult:
    """Co-simulate the rover ``system`` under ``inputs`` from ``start_time`` to ``stop_time`` [s].

    The chassis, the wheel units and the driver unit (which plays ``inputs``)
    are connected by :mod:`.topology`; ``coupling`` is the engine's
    algorithm, ``extrapolation`` its predictor policy. ``output_interval``,
    ``record``, ``output_path``, ``keep_in_memory``, ``consumers``, ``max_steps``, ``check_disk``,
    ``step_control`` (error-controlled steps; ``step_size`` is then the first step) and the checkpoint
    arguments are as for :func:`orchestrator.cosim.simulate`. On a failure the units are freed and
    :class:`~orchestrator.cosim.CoSimulationError` carries the results up to
    the last good step.
    """
    if extrapolation not in EXTRAPOLATIONS:
        raise ValueError(f"extrapolation must be one of {', '.join(EXTRAPOLATIONS)}, got {extrapolation!r}")
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling must be one of {', '.join(COUPLINGS)}, got {coupling!r}")
    rover = rover_system(system, inputs)
    try:
        manipulators = [ParameterEvents(rover.parameter_events(events))] if events else []
        try:
            result = simulate(
                rover.system, stop_time=stop_time, step_size=step_size, start_time=start_time, output_interval=output_interval,
                algorithm=coupling, predictor=extrapolation, manipulators=manipulators, record=record, output_path=output_path,
                keep_in_memory=keep_in_memory, consumers=consumers, progress=progress, on_step=on_step, files=rover.files,
                max_steps=max_steps, check_disk=check_disk, checkpoint_interval=checkpoint_interval,
                checkpoint_path=checkpoint_path, checkpoint_data=checkpoint_data, resume=resume, step_control=step_control,
            )
        except CoSimulationError as exc:
            exc.result.metadata["skipped_parameters"] = rover.skipped_parameters
            raise
    finally:
        rover.close()
    result.metadata["skipped_parameters"] = rover.skipped_parameters
    return result
