"""FMI 2.0 co-simulation adapter of the wheel-suspension unit (pythonfmu).

A thin layer over :mod:`wheel_fmu.unit`: parameters and inputs in, the unit's
implicit step in ``do_step``, outputs computed from the state and the inputs
set last (the forces have direct feedthrough from the hub velocity, the
suspension force from the hub position).

The unit predicts its hub velocity over a step itself, from the values set at
this communication point and the one before (:func:`~wheel_fmu.unit.hub_velocity_path`:
linear, ramped; from the last value to the new one where the rover creeps),
so a master should hold it; with ``law_coupling = 0`` it takes the value set
as the master's mean over the step and ramps through it
(:func:`~wheel_fmu.unit.hub_acceleration`), and its law outputs are 0.
docs/engine.md has the errors with and without the ramp.

Besides the forces the unit offers their linear law in the hub velocity over
a step, F = F0 + D v_hub (``law.Fx0``, ``law.Fy0`` [N] and ``law.dFx_dvx`` ...
[N s/m], :func:`~wheel_fmu.unit.hub_sensitivity`): a chassis that applies it
within its step keeps the coupling stable where the slip is regularised
(docs/engine.md). The sensitivity is taken once per step, at its end, with
the hub velocity then, and kept until the next step: a hub velocity set
afterwards meets a spin that has not yet followed it, and the forces then
(``Fx``, ``Fy``) answer it with the fixed-spin gain, up to 30 times the law's
at rest, for the ~35 µs the spin takes to follow. The intercept follows the
other inputs (steering, terrain) as they are set.
"""

from __future__ import annotations

import operator
from dataclasses import replace
from typing import Any

from fmu_common.ports import Port
from fmu_common.slave import PortSlave

from .ports import LAW_NAMES, PORTS, ground_soil, params_from_values
from .unit import (
    FORCE_INPUTS,
    INPUT_NAMES,
    OUTPUT_NAMES,
    HubSensitivity,
    WheelInputs,
    WheelState,
    WheelUnitParams,
    advance,
    hub_acceleration,
    hub_velocity_path,
    initial_state,
    normal_gravity,
    outputs,
    outputs_and_sensitivity,
    suspension_damping,
    suspension_force,
)

_GROUND_GRAVITY = INPUT_NAMES.index("ground_gravity")
_DAMPING = INPUT_NAMES.index("damping")
_HUB_VX = INPUT_NAMES.index("hub_vx")
_HUB_VY = INPUT_NAMES.index("hub_vy")
_NO_LAW = (0.0,) * len(LAW_NAMES)
_HUB_VELOCITY = frozenset((_HUB_VX, _HUB_VY))
_force_others = operator.itemgetter(*(INPUT_NAMES.index(name) for name in FORCE_INPUTS if name not in ("hub_vx", "hub_vy")))
_N_OUTPUTS = len(OUTPUT_NAMES)
_FZ = OUTPUT_NAMES.index("Fz")
_FZ_AND_LAW = frozenset((_FZ, *range(_N_OUTPUTS, _N_OUTPUTS + len(LAW_NAMES))))


