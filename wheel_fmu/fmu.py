"""FMI 2.0 co-simulation adapter of the wheel-suspension unit (pythonfmu).

A thin layer over :mod:`wheel_fmu.unit`: parameters and inputs in, the unit's
implicit step in ``do_step``, outputs computed from the state and the inputs
set last (the forces have direct feedthrough from the hub velocity, the
suspension force from the hub position).

The hub velocity ramps over each step through the value set for it, with the
slope of the values set for this step and the one before
(:func:`~wheel_fmu.unit.hub_acceleration`; docs/engine.md has the errors with
and without).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from fmu_common.ports import Port
from fmu_common.slave import PortSlave

from .ports import PORTS, ground_soil, params_from_values
from .unit import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    WheelInputs,
    WheelState,
    WheelUnitParams,
    advance,
    hub_acceleration,
    initial_state,
    normal_gravity,
    outputs,
    suspension_damping,
)

_GROUND_GRAVITY = INPUT_NAMES.index("ground_gravity")
_DAMPING = INPUT_NAMES.index("damping")
_HUB_VX = INPUT_NAMES.index("hub_vx")
_HUB_VY = INPUT_NAMES.index("hub_vy")


class WheelSuspension(PortSlave):
    """Wheel-suspension unit of the lunar rover: quarter-car suspension, wheel spin, Bekker-Wong soil."""

    description = "Wheel-suspension unit of a lunar rover: 2-DOF quarter car, wheel spin, Bekker/Janosi-Hanamoto soil (SPEC §3)"
    ports = PORTS
    vector_outputs = OUTPUT_NAMES

    def __init__(self, **kwargs: Any) -> None:
        self._values = {p.name: p.start for p in PORTS if p.causality != "output"}
        self._inputs = [self._values[name] for name in INPUT_NAMES]
        self._inputs[_GROUND_GRAVITY] = None  # level ground until a master sets it
        self._inputs[_DAMPING] = None  # the parameter c_s until a controller sets it
        self._params: WheelUnitParams | None = None
        self._state: WheelState | None = None  # None until initialization ends
        self._substep = 0.0
        self._patch = None  # the contact at the end of the last step, a cache
        self._out = None
        self._history = None  # ((hub_vx, hub_vy) held over the step before [m/s], its length [s])
        super().__init__(**kwargs)

    def getter(self, port: Port):
        if port.causality == "output":
            index = OUTPUT_NAMES.index(port.name)
            return lambda: self._outputs()[index]
        name = port.name
        if name == "ground_gravity":
            return lambda: normal_gravity(self.params, WheelInputs(*self._inputs))
        if name == "damping":
            return lambda: suspension_damping(self.params, WheelInputs(*self._inputs))
        return lambda: self._values[name]

    def setter(self, port: Port):
        name = port.name
        if name.startswith("ground."):

            def set_ground(value: float) -> None:
                if self._values[name] != value:
                    self._values[name] = value
                    if self._values["soil_from_ground"]:  # another soil under the wheel: another contact
                        self._params = None
                        self._patch = None
                self._out = None

            return set_ground
        if port.causality == "input":
            index = INPUT_NAMES.index(name)

            def set_input(value: float) -> None:
                self._values[name] = value
                self._inputs[index] = value
                self._out = None

            return set_input
        if port.causality == "parameter":

            def set_parameter(value: float) -> None:
                self._values[name] = value
                self._params = None
                self._patch = None
                self._out = None

            return set_parameter
        return None

    @property
    def params(self) -> WheelUnitParams:
        if self._params is None:
            params = params_from_values(self._values)
            if self._values["soil_from_ground"]:
                params = replace(params, soil=ground_soil(self._values))
            self._params = params
        return self._params

    def _current_state(self) -> WheelState:
        return self._state if self._state is not None else initial_state(self.params, self._values["omega0"])

    def output_values(self):
        return self._outputs()

    def _outputs(self):
        if self._out is None:
            self._out = outputs(self.params, self._current_state(), WheelInputs(*self._inputs), self._patch)
        return self._out

    def initialized(self) -> None:
        self._state = initial_state(self.params, self._values["omega0"])
        self._out = None

    def step(self, current_time: float, step_size: float) -> bool:
        inputs = WheelInputs(*self._inputs)
        held = (inputs.hub_vx, inputs.hub_vy)
        acceleration = hub_acceleration(self.params, held, self._history, step_size)
        self._state, self._substep, self._patch = advance(
            self.params, self._current_state(), inputs, step_size, self._substep, self._patch, acceleration
        )
        self._history = (held, step_size)
        # the outputs after the step are those at its end, where the ramp has taken the hub velocity
        self._inputs[_HUB_VX] = held[0] + 0.5 * step_size * acceleration[0]
        self._inputs[_HUB_VY] = held[1] + 0.5 * step_size * acceleration[1]
        self._out = None
        return True

    def internal_state(self) -> dict[str, Any]:
        return {"state": None if self._state is None else list(self._state), "substep": self._substep,
                "history": self._history, "inputs": list(self._inputs)}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._state = None if values["state"] is None else WheelState(*values["state"])
        self._substep = values["substep"]
        self._history = None if values["history"] is None else (tuple(values["history"][0]), values["history"][1])
        self._inputs = list(values["inputs"])
        self._patch = None
        self._out = None
