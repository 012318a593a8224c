"""``run_cosimulation``: the rover of a :class:`~.spec.SystemSpec` under its driver inputs, through the engine."""

from __future__ import annotations

from collections.abc import Sequence

from ..cosim import CoSimulationError, ParameterEvents, RunResult, RunSettings, simulate
from ..cosim.stepping import AdaptiveSteps
from .inputs import DriveInputs
from .spec import SystemSpec
from .topology import ParameterChange, rover_system

# The settings of adaptive steps when a scenario asks for them (step_control = "adaptive"), chosen
# from the accuracy-cost tables (docs/step_size_table.md, docs/coupling.md): the tolerance is the
# loosest that keeps the thesis maneuvers (N = 6, 8) and the grades within 0.5 % of range of the
# monolithic reference on the wheel loads, pitch and roll too (0.01 left them at 1-1.5 % on the wheel
# loads after each switch). max_step stays below the ~66 ms where the coupled vertical motion of
# chassis and wheels turns unstable.
STEP_CONTROL = AdaptiveSteps(tolerance=0.002, min_step=1e-4, max_step=0.05)
STEP_SIZE = 0.005  # [s] the communication step (the first one with adaptive steps) unless a run says otherwise

COUPLINGS = ("gauss-seidel", "jacobi")
EXTRAPOLATIONS = ("hold", "linear")


def run_cosimulation(system: SystemSpec, inputs: DriveInputs, settings: RunSettings | None = None, *,
                     events: Sequence[ParameterChange] = (), **options) -> RunResult:
    """Co-simulate the rover ``system`` under ``inputs``, with ``settings`` (or their fields as keywords,
    which override them; :class:`~orchestrator.cosim.RunSettings`, with ``step_size`` 5 ms unless given).

    The chassis, the wheel units and the driver unit (which plays ``inputs``) are connected by
    :mod:`.topology`; ``events`` change the units' parameters during the run. On a failure the units
    are freed and :class:`~orchestrator.cosim.CoSimulationError` carries the results up to the last good step.
    """
    if settings is None:
        settings = RunSettings(**{"step_size": STEP_SIZE, **options})
    elif options:
        settings = settings.replace(**options)
    rover = rover_system(system, inputs)
    try:
        manipulators = [ParameterEvents(rover.parameter_events(events))] if events else []
        try:
            result = simulate(rover.system, settings, manipulators=manipulators, files=rover.files)
        except CoSimulationError as exc:
            exc.result.metadata["skipped_parameters"] = rover.skipped_parameters
            raise
    finally:
        rover.close()
    result.metadata["skipped_parameters"] = rover.skipped_parameters
    return result
