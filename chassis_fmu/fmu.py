"""FMI 2.0 co-simulation adapter of the chassis (pythonfmu).

Ports for up to :data:`MAX_WHEELS` wheels; the parameter ``n_wheels`` says how
many are in use (the others' inputs are ignored and their outputs are 0). The
hub states depend on the chassis state alone, so a master can read them before
it has the wheel forces of the same instant.
"""

from __future__ import annotations

from dataclasses import fields, replace
from typing import Any

from fmu_common.slave import Port, PortSlave
from pythonfmu import DefaultExperiment

from .dynamics import ChassisParams, ChassisState, accelerations, advance, chassis_defaults, hub_kinematics, sideslip, wheel_loads, wheel_positions

MAX_WHEELS = 12

_DEFAULTS = chassis_defaults(6)

_HUB_OUTPUTS = {
    "hub_z": ("m", "height, from static equilibrium, up positive"),
    "hub_vz": ("m/s", "vertical velocity"),
    "hub_vx": ("m/s", "longitudinal velocity, body frame"),
    "hub_vy": ("m/s", "lateral velocity, body frame"),
}
_FORCE_INPUTS = {
    "Fx": ("N", "longitudinal force on the chassis, body frame"),
    "Fy": ("N", "lateral force on the chassis, body frame"),
    "Fz": ("N", "suspension force on the chassis, up positive"),
}
_STATE_OUTPUTS = {
    "X": ("m", "CoG position along the inertial X axis"),
    "Y": ("m", "CoG position along the inertial Y axis"),
    "yaw": ("rad", "Yaw angle psi, counter-clockwise positive"),
    "yaw_rate": ("rad/s", "Yaw rate r"),
    "vx": ("m/s", "Longitudinal velocity, body frame"),
    "vy": ("m/s", "Lateral velocity, body frame"),
    "z": ("m", "Heave from static equilibrium, up positive"),
    "vz": ("m/s", "Heave velocity"),
    "pitch": ("rad", "Pitch angle theta, nose down positive"),
    "pitch_rate": ("rad/s", "Pitch rate"),
    "roll": ("rad", "Roll angle phi, left side up positive"),
    "roll_rate": ("rad/s", "Roll rate"),
}
_PARAMETERS = {
    "sprung_mass": ("kg", "Sprung mass m_s"),
    "unsprung_mass": ("kg", "Unsprung mass per wheel m_u (planar mass m_s + N m_u)"),
    "I_xx": ("kg.m2", "Roll inertia of the sprung mass"),
    "I_yy": ("kg.m2", "Pitch inertia of the sprung mass"),
    "I_zz": ("kg.m2", "Yaw inertia"),
    "x_front": ("m", "CoG to front axle"),
    "x_rear": ("m", "CoG to rear axle"),
    "half_track_left": ("m", "CoG to the left wheels"),
    "half_track_right": ("m", "CoG to the right wheels"),
    "roll_arm": ("m", "CoG height above the roll axis h_R"),
    "pitch_arm": ("m", "CoG height above the pitch axis h_P"),
    "gravity": ("m/s2", "Gravitational acceleration"),
}
_INITIAL_STATE = ("X", "Y", "yaw", "yaw_rate", "vx", "vy")

_FORCE_NAMES = tuple(f"wheel{i}.{f}" for i in range(1, MAX_WHEELS + 1) for f in _FORCE_INPUTS)
_PLANAR_FORCES = tuple(name for name in _FORCE_NAMES if not name.endswith(".Fz"))

PORTS: list[Port] = [
    *(
        Port(f"wheel{i}.{f}", "input", unit, f"Wheel {i} {desc}", 0.0)
        for i in range(1, MAX_WHEELS + 1)
        for f, (unit, desc) in _FORCE_INPUTS.items()
    ),
    *(
        Port(f"wheel{i}.{h}", "output", unit, f"Wheel {i} hub {desc}")
        for i in range(1, MAX_WHEELS + 1)
        for h, (unit, desc) in _HUB_OUTPUTS.items()
    ),
    *(Port(name, "output", unit, desc) for name, (unit, desc) in _STATE_OUTPUTS.items()),
    Port("ax", "output", "m/s2", "Inertial longitudinal acceleration F_X/m (Eq. 2.33)", depends_on=_PLANAR_FORCES),
    Port("ay", "output", "m/s2", "Inertial lateral acceleration F_Y/m (Eq. 2.34)", depends_on=_PLANAR_FORCES),
    Port("sideslip", "output", "rad", "Body sideslip angle atan2(vy, vx)"),
    Port("n_wheels", "parameter", "1", f"Number of wheels in use (even, 4..{MAX_WHEELS})", 6, variability="fixed", type="Integer"),
    *(Port(name, "parameter", unit, desc, float(getattr(_DEFAULTS, name))) for name, (unit, desc) in _PARAMETERS.items()),
    *(
        Port(f"{name}0", "parameter", _STATE_OUTPUTS[name][0], f"Initial value of {name}", 0.0, variability="fixed")
        for name in _INITIAL_STATE
    ),
]