class WheelSuspension(PortSlave):
    """Wheel-suspension unit of the lunar rover: quarter-car suspension, wheel spin, Bekker-Wong soil."""

    description = "Wheel-suspension unit of a lunar rover: 2-DOF quarter car, wheel spin, Bekker/Janosi-Hanamoto soil (model §3)"
    ports = PORTS
    vector_outputs = (*OUTPUT_NAMES, *LAW_NAMES)
    vector_inputs = INPUT_NAMES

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
        self._history = None  # ((hub_vx, hub_vy) set at the start of the step before [m/s], its length [s])
        # the forces' law: the sensitivity and the hub velocity it was taken at, at the end of the last step
        # (None: at the inputs set last), and (F0_x, F0_y, *sensitivity) at the other inputs set since, a cache
        self._taken: tuple[HubSensitivity, tuple[float, float]] | None = None
        # (the inputs the forces depend on besides the hub velocity, parameters, outputs) where the law was taken, a cache
        self._taken_at = None
        self._law = None
        super().__init__(**kwargs)

    def getter(self, port: Port):
        if port.causality == "output":
            index = self.vector_outputs.index(port.name)
            return lambda: self.output_values((index,))[index]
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
                self._changed()

            return set_ground
        if port.causality == "input":
            return self.vector_input_setter(name)
        if port.causality == "parameter":

            def set_parameter(value: float) -> None:
                self._values[name] = value
                self._params = None
                self._patch = None
                self._changed()

            return set_parameter
        return None

    def set_inputs(self, places: list[int], values: list[float]) -> None:
        inputs, named = self._inputs, self._values
        for i, value in zip(places, values):
            inputs[i] = value
            named[INPUT_NAMES[i]] = value
        self._changed(_HUB_VELOCITY.issuperset(places))

    def _changed(self, velocity: bool = False) -> None:
        """An input or parameter was set: the outputs follow; so does the law, but for a hub
        velocity set after the first step (the law is the forces' answer to that over the step)."""
        self._out = None
        if self._history is None:
            self._taken = None
            self._taken_at = None
        if not velocity or self._history is None:
            self._law = None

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

    def output_values(self, places: tuple[int, ...] | list[int]) -> tuple[float, ...]:
        law = self._law_values() if max(places) >= _N_OUTPUTS else _NO_LAW
        if self._out is None and _FZ_AND_LAW.issuperset(places):
            # what a master reads every step: the suspension force and the law, no traction
            head = [0.0] * _N_OUTPUTS
            x = self._current_state()
            head[_FZ] = suspension_force(self.params, WheelInputs(*self._inputs), x.z_unsprung, x.vz_unsprung, x.actuator_force)
            return (*head, *law)
        return (*self._outputs(), *law)

    def _law_values(self) -> tuple[float, ...]:
        if self._law is None:
            self._law = self._law_now()
        return self._law

    def _take_law(self, h: float) -> None:
        """Take the sensitivity over a step ``h`` [s] at the current state and inputs."""
        out, d = outputs_and_sensitivity(self.params, self._current_state(), WheelInputs(*self._inputs), h, self._patch)
        self._out = out
        self._taken = (d, (self._inputs[_HUB_VX], self._inputs[_HUB_VY]))
        self._taken_at = (_force_others(self._inputs), self.params, out)
        self._law = None

    def _law_now(self) -> tuple[float, ...]:
        """(F0_x, F0_y, *sensitivity): F = F0 + D v_hub through the forces at the hub velocity the law was
        taken at and the other inputs as set now (0 when not coupled through the law)."""
        if not self._values["law_coupling"]:
            return _NO_LAW
        if self._taken is None:
            self._take_law(0.0)
        d, (vx, vy) = self._taken
        taken_at = self._taken_at
        if taken_at is not None and taken_at[0] == _force_others(self._inputs) and taken_at[1] is self.params:
            out = taken_at[2]  # nothing the forces depend on but the hub velocity was set since
        elif (vx, vy) == (self._inputs[_HUB_VX], self._inputs[_HUB_VY]):
            out = self._outputs()
        else:
            out = outputs(self.params, self._current_state(), WheelInputs(*self._inputs)._replace(hub_vx=vx, hub_vy=vy), self._patch)
        return (out.Fx - d.dFx_dvx * vx - d.dFx_dvy * vy, out.Fy - d.dFy_dvx * vx - d.dFy_dvy * vy, *d)

    def _outputs(self):
        if self._out is None:
            self._out = outputs(self.params, self._current_state(), WheelInputs(*self._inputs), self._patch)
        return self._out

    def initialized(self) -> None:
        self._state = initial_state(self.params, self._values["omega0"])
        self._out = None
        self._taken = None
        self._taken_at = None
        self._law = None

    def step(self, current_time: float, step_size: float) -> bool:
        if step_size <= 0.0:
            return True
        inputs = WheelInputs(*self._inputs)
        now = (inputs.hub_vx, inputs.hub_vy)
        if self._values["law_coupling"]:
            mean, acceleration = hub_velocity_path(self.params, now, self._history, step_size)
        else:
            mean, acceleration = now, hub_acceleration(self.params, now, self._history, step_size)
        self._state, self._substep, self._patch = advance(
            self.params, self._current_state(), inputs._replace(hub_vx=mean[0], hub_vy=mean[1]), step_size, self._substep,
            self._patch, acceleration
        )
        self._history = (now, step_size)
        # the outputs after the step are those at its end, where the ramp has taken the hub velocity
        self._inputs[_HUB_VX] = mean[0] + 0.5 * step_size * acceleration[0]
        self._inputs[_HUB_VY] = mean[1] + 0.5 * step_size * acceleration[1]
        self._out = None
        if self._values["law_coupling"]:
            self._take_law(step_size)
        return True

    def internal_state(self) -> dict[str, Any]:
        return {"state": None if self._state is None else list(self._state), "substep": self._substep,
                "history": self._history, "inputs": list(self._inputs),
                "taken": None if self._taken is None else (list(self._taken[0]), self._taken[1])}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._state = None if values["state"] is None else WheelState(*values["state"])
        self._substep = values["substep"]
        self._history = None if values["history"] is None else (tuple(values["history"][0]), values["history"][1])
        self._inputs = list(values["inputs"])
        taken = values["taken"]
        self._taken = None if taken is None else (HubSensitivity(*taken[0]), tuple(taken[1]))
        self._taken_at = None
        self._law = None
        self._patch = None
        self._out = None
