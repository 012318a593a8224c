"""The generic co-simulation engine: it knows FMI and graphs, nothing of the systems it runs.

A :class:`System` of units and connections is bound to its FMUs (every
problem reported before anything runs), compiled by a coupling algorithm
(Gauss-Seidel in the order of the declared dependencies, or Jacobi) with a
predictor per connection, and driven by an :class:`Execution`
(``initialize``, ``step``, ``step_until``, values, state, ``terminate``)
with observers and manipulators around it. :func:`simulate` is the plain
loop from start to stop.
"""

from .execution import Checkpoint, Execution, ExecutionState
from .manipulators import InputOverride, ParameterEvent, ParameterEvents
from .observers import CsvRecorder, Progress, Recorder, SignalError, SignalGuard, replay
from .results import RunResult
from .run import CoSimulationError, RunawayError, simulate
from .stepping import AdaptiveSteps, StepController
from .system import Bound, ConfigurationError, Connection, Signal, System, Unit

__all__ = [
    "AdaptiveSteps", "Bound", "Checkpoint", "ConfigurationError", "Connection", "CoSimulationError", "CsvRecorder", "Execution",
    "ExecutionState", "InputOverride",
    "ParameterEvent", "ParameterEvents", "Progress", "Recorder", "RunResult", "RunawayError", "Signal", "SignalError", "SignalGuard",
    "StepController", "System", "Unit", "replay", "simulate",
]