assert set(_PARAMETERS) | {"n_wheels"} == {f.name for f in fields(ChassisParams)}
assert _INITIAL_STATE == ChassisState._fields[:6]


class Chassis(PortSlave):
    """Chassis of the lunar rover: planar motion, heave, pitch and roll under the wheel forces."""

    description = f"Rigid chassis of a lunar rover with up to {MAX_WHEELS} wheels: planar motion, heave, pitch, roll (SPEC §4)"
    author = "rover-cosim"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=0.005)
    ports = PORTS

    def __init__(self, **kwargs: Any) -> None:
        self._values: dict[str, float] = {p.name: p.start for p in PORTS if p.causality == "parameter"}
        self._forces = [0.0] * (3 * MAX_WHEELS)
        self._params: ChassisParams | None = None
        self._positions: list[tuple[float, float]] = []
        self._state: ChassisState | None = None
        self._hubs: list[tuple[float, ...]] | None = None
        super().__init__(**kwargs)

    def getter(self, port: Port):
        name = port.name
        if port.causality == "input":
            index = _FORCE_NAMES.index(name)
            return lambda: self._forces[index]
        if port.causality == "parameter":
            return lambda: self._values[name]
        if name.startswith("wheel"):
            wheel, hub = name.split(".")
            index = int(wheel[5:]) - 1
            component = tuple(_HUB_OUTPUTS).index(hub)
            return lambda: self._hub(index)[component]
        if name in ("ax", "ay"):
            axis = ("ax", "ay").index(name)
            return lambda: accelerations(self.params, self._loads())[axis]
        if name == "sideslip":
            return lambda: sideslip(self._current_state())
        field_index = ChassisState._fields.index(name)
        return lambda: self._current_state()[field_index]

    def setter(self, port: Port):
        name = port.name
        if port.causality == "input":
            index = _FORCE_NAMES.index(name)

            def set_force(value: float) -> None:
                self._forces[index] = value

            return set_force
        if port.causality == "parameter":

            def set_parameter(value: float) -> None:
                self._values[name] = value
                self._params = None
                self._hubs = None

            return set_parameter
        return None

    @property
    def params(self) -> ChassisParams:
        if self._params is None:
            values = {name: self._values[name] for name in _PARAMETERS}
            self._params = replace(_DEFAULTS, n_wheels=int(self._values["n_wheels"]), **values)
            self._positions = wheel_positions(self._params)
        return self._params

    def _current_state(self) -> ChassisState:
        if self._state is not None:
            return self._state
        return ChassisState(*(self._values[f"{name}0"] for name in _INITIAL_STATE))

    def _hub(self, index: int) -> tuple[float, ...]:
        if self._hubs is None:
            p = self.params
            x = self._current_state()
            self._hubs = [hub_kinematics(x, wx, wy) for wx, wy in self._positions]
            self._hubs += [(0.0, 0.0, 0.0, 0.0)] * (MAX_WHEELS - p.n_wheels)
        return self._hubs[index]

    def _loads(self):
        n = self.params.n_wheels
        f = self._forces
        return wheel_loads(self._positions, f[0: 3 * n: 3], f[1: 3 * n: 3], f[2: 3 * n: 3])

    def exit_initialization_mode(self) -> None:
        n = self._values["n_wheels"]
        if not (4 <= n <= MAX_WHEELS and n % 2 == 0):
            raise ValueError(f"n_wheels must be even and within 4..{MAX_WHEELS}, got {n}")
        self._state = self._current_state()
        self._hubs = None

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._state = advance(self.params, self._current_state(), self._loads(), step_size)
        self._hubs = None
        return True

    def internal_state(self) -> dict[str, Any]:
        return {"state": None if self._state is None else list(self._state), "forces": list(self._forces)}

    def restore_internal_state(self, values: dict[str, Any]) -> None:
        self._state = None if values["state"] is None else ChassisState(*values["state"])
        self._forces = list(values["forces"])
        self._hubs = None
