"""The motor's FMI 2.0 co-simulation adapter (pythonfmu): ``Motor.fmu`` (model §13)."""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

from fmu_common.ports import Port

from .adapter import AlgebraicUnit
from .motor import Motor as MotorParams
from .motor import demand
from .ports import MOTOR_ENERGIES, MOTOR_PARAMETERS, MOTOR_PORTS

PORTS = MOTOR_PORTS
_OUTPUTS = tuple(p.name for p in PORTS if p.causality == "output" and p.name not in MOTOR_ENERGIES)


class Motor(AlgebraicUnit):
    """One drive motor with its gear (model §13)."""

    description = "Drive motor with gear: torque-speed envelope, losses, regeneration (model §13)"
    ports = MOTOR_PORTS
    energies = tuple(MOTOR_ENERGIES)
    vector_outputs = tuple(p.name for p in PORTS if p.causality == "output")

    def __init__(self, **kwargs: Any) -> None:
        self._motor: MotorParams | None = None
        super().__init__(**kwargs)

    @property
    def motor(self) -> MotorParams:
        if self._motor is None:
            self._motor = MotorParams(**{n: float(self._values[n]) for n in MOTOR_PARAMETERS})
        return self._motor

    def changed(self, port: Port) -> None:
        if port.causality == "parameter":
            self._motor = None

    def outputs(self, asked: Collection[str] = ()) -> dict[str, float]:
        """Every output but the energies, at the inputs set (all are cheap: ``asked`` is not looked at)."""
        motor, v = self.motor, self._values
        omega = float(v["omega"])
        shaft_speed = motor.gear_ratio * omega
        if int(v["failed"]):
            values = dict.fromkeys(_OUTPUTS, 0.0)
            values["motor_speed"] = shaft_speed
            return values
        need = demand(motor, float(v["torque_command"]), omega)
        run = motor.operate(float(v["torque_command"]), omega, float(v["torque_scale"]))
        return {"torque": run.wheel_torque, "motor_speed": shaft_speed,
                "available_torque": motor.gear_ratio * motor.torque_limit(shaft_speed),
                "power": run.power, "loss_power": run.loss,
                "demand.mechanical": need.mechanical, "demand.copper": need.copper, "demand.idle": need.idle}

    def initialized(self) -> None:
        problems = self.motor.problems()
        if problems:
            raise ValueError("; ".join(problems))

    def step(self, current_time: float, step_size: float) -> bool:
        out = self.outputs()
        mechanical = out["torque"] * float(self._values["omega"])
        e = self._energy
        e["drive_energy"] += max(mechanical, 0.0) * step_size
        e["generated_energy"] += max(-mechanical, 0.0) * step_size
        e["loss_energy"] += out["loss_power"] * step_size
        if not int(self._values["failed"]):
            command = abs(float(self._values["torque_command"]))
            e["time_at_torque_limit"] += step_size if command > out["available_torque"] else 0.0
            e["time_above_base_speed"] += step_size if abs(out["motor_speed"]) > self.motor.base_speed else 0.0
        return True
