"""The motor's and the battery's FMI variables (model §13).

A motor unit sits between the driver and one wheel: the driver's wheel-torque command and the
wheel's spin in, the torque it gives the wheel out, with its electrical power and its power
demand as a function of the battery's torque scale (``demand.*``: the battery solves for the
scale from them, so the scale does not depend on the power it limits and no loop closes).
The battery unit takes every motor's power and demand and gives the motors that scale.
Energies are integrals over the run kept by the units (left-point rule over each step on the
values of its start, the values the master exchanges), so that the balance closes exactly.
"""

from __future__ import annotations

from fmu_common.ports import Port

from .battery import Battery
from .motor import Motor

MAX_MOTORS = 12
DEMANDS = ("mechanical", "copper", "idle")  # PowerDemand's fields: P_e(s) = idle + s mechanical + s^2 copper
MOTOR_INPUTS = ("torque_command", "omega", "torque_scale")

MOTOR_PARAMETERS = {  # Motor field: (unit, description)
    "max_torque": ("N.m", "tau_max: the largest shaft torque, up to the base speed"),
    "max_power": ("W", "P_max: the largest shaft power, from the base speed P_max/tau_max on"),
    "max_speed": ("rad/s", "omega_max: the shaft speed beyond which the motor gives no torque"),
    "gear_ratio": ("1", "G: shaft turns per wheel turn (wheel torque G tau_m)"),
    "winding_resistance": ("Ohm", "R: the copper loss is R (tau_m/k_t)^2"),
    "torque_constant": ("N.m/A", "k_t: shaft torque per ampere"),
    "friction_loss": ("W.s/rad", "c_f: friction and iron loss c_f |omega_m|"),
    "rotor_inertia": ("kg.m2", "J_m: the rotor's inertia (J_m G^2 is part of the wheel's spin inertia, set there)"),
}
BATTERY_PARAMETERS = {  # Battery field (capacity in A s): (unit, description)
    "capacity": ("A.s", "Q: the cells' charge (3600 x their A h)"),
    "min_voltage": ("V", "V_oc at state of charge 0"),
    "max_voltage": ("V", "V_oc at state of charge 1"),
    "internal_resistance": ("Ohm", "R_b: terminal voltage V_oc - R_b I"),
    "max_discharge_power": ("W", "P_dis: the most the terminals give; beyond it every motor's torque is scaled down by one factor"),
    "max_charge_power": ("W", "P_chg: the most regeneration the cells take; the brakes dissipate the rest"),
    "hotel_load": ("W", "P_aux: life support, thermal control, avionics"),
    "initial_soc": ("1", "State of charge at the start"),
}
MOTOR_ENERGIES = {
    "drive_energy": "Mechanical work given to the wheel while motoring (tau_m omega_m > 0)",
    "generated_energy": "Mechanical work taken from the wheel while generating (tau_m omega_m < 0), as a positive number",
    "loss_energy": "Copper, friction and iron losses",
    "time_at_torque_limit": "Time the command was clipped to the envelope",
    "time_above_base_speed": "Time the shaft turned faster than the base speed",
}
BATTERY_ENERGIES = {
    "battery_energy": "Energy drawn from the cells, V_oc I (negative: charged)",
    "bus_energy": "Energy through the terminals: the motors' electrical power and the hotel load, less what the brakes took",
    "hotel_energy": "Energy of the hotel load",
    "brake_energy": "Regeneration beyond the charge limit, dissipated by the brakes",
    "resistive_loss_energy": "Loss in the cells' internal resistance",
}
_MOTOR_DEFAULTS = Motor()
_BATTERY_DEFAULTS = Battery()

MOTOR_PORTS: list[Port] = [
    Port("torque_command", "input", "N.m", "Wheel torque asked of the motor (the driver's)", 0.0),
    Port("omega", "input", "rad/s", "Wheel spin rate", 0.0),
    Port("torque_scale", "input", "1", "The battery's common factor on every motor's torque", 1.0),
    Port("torque", "output", "N.m", "Wheel torque G s tau_m: the command clipped to the envelope at the motor's speed, scaled",
         depends_on=MOTOR_INPUTS),
    Port("motor_speed", "output", "rad/s", "Shaft speed G omega", depends_on=("omega",)),
    Port("available_torque", "output", "N.m", "The largest wheel torque the envelope allows at this speed", depends_on=("omega",)),
    Port("power", "output", "W", "Electrical power, negative regenerating", depends_on=MOTOR_INPUTS),
    Port("loss_power", "output", "W", "Copper, friction and iron losses", depends_on=MOTOR_INPUTS),
    *(Port(f"demand.{d}", "output", "W", f"Power demand at the clipped command: its {d} part (P_e(s) = idle + s mechanical + s^2 copper)",
           depends_on=("torque_command", "omega")) for d in DEMANDS),
    *(Port(name, "output", "s" if name.startswith("time") else "J", desc + " since the start") for name, desc in MOTOR_ENERGIES.items()),
    *(Port(name, "parameter", unit, desc, getattr(_MOTOR_DEFAULTS, name), variability="fixed")
      for name, (unit, desc) in MOTOR_PARAMETERS.items()),
    Port("failed", "parameter", "1", "1: the motor has failed (no torque, no power), 0: it works", 0, type="Integer"),
]

BATTERY_PORTS: list[Port] = [
    *(Port(f"motor{i}.power", "input", "W", f"Motor {i} electrical power", 0.0) for i in range(1, MAX_MOTORS + 1)),
    *(Port(f"motor{i}.demand.{d}", "input", "W", f"Motor {i} power demand, its {d} part", 0.0)
      for i in range(1, MAX_MOTORS + 1) for d in DEMANDS),
    Port("torque_scale", "output", "1", "Common factor on every motor's torque that keeps the bus within the discharge limit",
         depends_on=tuple(f"motor{i}.demand.{d}" for i in range(1, MAX_MOTORS + 1) for d in DEMANDS)),
    *(Port(name, "output", unit, desc, depends_on=tuple(f"motor{i}.power" for i in range(1, MAX_MOTORS + 1)))
      for name, unit, desc in (("bus_power", "W", "Power through the terminals (negative charging)"),
                               ("brake_power", "W", "Regeneration dissipated by the brakes"),
                               ("current", "A", "Cell current, positive discharging"),
                               ("voltage", "V", "Terminal voltage V_oc - R_b I"))),
    Port("soc", "output", "1", "State of charge"),
    Port("energy_left", "output", "J", "What the cells hold above state of charge 0"),
    *(Port(name, "output", "J", desc + " since the start") for name, desc in BATTERY_ENERGIES.items()),
    *(Port(name, "parameter", unit, desc, getattr(_BATTERY_DEFAULTS, name) if name != "capacity" else _BATTERY_DEFAULTS.capacity,
           variability="fixed") for name, (unit, desc) in BATTERY_PARAMETERS.items()),
]

