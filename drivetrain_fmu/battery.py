"""The battery and its bus (model §13): terminal voltage, current, charge and discharge limits,
the common torque scale that keeps the bus inside them, and the state of charge.

SI throughout (powers in W, voltages in V, currents in A, charge in A s); the state of charge is
a fraction in [0, 1]. The bus carries every motor's electrical power plus the hotel load; where
the motors regenerate more than the battery may take, the brakes dissipate the rest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

from .motor import PowerDemand

HOURS = 3600.0  # [s/h]


@dataclass(frozen=True)
class Battery:
    """The cells, their limits and the hotel load. Defaults: docs/drivetrain.md."""

    capacity_ah: float = 330.0  # Q [A h]
    min_voltage: float = 250.0  # V_oc at SoC 0 [V]
    max_voltage: float = 336.0  # V_oc at SoC 1 [V]
    internal_resistance: float = 0.05  # R_b [Ohm]
    max_discharge_power: float = 60000.0  # P_dis at the terminals [W]
    max_charge_power: float = 20000.0  # P_chg at the terminals [W]
    hotel_load: float = 1500.0  # P_aux: life support, thermal control, avionics [W]
    initial_soc: float = 1.0  # [1]

    def problems(self) -> list[str]:
        """What is wrong with these values, one line per field (empty when they can run)."""
        out = [f"{f.name}: expected a finite number, got {getattr(self, f.name)!r}" for f in fields(self)
               if not math.isfinite(getattr(self, f.name))]
        if out:
            return out
        for name in ("capacity_ah", "min_voltage", "max_voltage", "max_discharge_power"):
            if getattr(self, name) <= 0.0:
                out.append(f"{name}: expected a positive value, got {getattr(self, name)}")
        for name in ("internal_resistance", "max_charge_power", "hotel_load"):
            if getattr(self, name) < 0.0:
                out.append(f"{name}: expected a value >= 0, got {getattr(self, name)}")
        if self.max_voltage < self.min_voltage:
            out.append(f"max_voltage: expected at least min_voltage ({self.min_voltage} V), got {self.max_voltage}")
        if not 0.0 < self.initial_soc <= 1.0:
            out.append(f"initial_soc: expected a state of charge in (0, 1] (an empty battery cannot start a run), got {self.initial_soc}")
        return out

    @property
    def capacity(self) -> float:
        """Q [A s]."""
        return self.capacity_ah * HOURS

    def open_circuit_voltage(self, soc: float) -> float:
        """V_oc [V], linear from min_voltage at SoC 0 to max_voltage at SoC 1."""
        return self.min_voltage + (self.max_voltage - self.min_voltage) * soc

    def energy_left(self, soc: float) -> float:
        """What the cells hold above SoC 0 [J]: Q times the integral of V_oc from 0 to ``soc``."""
        return self.capacity * soc * (self.min_voltage + 0.5 * (self.max_voltage - self.min_voltage) * soc)

    def deliverable_power(self, soc: float) -> float:
        """The most the terminals can give [W]: P_dis, or V_oc^2 / (4 R_b) where that is less (no current beyond)."""
        if self.internal_resistance == 0.0:
            return self.max_discharge_power
        return min(self.max_discharge_power, self.open_circuit_voltage(soc) ** 2 / (4.0 * self.internal_resistance))

    def terminal_power(self, motor_power: float) -> tuple[float, float]:
        """(what the terminals give, what the brakes dissipate) [W] for the motors' electrical power
        ``motor_power`` [W] and the hotel load: regeneration beyond P_chg goes to the brakes."""
        bus = motor_power + self.hotel_load
        terminal = max(bus, -self.max_charge_power)
        return terminal, terminal - bus

    def current(self, terminal_power: float, soc: float) -> float:
        """I [A], the smaller root of (V_oc - R_b I) I = P (positive discharging); raises ValueError without a real root."""
        v = self.open_circuit_voltage(soc)
        r = self.internal_resistance
        if r == 0.0:
            return terminal_power / v
        discriminant = v * v - 4.0 * r * terminal_power
        if discriminant < 0.0:
            raise ValueError(f"the battery cannot deliver {terminal_power:.6g} W at SoC {soc:.4g} (at most {v * v / (4 * r):.6g} W)")
        # the smaller root, written so that it does not cancel at small powers
        return 2.0 * terminal_power / (v + math.sqrt(discriminant))


def torque_scale(demands: Sequence[PowerDemand], hotel_load: float, limit: float) -> float:
    """The common factor s in [0, 1] on every motor's torque that keeps the bus power
    sum_i P_e,i(s) + hotel_load within ``limit`` [W]: 1 where the full commands fit, else the
    largest s that fits (0 where even s = 0 does not)."""
    copper = sum(d.copper for d in demands)
    mechanical = sum(d.mechanical for d in demands)
    fixed = sum(d.idle for d in demands) + hotel_load - limit
    if copper + mechanical + fixed <= 0.0:
        return 1.0
    if fixed >= 0.0:
        return 0.0
    # copper s^2 + mechanical s + fixed = 0 with fixed < 0 < f(1): one root in (0, 1)
    if copper == 0.0:
        return min(max(-fixed / mechanical, 0.0), 1.0)
    root = (-mechanical + math.sqrt(mechanical * mechanical - 4.0 * copper * fixed)) / (2.0 * copper)
    return min(max(root, 0.0), 1.0)


@dataclass(frozen=True)
class BusStep:
    """One step of the bus at held powers: the powers [W] and the state of charge after it."""

    terminal_power: float  # what the cells' terminals give (negative charging)
    brake_power: float  # regeneration the battery could not take, dissipated by the brakes (>= 0)
    current: float  # [A], at the step's midpoint charge
    cell_power: float  # V_oc I: drawn from the cells (terminal power + resistive loss)
    resistive_loss: float  # R_b I^2
    soc: float  # after the step


def bus_step(battery: Battery, motor_power: float, soc: float, step: float) -> BusStep:
    """The bus over ``step`` [s] with the motors' electrical power ``motor_power`` [W] held:
    regeneration beyond P_chg goes to the brakes; the charge follows dSoC/dt = -I/Q (midpoint rule),
    and the cell power, the resistive loss and the terminal power agree at that midpoint exactly."""
    terminal, brake = battery.terminal_power(motor_power)
    half = soc - battery.current(terminal, soc) * 0.5 * step / battery.capacity
    current = battery.current(terminal, half)
    loss = battery.internal_resistance * current * current
    return BusStep(terminal, brake, current, terminal + loss, loss, soc - current * step / battery.capacity)
