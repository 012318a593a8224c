"""One wheel-suspension unit: quarter-car suspension, wheel spin and soil (model §3), in one import.

The physics lives along its seams: :mod:`.types` (parameters, state, inputs,
outputs and their defaults), :mod:`.forces` (suspension, contact, traction,
resistances, the outputs and rates of a state), :mod:`.sensitivity` (the
forces' law over a step) and :mod:`.integration` (one communication step);
the soil models in :mod:`.soil`, :mod:`.transient` and :mod:`.wong_reece`.
:mod:`.fmu` is the thin FMI adapter over them. Standard library only.
"""

from __future__ import annotations

from .forces import (  # noqa: F401
    TABLE_LOAD_RANGE,
    StaticPoint,
    assembled_outputs,
    derivative,
    gross_and_derivative,
    net_wheel_forces,
    outputs,
    static_operating_point,
    suspension_force,
    suspension_travel,
    to_body_frame,
    to_wheel_frame,
    wheel_contact,
    wheel_load,
    wong_reece_table,
)
from .integration import (  # noqa: F401
    RAMP_SPEEDS,
    StepResult,
    advance,
    hub_acceleration,
    hub_velocity_path,
)
from .sensitivity import (  # noqa: F401
    SENSITIVITY_NAMES,
    HubSensitivity,
    hub_sensitivity,
    outputs_and_sensitivity,
)
from .types import (  # noqa: F401
    ELEMENT_OUTPUTS,
    FORCE_INPUTS,
    INPUT_NAMES,
    OUTPUT_NAMES,
    SLIP_SINKAGES,
    SOIL_MODELS,
    WheelInputs,
    WheelOutputs,
    WheelState,
    WheelUnitParams,
    has_suspension_elements,
    initial_state,
    linearised_soil_stiffness,
    normal_gravity,
    state_size,
    suspension_damping,
    wheel_unit_defaults,
)

__all__ = [
    "ELEMENT_OUTPUTS",
    "FORCE_INPUTS",
    "HubSensitivity",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "RAMP_SPEEDS",
    "SENSITIVITY_NAMES",
    "SLIP_SINKAGES",
    "SOIL_MODELS",
    "StaticPoint",
    "StepResult",
    "TABLE_LOAD_RANGE",
    "WheelInputs",
    "WheelOutputs",
    "WheelState",
    "WheelUnitParams",
    "advance",
    "assembled_outputs",
    "derivative",
    "gross_and_derivative",
    "hub_acceleration",
    "hub_sensitivity",
    "has_suspension_elements",
    "hub_velocity_path",
    "initial_state",
    "linearised_soil_stiffness",
    "net_wheel_forces",
    "normal_gravity",
    "outputs",
    "outputs_and_sensitivity",
    "state_size",
    "static_operating_point",
    "suspension_damping",
    "suspension_force",
    "suspension_travel",
    "to_body_frame",
    "to_wheel_frame",
    "wheel_contact",
    "wheel_load",
    "wheel_unit_defaults",
    "wong_reece_table",
]
