"""A drive motor and its gear (model §13): the torque–speed envelope, the electrical power and the losses.

SI throughout: torques in N m, speeds in rad/s, powers in W. The motor's shaft turns G times the
wheel: omega_m = G omega, and the wheel gets T = G tau_m. A command is a wheel torque; it is
clipped to the envelope at the motor's speed, then scaled by the battery's common factor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple


@dataclass(frozen=True)
class Motor:
    """One motor with its gear. Defaults: docs/drivetrain.md (sized so that the thesis' maneuvers stay inside)."""

    max_torque: float = 30.0  # tau_max at the shaft [N m]
    max_power: float = 5000.0  # P_max [W]
    max_speed: float = 320.0  # omega_max at the shaft [rad/s]
    gear_ratio: float = 20.0  # G, shaft turns per wheel turn [1]
    winding_resistance: float = 0.08  # R [Ohm]
    torque_constant: float = 0.5  # k_t [N m/A]
    friction_loss: float = 0.6  # c_f, friction and iron loss per shaft speed [W s/rad]
    rotor_inertia: float = 0.005  # J_m [kg m2]; the wheel's spin inertia grows by J_m G^2

    def problems(self) -> list[str]:
        """What is wrong with these values, one line per field (empty when they can run)."""
        out = [f"{f.name}: expected a finite number, got {getattr(self, f.name)!r}" for f in fields(self)
               if not math.isfinite(getattr(self, f.name))]
        if out:
            return out
        for name in ("max_torque", "max_power", "max_speed", "gear_ratio", "torque_constant"):
            if getattr(self, name) <= 0.0:
                out.append(f"{name}: expected a positive value, got {getattr(self, name)}")
        for name in ("winding_resistance", "friction_loss", "rotor_inertia"):
            if getattr(self, name) < 0.0:
                out.append(f"{name}: expected a value >= 0, got {getattr(self, name)}")
        if not out and self.base_speed > self.max_speed:
            out.append(f"max_power: P_max = {self.max_power} W exceeds tau_max omega_max = {self.max_torque * self.max_speed:.6g} W:"
                       " the envelope would have no constant-power range; lower max_power or raise max_torque or max_speed")
        return out

    @property
    def base_speed(self) -> float:
        """omega_b = P_max / tau_max [rad/s]: the shaft speed where the torque limit gives way to the power limit."""
        return self.max_power / self.max_torque

    def torque_limit(self, shaft_speed: float) -> float:
        """The largest |tau_m| [N m] at ``shaft_speed`` [rad/s]: tau_max to omega_b, P_max/|omega_m| to omega_max, 0 beyond."""
        speed = abs(shaft_speed)
        if speed <= self.base_speed:
            return self.max_torque
        if speed <= self.max_speed:
            return self.max_power / speed
        return 0.0

    def shaft_torque(self, wheel_torque: float, wheel_speed: float) -> float:
        """The shaft torque [N m] of a wheel-torque command at ``wheel_speed`` [rad/s], clipped to the envelope."""
        limit = self.torque_limit(self.gear_ratio * wheel_speed)
        return min(max(wheel_torque / self.gear_ratio, -limit), limit)

    def copper_loss(self, shaft_torque: float) -> float:
        """R (tau_m / k_t)^2 [W]."""
        return self.winding_resistance * (shaft_torque / self.torque_constant) ** 2

    def idle_loss(self, shaft_speed: float) -> float:
        """c_f |omega_m| [W]: friction and iron loss, whatever the torque."""
        return self.friction_loss * abs(shaft_speed)

    def electrical_power(self, shaft_torque: float, shaft_speed: float) -> float:
        """P_e = tau_m omega_m + R (tau_m/k_t)^2 + c_f |omega_m| [W]; negative when the motor regenerates."""
        return shaft_torque * shaft_speed + self.copper_loss(shaft_torque) + self.idle_loss(shaft_speed)

    def operate(self, command: float, wheel_speed: float, scale: float) -> Operation:
        """The motor driving a wheel at ``wheel_speed`` [rad/s] on the wheel-torque ``command`` [N m]:
        clipped to the envelope, then scaled by the battery's ``scale``."""
        shaft_speed = self.gear_ratio * wheel_speed
        tau = scale * self.shaft_torque(command, wheel_speed)
        loss = self.copper_loss(tau) + self.idle_loss(shaft_speed)
        return Operation(self.gear_ratio * tau, shaft_speed, tau * shaft_speed + loss, loss)


class Operation(NamedTuple):
    """What a motor does at one instant."""

    wheel_torque: float  # G tau_m [N m]
    shaft_speed: float  # [rad/s]
    power: float  # electrical [W], negative regenerating
    loss: float  # copper, friction and iron [W]


@dataclass(frozen=True)
class PowerDemand:
    """A motor's electrical power as a function of the battery's torque scale s in [0, 1]:
    P_e(s) = idle + s mechanical + s^2 copper [W], at the clipped command (s = 1)."""

    mechanical: float  # tau_m omega_m at s = 1
    copper: float  # R (tau_m/k_t)^2 at s = 1
    idle: float  # c_f |omega_m|

    def at(self, scale: float) -> float:
        return self.idle + scale * self.mechanical + scale * scale * self.copper


def demand(motor: Motor, command: float, wheel_speed: float) -> PowerDemand:
    """The power demand of ``command`` (a wheel torque [N m]) at ``wheel_speed`` [rad/s]."""
    shaft_speed = motor.gear_ratio * wheel_speed
    tau = motor.shaft_torque(command, wheel_speed)
    return PowerDemand(tau * shaft_speed, motor.copper_loss(tau), motor.idle_loss(shaft_speed))
