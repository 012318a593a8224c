"""The rover as a co-simulation: which FMU plays each unit, how its variables map
onto the port contract of model §5, and the parameter values each unit gets.
:mod:`.topology` turns it into the engine's system of units and connections."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path

from chassis_fmu import ports as chassis_ports
from driver_fmu import ports as driver_ports
from drivetrain_fmu import ports as drivetrain_ports
from drivetrain_fmu.battery import Battery
from drivetrain_fmu.motor import Motor
from fmu_common.ports import BASE_UNITS, Port
from suspension_fmu import ports as suspension_ports
from suspension_fmu.active import ActiveLaw, BodyModes
from suspension_fmu.laws import DampingLaw
from terrain_fmu import ports as terrain_ports
from terrain_fmu.surface import Terrain
from wheel_fmu import ports as wheel_ports

from .vehicle import Rover

CHASSIS = "chassis"
DRIVER = "driver"
TERRAIN = "terrain"
SUSPENSION = "suspension"
BATTERY = "battery"
MOTOR = "motor"  # motor<i> drives wheel i
DEFAULT_FMUS = {CHASSIS: "Chassis.fmu", "wheel": "WheelSuspension.fmu", DRIVER: "DriverSchedule.fmu", TERRAIN: "Terrain.fmu",
                SUSPENSION: "SuspensionController.fmu", MOTOR: "Motor.fmu", BATTERY: "Battery.fmu"}
NAMED_UNITS = (CHASSIS, DRIVER, TERRAIN, SUSPENSION)  # the units that have ports per wheel

# Ports a unit must offer (directly or through its port map); the rest of the
# contract is optional: recorded or set when present.
REQUIRED_WHEEL_INPUTS = ("hub_z", "hub_vz", "hub_vx", "hub_vy", "steer", "torque")
REQUIRED_WHEEL_OUTPUTS = ("Fx", "Fy", "Fz")


@dataclass(frozen=True)
class PortMapping:
    """Where a contract port lives in a unit's FMU.

    ``variable`` is the FMU's variable name; values convert as
    ``fmu_value = scale * contract_value + offset`` in both directions.
    """

    variable: str
    scale: float = 1.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.scale) and self.scale != 0.0 and math.isfinite(self.offset)):
            raise ValueError(f"port map of {self.variable!r}: scale must be finite and non-zero, offset finite")

    @property
    def is_identity(self) -> bool:
        return self.scale == 1.0 and self.offset == 0.0


@dataclass(frozen=True)
class UnitSpec:
    """One unit of the system.

    ``fmu``: path of the FMU, or None for the one ``build-fmus`` writes.
    ``port_map``: contract name -> FMU variable name or :class:`PortMapping`.
    ``parameters``: extra parameter values by FMU variable name (any parameter
    of that FMU; set after the configuration's own values).
    ``isolate``: run the unit in a child process, so that its crash fails the run
    instead of killing it (:mod:`orchestrator.fmi.isolated`).
    """

    fmu: Path | None = None
    port_map: Mapping[str, str | PortMapping] = field(default_factory=dict)
    parameters: Mapping[str, float] = field(default_factory=dict)
    isolate: bool = False

    def mapping(self, contract_name: str) -> PortMapping:
        target = self.port_map.get(contract_name, contract_name)
        return target if isinstance(target, PortMapping) else PortMapping(target)


@dataclass(frozen=True)
class Drivetrain:
    """Motors with their gears on the ``motored`` wheels (1-based) and the battery that feeds them (model §13).
    The rotor's inertia is the wheels' business: :meth:`Scenario.rover` adds J_m G^2 to each motored wheel's."""

    motor: Motor = field(default_factory=Motor)
    battery: Battery = field(default_factory=Battery)
    motored: tuple[int, ...] = ()

    def problems(self) -> list[str]:
        """What is wrong, each line naming the key (``motor.max_power: ...``)."""
        return [*(f"motor.{p}" for p in self.motor.problems()), *(f"battery.{p}" for p in self.battery.problems())]


@dataclass(frozen=True)
class SystemSpec:
    """The rover as a co-simulation: its physics configuration and its units."""

    rover: Rover
    chassis: UnitSpec = field(default_factory=UnitSpec)
    wheels: tuple[UnitSpec, ...] = ()
    driver: UnitSpec = field(default_factory=UnitSpec)
    terrain: Terrain | None = None  # None: level homogeneous ground, no terrain unit
    terrain_unit: UnitSpec = field(default_factory=UnitSpec)
    initial_speed: float = 0.0  # [m/s]
    initial_omega: Sequence[float] | None = None  # [rad/s], default r omega = v0
    fmu_dir: Path | None = None  # where the default FMUs are; None: default_fmu_dir()
    suspension: DampingLaw | None = None  # None: passive dampers, no controller unit
    active_suspension: ActiveLaw | None = None  # the controller's active law (model §14), its dampers then passive
    suspension_unit: UnitSpec = field(default_factory=UnitSpec)
    seats: tuple[tuple[float, float, float], ...] = chassis_ports.DEFAULT_SEATS[:2]  # crew seats (x, y, z) [m] from the CoG
    force_law: bool = True  # wheels and chassis that offer it exchange the forces' law over a step (docs/engine.md)
    schedule_table: bool = False  # a driver that has them gets its schedules as Real table parameters where they fit
    drivetrain: Drivetrain | None = None  # None: the driver's torque goes to the wheels as it is, no motor or battery units
    motor_units: Mapping[int, UnitSpec] = field(default_factory=dict)  # by wheel index; default UnitSpec()
    battery_unit: UnitSpec = field(default_factory=UnitSpec)

    def __post_init__(self) -> None:
        if not self.wheels:
            object.__setattr__(self, "wheels", tuple(UnitSpec() for _ in range(self.rover.n_wheels)))
        if len(self.wheels) != self.rover.n_wheels:
            raise ValueError(f"{self.rover.n_wheels} wheels configured but {len(self.wheels)} wheel units given")
        if len(self.seats) > chassis_ports.MAX_SEATS:
            raise ValueError(f"at most {chassis_ports.MAX_SEATS} crew seats, got {len(self.seats)}")

    @property
    def n_wheels(self) -> int:
        return self.rover.n_wheels

    @property
    def soil_map(self) -> bool:
        """Whether the terrain's soil varies over the map (its unit then gives the wheels their soil)."""
        return self.terrain is not None and bool(self.terrain.soil_regions)

    def motored(self) -> tuple[int, ...]:
        """The wheels (1-based) that a motor unit drives (none without a drivetrain)."""
        return () if self.drivetrain is None else self.drivetrain.motored

    def unit_names(self) -> list[str]:
        names = [CHASSIS, *(f"wheel{i}" for i in range(1, self.n_wheels + 1)), DRIVER]
        names += [TERRAIN] if self.terrain is not None else []
        names += [SUSPENSION] if self.suspension is not None else []
        return names + [*(f"{MOTOR}{i}" for i in self.motored()), BATTERY] if self.drivetrain is not None else names

    def unit(self, name: str) -> UnitSpec:
        if name == CHASSIS:
            return self.chassis
        if name == DRIVER:
            return self.driver
        if name == TERRAIN:
            return self.terrain_unit
        if name == SUSPENSION:
            return self.suspension_unit
        if name == BATTERY:
            return self.battery_unit
        if name.startswith(MOTOR):
            return self.motor_units.get(int(name[len(MOTOR):]), UnitSpec())
        return self.wheels[int(name[5:]) - 1]

    def fmu_path(self, name: str) -> Path:
        """The FMU playing unit ``name``: its own, or the one ``build-fmus`` writes."""
        spec = self.unit(name)
        if spec.fmu is not None:
            return Path(spec.fmu)
        kind = name.rstrip("0123456789") if name.startswith(("wheel", MOTOR)) else name
        return (self.fmu_dir or default_fmu_dir()) / DEFAULT_FMUS[kind]

    def contract_parameters(self, name: str) -> dict[str, float | str]:
        """Parameter values this configuration gives unit ``name``, by contract name."""
        v0 = self.initial_speed
        if name == DRIVER:
            return {}
        if name == TERRAIN:
            return terrain_parameters(self.rover, self.terrain)
        if name == SUSPENSION:
            return suspension_parameters(self.rover, self.suspension, self.active_suspension)
        if name == BATTERY:
            return battery_parameters(self.drivetrain.battery)
        if name.startswith(MOTOR):
            return {n: getattr(self.drivetrain.motor, n) for n in drivetrain_ports.MOTOR_PARAMETERS}
        if name == CHASSIS:
            values = chassis_ports.parameter_values(self.rover.chassis)
            values["vx0"] = v0
            values["n_seats"] = len(self.seats)
            values.update({f"seat{k}.{c}": v for k, seat in enumerate(self.seats, start=1) for c, v in zip("xyz", seat)})
            return values
        index = int(name[5:]) - 1
        params = self.rover.wheels[index]
        values = wheel_ports.parameter_values(params)
        if self.soil_map:
            values["soil_from_ground"] = 1
        omega = self.initial_omega[index] if self.initial_omega is not None else v0 / params.wheel_radius
        values["omega0"] = omega
        return values


def terrain_parameters(rover: Rover, terrain: Terrain | None) -> dict[str, float | str]:
    """The terrain unit's parameters for ``rover`` on ``terrain``, by contract name."""
    values: dict[str, float | str] = {"n_wheels": rover.n_wheels, "wheel_radius": rover.wheels[0].wheel_radius,
                                      "gravity": rover.chassis.gravity}
    for i, (x, y) in enumerate(rover.positions(), start=1):
        values[f"wheel{i}.x"] = x
        values[f"wheel{i}.y"] = y
    soil = rover.wheels[0].soil  # outside the soil map's regions
    values.update({f"soil.{f.name}": float(getattr(soil, f.name)) for f in fields(soil)})
    values["terrain"] = json.dumps((terrain or Terrain()).as_dict(), separators=(",", ":"))
    return values


def suspension_parameters(rover: Rover, law: DampingLaw, active: ActiveLaw | None = None) -> dict[str, float | int]:
    """The suspension controller's parameters for ``rover`` under ``law`` (and the ``active`` law), by contract name."""
    values: dict[str, float | int] = {"n_wheels": rover.n_wheels, "law": suspension_ports.LAW_NAMES.index(law.law if active is None else active.law),
                                      "c_min": law.c_min, "c_max": law.c_max, "c_sky": law.c_sky, "c_ground": law.c_ground, "alpha": law.alpha}
    values.update({f"wheel{i}.passive_damping": w.suspension_damping for i, w in enumerate(rover.wheels, start=1)})
    if active is not None:  # a third-party semi-active controller need not have the active law's parameters
        values.update({name: getattr(active, name) for name in suspension_ports.ACTIVE_PARAMETERS})
        values.update(sprung_mass=rover.chassis.sprung_mass, I_xx=rover.chassis.I_xx, I_yy=rover.chassis.I_yy)
        for i, (w, (x, y)) in enumerate(zip(rover.wheels, rover.positions()), start=1):
            values.update({f"wheel{i}.stiffness": w.suspension_stiffness, f"wheel{i}.x": x, f"wheel{i}.y": y})
    return values


def body_modes(rover: Rover) -> BodyModes:
    """The rover's body as the active laws see it (model §14): hub positions, suspensions, mass and inertias."""
    x, y = zip(*rover.positions())
    return BodyModes(x, y, tuple(w.suspension_stiffness for w in rover.wheels), tuple(w.suspension_damping for w in rover.wheels),
                     rover.chassis.sprung_mass, rover.chassis.I_xx, rover.chassis.I_yy)


def battery_parameters(battery: Battery) -> dict[str, float]:
    """The battery unit's parameters, by contract name (its charge in A s)."""
    values = {n: getattr(battery, n) for n in drivetrain_ports.BATTERY_PARAMETERS if n != "capacity"}
    return {**values, "capacity": battery.capacity}


def contract_ports(name: str) -> dict[str, Port]:
    """The contract ports of a unit by name (``chassis``, ``wheel<i>``, ``driver``, ``terrain``, ``suspension``,
    ``motor<i>`` or ``battery``)."""
    tables = {CHASSIS: chassis_ports.PORTS, DRIVER: driver_ports.PORTS, TERRAIN: terrain_ports.PORTS, SUSPENSION: suspension_ports.PORTS,
              BATTERY: drivetrain_ports.BATTERY_PORTS}
    if name.startswith(MOTOR):
        return {p.name: p for p in drivetrain_ports.MOTOR_PORTS}
    return {p.name: p for p in tables.get(name, wheel_ports.PORTS)}


def unit_exponents(unit: str) -> tuple[tuple[str, int], ...]:
    return tuple(sorted(BASE_UNITS[unit].items(), key=lambda kv: ("kg", "m", "s", "A", "K", "mol", "cd", "rad").index(kv[0])))


def default_fmu_dir() -> Path:
    """Where ``build-fmus`` puts the default units: $ROVER_COSIM_FMUS, else ./fmus."""
    return Path(os.environ.get("ROVER_COSIM_FMUS", "fmus"))
