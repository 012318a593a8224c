"""FMI 2.0 co-simulation adapter of the wheel-suspension unit (pythonfmu).

A thin layer over :mod:`wheel_fmu.unit`: parameters and inputs in, the unit's
implicit step in ``do_step``, outputs computed from the state and the inputs
set last (the forces have direct feedthrough from the hub velocity, the
suspension force from the hub position).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from fmu_common.slave import Port, PortSlave
from pythonfmu import DefaultExperiment

from .soil import Soil
from .unit import INPUT_NAMES, OUTPUT_NAMES, WheelInputs, WheelState, WheelUnitParams, advance, outputs, wheel_unit_defaults

_DEFAULTS = wheel_unit_defaults(6)

_FORCE_DEPS = ("hub_vx", "hub_vy", "steer", "terrain_z")
_SLIP_DEPS = ("hub_vx", "hub_vy", "steer")
_LOAD_DEPS = ("terrain_z",)

_INPUTS = [
    Port("hub_z", "input", "m", "Hub height in the body frame, from static equilibrium, up positive", 0.0),
    Port("hub_vz", "input", "m/s", "Hub vertical velocity, up positive", 0.0),
    Port("hub_vx", "input", "m/s", "Hub longitudinal velocity in the body frame", 0.0),
    Port("hub_vy", "input", "m/s", "Hub lateral velocity in the body frame, left positive", 0.0),
    Port("steer", "input", "rad", "Steering angle, positive to the left", 0.0),
    Port("torque", "input", "N.m", "Driving torque on the wheel", 0.0),
    Port("terrain_z", "input", "m", "Terrain height under the wheel, from the static contact", 0.0),
]

_OUTPUTS = [
    Port("Fx", "output", "N", "Longitudinal force on the chassis, body frame", depends_on=_FORCE_DEPS),
    Port("Fy", "output", "N", "Lateral force on the chassis, body frame, left positive", depends_on=_FORCE_DEPS),
    Port("Fz", "output", "N", "Total suspension force on the chassis, up positive", depends_on=("hub_z", "hub_vz")),
    Port("wheel_load", "output", "N", "Vertical wheel load W on the soil (Eq. 2.43)", depends_on=_LOAD_DEPS),
    Port("sinkage", "output", "m", "Static sinkage z (Eq. 3.2)", depends_on=_LOAD_DEPS),
    Port("slip", "output", "1", "Longitudinal slip ratio s (Eq. 3.6)", depends_on=_SLIP_DEPS),
    Port("slip_angle", "output", "rad", "Slip angle alpha in the wheel frame (Eq. 2.29)", depends_on=_SLIP_DEPS),
    Port("omega", "output", "rad/s", "Wheel spin rate"),
    Port("traction", "output", "N", "Gross traction H (Eq. 3.22)", depends_on=_FORCE_DEPS),
    Port("Fx_gross", "output", "N", "Longitudinal gross traction, wheel frame (Eq. 3.23)", depends_on=_FORCE_DEPS),
    Port("Fy_gross", "output", "N", "Lateral gross traction, wheel frame (Eq. 3.23)", depends_on=_FORCE_DEPS),
    Port("Fx_wheel", "output", "N", "Net longitudinal force, wheel frame (Eq. 3.25)", depends_on=_FORCE_DEPS),
    Port("Fy_wheel", "output", "N", "Net lateral force, wheel frame (Eq. 3.25)", depends_on=_FORCE_DEPS),
    Port("Rc", "output", "N", "Compaction resistance (Eq. 3.14)", depends_on=_LOAD_DEPS),
    Port("Rb", "output", "N", "Bulldozing resistance (Eq. 3.17)", depends_on=_LOAD_DEPS),
    Port("drawbar_pull", "output", "N", "Drawbar pull H - Rc - Rb (Eq. 3.21)", depends_on=_FORCE_DEPS),
    Port("z_unsprung", "output", "m", "Unsprung mass height from static equilibrium"),
    Port("contact_length", "output", "m", "Contact length l = r theta_f (Eq. 3.3)", depends_on=_LOAD_DEPS),
]

_UNIT_PARAMETERS = {
    "unsprung_mass": ("kg", "Unsprung mass m_u"),
    "wheel_radius": ("m", "Wheel radius r"),
    "wheel_width": ("m", "Wheel width b"),
    "spin_inertia": ("kg.m2", "Wheel spin inertia J_w"),
    "suspension_stiffness": ("N/m", "Suspension stiffness k_s"),
    "suspension_damping": ("N.s/m", "Suspension damping c_s"),
    "radial_stiffness": ("N/m", "Wheel radial (soil contact) stiffness k_t"),
    "sprung_load": ("N", "Static sprung load on this wheel, m_s g / N"),
    "gravity": ("m/s2", "Gravitational acceleration"),
    "v_eps": ("m/s", "Regularising speed of the slip ratio, slip angle and resistance direction"),
    "max_substep": ("s", "Largest internal integration step; 0: no cap"),
    "spin_tolerance": ("1", "Relative local error allowed on the wheel spin per internal step"),
}
_SOIL_PARAMETERS = {
    "n": ("1", "Sinkage exponent n"),
    "k_c": ("N/m2", "Cohesive modulus k_c (unit N/m^(n+1); N/m2 for n = 1)"),
    "k_phi": ("N/m3", "Frictional modulus k_phi (unit N/m^(n+2); N/m3 for n = 1)"),
    "cohesion": ("Pa", "Soil cohesion c"),
    "friction_angle": ("rad", "Internal friction angle phi"),
    "unit_weight": ("N/m3", "Soil weight density gamma"),
    "shear_modulus": ("m", "Shear deformation modulus K"),
    "K_c": ("1", "Cohesive modulus of soil deformation K_c"),
    "K_gamma": ("1", "Density modulus of soil deformation K_gamma"),
}

_PARAMETERS = [
    *(Port(name, "parameter", unit, desc, float(getattr(_DEFAULTS, name))) for name, (unit, desc) in _UNIT_PARAMETERS.items()),
    *(Port(f"soil.{name}", "parameter", unit, desc, float(getattr(_DEFAULTS.soil, name))) for name, (unit, desc) in _SOIL_PARAMETERS.items()),
    Port("omega0", "parameter", "rad/s", "Initial wheel spin rate", 0.0),
]

PORTS: list[Port] = [*_INPUTS, *_OUTPUTS, *_PARAMETERS]

assert tuple(p.name for p in _INPUTS) == INPUT_NAMES and tuple(p.name for p in _OUTPUTS) == OUTPUT_NAMES
assert set(_UNIT_PARAMETERS) == {f.name for f in fields(WheelUnitParams)} - {"soil"}
assert set(_SOIL_PARAMETERS) == {f.name for f in fields(Soil)}


def params_from_values(values: dict[str, float]) -> WheelUnitParams:
    soil = Soil(**{name: values[f"soil.{name}"] for name in _SOIL_PARAMETERS})
    return WheelUnitParams(soil=soil, **{name: values[name] for name in _UNIT_PARAMETERS})


class WheelSuspension(PortSlave):
    """Wheel-suspension unit of the lunar rover: quarter-car suspension, wheel spin, Bekker-Wong soil."""

    description = "Wheel-suspension unit of a lunar rover: 2-DOF quarter car, wheel spin, Bekker/Janosi-Hanamoto soil (SPEC §3)"
    author = "rover-cosim"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=0.005)
    ports = PORTS

    def __init__(self, **kwargs: Any) -> None:
        self._values = {p.name: p.start for p in PORTS if p.causality != "output"}
        self._inputs = [self._values[name] for name in INPUT_NAMES]
        self._params: WheelUnitParams | None = None
        self._state: WheelState | None = None  # None until initialization ends
        self._substep = 0.0
        self._out = None
        super().__init__(**kwargs)

    def getter(self, port: Port):
        if port.causality == "output":
            index = OUTPUT_NAMES.index(port.name)
            return lambda: self._outputs()[index]
        name = port.name
        return lambda: self._values[name]

    def setter(self, port: Port):
        name = port.name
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
                self._out = None

            return set_parameter
        return None

    @property
    def params(self) -> WheelUnitParams:
        if self._params is None:
            self._params = params_from_values(self._values)
        return self._params

    def _current_state(self) -> WheelState:
        return self._state if self._state is not None else WheelState(0.0, 0.0, self._values["omega0"])

    def _outputs(self):
        if self._out is None:
            self._out = outputs(self.params, self._current_state(), WheelInputs(*self._inputs))
        return self._out

    def exit_initialization_mode(self) -> None:
        self._state = WheelState(0.0, 0.0, self._values["omega0"])
        self._out = None

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._state, self._substep = advance(self.params, self._current_state(), WheelInputs(*self._inputs), step_size, self._substep)
        self._out = None
        return True

    def internal_state(self) -> dict[str, Any]:
        return {"state": None if self._state is None else list(self._state), "substep": self._substep}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._state = None if values["state"] is None else WheelState(*values["state"])
        self._substep = values["substep"]
        self._out = None
