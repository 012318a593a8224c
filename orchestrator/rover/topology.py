"""The one place that says how the rover's units connect.

:func:`rover_system` turns a :class:`~.spec.SystemSpec` and the driver's
inputs into the engine's :class:`~orchestrator.cosim.System`:

- the chassis' hub outputs ``wheel<i>.hub_*`` feed wheel i's ``hub_*``;
- wheel i's ``Fx``, ``Fy``, ``Fz`` feed the chassis' ``wheel<i>.F*``; where
  both units have them (and ``force_law`` is on), the forces' linear law in
  the hub velocity (``law.Fx0``, ``law.Fy0``, ``law.dFx_dvx`` ...) feeds the
  chassis' ``wheel<i>.law.*`` instead of ``Fx``, ``Fy``, and the hub
  velocities are given to the wheel as they are (predictor ``self``): such
  a wheel extrapolates them itself (docs/engine.md);
- the driver unit's ``wheel<i>.torque`` and ``wheel<i>.steer`` feed wheel
  i's ``torque`` and ``steer`` (its schedules are its ``schedule`` parameter);
  with a speed or yaw-rate hold, its ``wheel<i>.drive_torque`` feeds
  ``torque`` instead (also with traction control, which reads wheel i's
  ``slip`` and ``omega`` at its ``wheel<i>.slip``, ``wheel<i>.omega``), and with a path its
  ``wheel<i>.drive_steer`` feeds ``steer``; the chassis outputs its closed loops read (``vx``,
  ``yaw_rate``, ``X``, ``Y``, ``yaw``) feed its inputs of those names;
- on a terrain, the chassis' ``X``, ``Y``, ``yaw`` feed the terrain unit,
  whose ``wheel<i>.terrain_z`` and ``wheel<i>.ground_gravity`` (and with a
  soil map ``wheel<i>.ground.<soil name>``) feed wheel i and whose
  ``grade_pitch``, ``grade_roll`` feed the chassis;
- with a drivetrain, motor i sits between the driver and wheel i: the driver's
  torque feeds its ``torque_command``, wheel i's ``omega`` its ``omega``, and its
  ``torque`` feeds wheel i's ``torque``; its ``power`` and ``demand.*`` feed the
  battery's ``motor<i>.*``, whose ``torque_scale`` feeds every motor's. Every
  motor and battery input holds its value of the communication point over the
  step, so that the units' energy integrals are of the values exchanged and the
  balance closes; the wheel's torque is extrapolated as before;
- with a semi-active suspension, the chassis' ``wheel<i>.hub_vz`` and wheel
  i's ``vz_unsprung`` feed the suspension controller's ``wheel<i>.hub_vz``
  and ``wheel<i>.vz_unsprung``, and its ``wheel<i>.damping`` feeds wheel i's
  ``damping``; with an active law also wheel i's ``compression`` its
  ``wheel<i>.compression``, the chassis' ``vz``, ``pitch``, ``roll``,
  ``pitch_rate``, ``roll_rate`` its ``heave_rate``, ``pitch`` ... (and on a
  terrain the grades), all held over the step, and its
  ``wheel<i>.actuator_command`` feeds wheel i's ``actuator_command``;
- every contract parameter a unit offers gets the configuration's value.

Each unit's variables are found through its port map (model §5 names by
default) and checked against the contract: every problem comes out at once,
naming unit, FMU and port. Recorded signals keep the contract names and SI
units (``chassis.X``, ``wheel3.Fx``, ``wheel3.torque``), whatever the FMU
calls them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from chassis_fmu.ports import GRADE_INPUTS, HUB_OUTPUTS, LAW_INPUTS, MAX_SEATS
from driver_fmu.ports import NEXT_EVENT, PATH_OUTPUTS, PATH_PARAMETERS, SPEED_HOLD_PARAMETERS, TRACTION_PARAMETERS, YAW_HOLD_PARAMETERS
from driver_fmu.schedule import PathProgram, decode_schedules, encode_schedules, tabulate
from drivetrain_fmu.ports import DEMANDS
from fmu_common.soil_ports import SOIL_FIELDS
from terrain_fmu.ports import POSE
from wheel_fmu.types import ELEMENT_OUTPUTS, has_suspension_elements

from ..cosim import Bound, ConfigurationError, Connection, ParameterEvent, Signal, System, Unit
from ..fmi import FmuError, FmuFile, Variable
from .inputs import DriveInputs
from .spec import (
    BATTERY,
    CHASSIS,
    DRIVER,
    MOTOR,
    NAMED_UNITS,
    REQUIRED_WHEEL_INPUTS,
    REQUIRED_WHEEL_OUTPUTS,
    SUSPENSION,
    TERRAIN,
    PortMapping,
    SystemSpec,
    contract_ports,
    unit_exponents,
)

FORCES = ("Fx", "Fy", "Fz")
_EXTRAPOLATED = "linear"  # a motor's torque reaches its wheel extrapolated over the step, as the driver's would
LAW_PREDICTS = ("hub_vx", "hub_vy")  # the wheel inputs a wheel that gives its law extrapolates itself
LAW_REPLACES = ("Fx", "Fy")  # the forces its law replaces at the chassis
LAW_COUPLING = "law_coupling"  # the wheel parameter: 1 coupled through its law (the master holds LAW_PREDICTS)
DRIVER_SIGNALS = ("torque", "steer")
GROUND_INPUTS = ("terrain_z", "ground_gravity")  # what the terrain unit hands each wheel
SUSPENSION_INPUTS = ("hub_vz", "vz_unsprung")  # what the suspension controller reads of each wheel
# what an active law reads of the chassis: the controller's input and the chassis' output
ACTIVE_BODY_INPUTS = {"heave_rate": "vz", "pitch": "pitch", "roll": "roll", "pitch_rate": "pitch_rate", "roll_rate": "roll_rate"}
TRACTION_SIGNALS = ("slip", "omega")  # what the driver's traction control reads of each wheel
MOTOR_TO_BATTERY = ("power", *(f"demand.{d}" for d in DEMANDS))  # what the battery reads of each motor

# Limits no rover state reaches; past them the run has diverged.
HUB_POSITION_BOUND = 100.0  # [m]
HUB_SPEED_BOUND = 1000.0  # [m/s]
FORCE_BOUND = 1e8  # [N]


@dataclass(frozen=True)
class ParameterChange:
    """Set a tunable parameter of a unit at ``time`` [s] (contract or FMU name, SI value)."""

    time: float
    unit: str
    name: str
    value: float


@dataclass(frozen=True)
class Port:
    """A contract port found in a unit's FMU: SI value = ``scale`` * contract value + ``offset``."""

    contract: str
    variable: Variable
    scale: float
    offset: float

    def raw(self, contract_value: float) -> float:
        """The FMU value of a contract (SI) value."""
        return (self.scale * contract_value + self.offset - self.variable.offset) / self.variable.factor


@dataclass
class RoverSystem:
    """The engine's system with the FMUs it was resolved against (close them with :meth:`close`)."""

    system: System
    files: dict[Path, FmuFile]
    ports: dict[str, dict[str, Port]]
    skipped_parameters: dict[str, list[str]] = field(default_factory=dict)

    def close(self) -> None:
        for f in self.files.values():
            f.close()

    def parameter_events(self, changes: Sequence[ParameterChange]) -> list[ParameterEvent]:
        """Parameter changes by contract name as engine events on the FMU's variables."""
        events = []
        for ch in changes:
            port = self.ports.get(ch.unit, {}).get(ch.name)
            if port is not None:
                events.append(ParameterEvent(ch.time, ch.unit, port.variable.name, port.raw(ch.value)))
            else:
                events.append(ParameterEvent(ch.time, ch.unit, ch.name, ch.value))
        return events


def resolve_port(unit: str, fmu: FmuFile, contract: str, mapping: PortMapping, causality: str, unit_symbol: str,
                 problems: list[str]) -> Port | None:
    """Contract port ``contract`` of ``unit`` in ``fmu``, or None with the problem added."""
    var = fmu.variables.get(mapping.variable)
    via = f" (mapped to {mapping.variable!r})" if mapping.variable != contract else ""
    if var is None:
        problems.append(f"{unit} ({fmu.path.name}): no variable {mapping.variable!r} for the {causality} port {contract!r}{via}")
        return None
    if var.causality != causality:
        problems.append(f"{unit} ({fmu.path.name}): {mapping.variable!r}{via} is an {var.causality}, expected an {causality} for port {contract!r}")
        return None
    if causality != "parameter" and not var.is_real:
        problems.append(f"{unit} ({fmu.path.name}): {mapping.variable!r}{via} is of type {var.type}, expected a real for port {contract!r}")
        return None
    if var.base_exponents is not None and unit_symbol and tuple(sorted(var.base_exponents)) != tuple(sorted(unit_exponents(unit_symbol))):
        problems.append(f"{unit} ({fmu.path.name}): {mapping.variable!r}{via} has unit {var.unit!r},"
                        f" incompatible with {unit_symbol!r} of port {contract!r}")
        return None
    if mapping.is_identity:
        return Port(contract, var, 1.0, 0.0)
    # an explicit map gives the FMU value itself (its declared unit is not applied on top)
    return Port(contract, var, var.factor * mapping.scale, var.factor * mapping.offset + var.offset)


def _connect(source_unit: str, source: Port, target_unit: str, target: Port, predictor: str | None = None) -> Connection:
    # contract c = (SI_source - O_s) / S_s, SI_target = S_t c + O_t
    factor = target.scale / source.scale
    return Connection((source_unit, source.variable.name), (target_unit, target.variable.name),
                      factor, target.offset - factor * source.offset, predictor=predictor)


def _signal(name: str, unit: str, port: Port) -> Signal:
    return Signal(name, unit, port.variable.name, 1.0 / port.scale, -port.offset / port.scale)


def _open(spec: SystemSpec, problems: list[str]) -> dict[str, FmuFile]:
    by_path: dict[Path, FmuFile | None] = {}
    fmus: dict[str, FmuFile] = {}
    for name in spec.unit_names():
        path = spec.fmu_path(name).resolve()
        if path not in by_path:
            try:
                by_path[path] = FmuFile(path)
            except FmuError as exc:
                problems.append(f"{name}: {exc}")
                by_path[path] = None
                continue
        if by_path[path] is None:
            problems.append(f"{name}: {path}: cannot be used (see above)")
        else:
            fmus[name] = by_path[path]
    return fmus


@dataclass(frozen=True)
class PortNeeds:
    """Which contract ports an ``n_wheels`` rover asks of its units.

    ``diagnostics``: the optional outputs too; ``terrain``: on a terrain unit's ground, ``soil_map``:
    with its soil map; ``closed_loop``: the chassis signals the driver's holds and path follower read;
    ``holds``: it closes a loop on the torque (a speed or yaw-rate hold, the traction control);
    ``traction``: its traction control reads the wheels' slip; ``path``: it follows a path;
    ``suspension``: a controller commands the dampers; ``active``: and the actuators (model §14); ``seats``: the crew seats whose accelerations
    are recorded; ``motored``: the wheels a motor drives; ``elements``: some wheel's suspension has
    elements beyond the linear default (model §14), whose travel and stop outputs are then recorded."""

    n_wheels: int
    diagnostics: bool = True
    terrain: bool = False
    soil_map: bool = False
    closed_loop: tuple[str, ...] = ()
    holds: bool = False
    traction: bool = False
    path: bool = False
    suspension: bool = False
    active: bool = False
    seats: int = MAX_SEATS
    motored: tuple[int, ...] = ()
    elements: bool = False

    @classmethod
    def of(cls, spec: SystemSpec, inputs: DriveInputs, *, diagnostics: bool) -> PortNeeds:
        return cls(spec.n_wheels, diagnostics, spec.terrain is not None, spec.soil_map, inputs.closed_loop,
                   inputs.closes_torque, inputs.traction is not None, inputs.path is not None, spec.suspension is not None,
                   spec.active_suspension is not None, len(spec.seats), tuple(spec.motored()),
                   any(has_suspension_elements(w) for w in spec.rover.wheels))

    def wanted(self, name: str) -> list[tuple[str, str, bool]]:
        """(contract port, causality, required) of unit ``name``."""
        n, diagnostics, terrain, soil_map = self.n_wheels, self.diagnostics, self.terrain, self.soil_map
        closed_loop, holds, path, suspension = self.closed_loop, self.holds, self.path, self.suspension
        seats, motored = self.seats, self.motored
        contract = contract_ports(name)
        if name == CHASSIS:
            wanted = [(f"wheel{i}.{f}", "input", True) for i in range(1, n + 1) for f in FORCES]
            wanted += [(f"wheel{i}.{h}", "output", True) for i in range(1, n + 1) for h in HUB_OUTPUTS]
            wanted += [(g, "input", True) for g in GRADE_INPUTS] if terrain else []
            wanted += [(f"wheel{i}.{f}", "input", False) for i in range(1, n + 1) for f in LAW_INPUTS]
            wanted += [(c, "output", True) for c in ACTIVE_BODY_INPUTS.values()] if self.active else []
            others = [p.name for p in contract.values() if p.causality == "output" and not p.name.startswith("wheel")]
            return wanted + [(p, "output", False) for p in others if not p.startswith("seat") or int(p[4:].split(".")[0]) <= seats]
        if name == SUSPENSION:
            wanted = [(f"wheel{i}.{s}", "input", True) for i in range(1, n + 1) for s in SUSPENSION_INPUTS]
            if self.active:
                wanted += [(f"wheel{i}.compression", "input", True) for i in range(1, n + 1)]
                wanted += [(b, "input", True) for b in ACTIVE_BODY_INPUTS]
                wanted += [(g, "input", True) for g in GRADE_INPUTS] if terrain else []
                wanted += [(f"wheel{i}.actuator_command", "output", True) for i in range(1, n + 1)]
            return wanted + [(f"wheel{i}.damping", "output", True) for i in range(1, n + 1)]
        if name == DRIVER:
            wanted = [(f"wheel{i}.{s}", "output", True) for i in range(1, n + 1) for s in DRIVER_SIGNALS]
            if holds:
                wanted += [(f"wheel{i}.drive_torque", "output", True) for i in range(1, n + 1)]
            if path:
                wanted += [(f"wheel{i}.drive_steer", "output", True) for i in range(1, n + 1)]
            diagnostics_wanted = [*(["cross_track_error", "heading_error", "path_progress"] if path else []),
                                  *(["yaw_rate_target"] if "yaw_rate" in closed_loop else [])]
            wanted += [(p, "output", False) for p in diagnostics_wanted]
            wanted += [(f"wheel{i}.{p}", "input", True) for i in range(1, n + 1) for p in TRACTION_SIGNALS] if self.traction else []
            return wanted + [(c, "input", True) for c in closed_loop]
        if name == BATTERY:
            wanted = [(f"{MOTOR}{i}.{p}", "input", True) for i in motored for p in MOTOR_TO_BATTERY]
            return wanted + [("torque_scale", "output", True), ("soc", "output", True)] + [
                (p.name, "output", False) for p in contract.values() if p.causality == "output" and p.name not in ("torque_scale", "soc")]
        if name.startswith(MOTOR):
            wanted = [(p, "input", True) for p in ("torque_command", "omega", "torque_scale")]
            required = ("torque", *MOTOR_TO_BATTERY)
            wanted += [(p, "output", True) for p in required]
            return wanted + [(p.name, "output", False) for p in contract.values() if p.causality == "output" and p.name not in required]
        if name == TERRAIN:
            wanted = [(p, "input", True) for p in POSE]
            wanted += [(f"wheel{i}.{p}", "output", True) for i in range(1, n + 1) for p in GROUND_INPUTS]
            wanted += [(g, "output", True) for g in GRADE_INPUTS]
            wanted += [(f"wheel{i}.rim_height", "output", False) for i in range(1, n + 1)]
            wanted += [(f"wheel{i}.ground.{f}", "output", True) for i in range(1, n + 1) for f in SOIL_FIELDS] if soil_map else []
            return wanted + [("ground_z", "output", False)]
        wanted = [(p, "input", True) for p in REQUIRED_WHEEL_INPUTS]
        wanted += [(p, "input", True) for p in GROUND_INPUTS] if terrain else [("terrain_z", "input", False)]
        wanted += [(f"ground.{f}", "input", True) for f in SOIL_FIELDS] if soil_map else []
        wanted += [("damping", "input", True), ("vz_unsprung", "output", True)] if suspension else []
        wanted += [("actuator_command", "input", True), ("compression", "output", True)] if self.active else []
        spin = ("omega",) if int(name[5:]) in motored else ()
        wanted += [(p, "output", True) for p in dict.fromkeys((*spin, *(TRACTION_SIGNALS if self.traction else ())))]
        wanted += [(p, "output", True) for p in REQUIRED_WHEEL_OUTPUTS]
        wanted += [(p, "output", False) for p in LAW_INPUTS]
        if diagnostics:
            wanted += [(p.name, "output", False) for p in contract.values()
                       if p.causality == "output" and p.name not in REQUIRED_WHEEL_OUTPUTS and p.name not in LAW_INPUTS
                       and (self.elements or p.name not in ELEMENT_OUTPUTS)]
        return wanted


def wheel_capacity(name: str, unit_spec, fmu: FmuFile) -> int:
    """How many wheels the chassis, driver, terrain or suspension unit in ``fmu`` has ports for (through its port map)."""
    per_wheel = {CHASSIS: [*FORCES, *HUB_OUTPUTS], DRIVER: list(DRIVER_SIGNALS), TERRAIN: list(GROUND_INPUTS),
                 SUSPENSION: [*SUSPENSION_INPUTS, "damping"]}[name]
    n = 0
    while all(unit_spec.mapping(f"wheel{n + 1}.{p}").variable in fmu.variables for p in per_wheel):
        n += 1
    return n


def _driver_parameters(spec: SystemSpec, unit_spec, fmu: FmuFile, inputs: DriveInputs, problems: list[str]) -> dict[str, object]:
    speed, yaw, follow = inputs.speed_hold, inputs.yaw_hold, inputs.path
    path = None if follow is None else PathProgram(follow.path, follow.steering, tuple(spec.rover.positions()))
    schedule = encode_schedules(inputs.torque, inputs.steer, speed=None if speed is None else speed.target,
                                hold=() if speed is None else speed.share, yaw_rate=None if yaw is None else yaw.target,
                                side=() if yaw is None else yaw.side, path=path,
                                speed_along_wheels=speed is not None and speed.along_wheels)
    values: dict[str, object] = {"schedule": schedule}
    # read back from the JSON, so that the table plays exactly what the String form would
    table = tabulate(decode_schedules(schedule)) if spec.schedule_table else None
    if table is not None and all(unit_spec.mapping(name).variable in fmu.variables for name in table):
        values = dict(table)  # tools that cannot set a String parameter read these
    if speed is not None:
        values.update(zip(SPEED_HOLD_PARAMETERS, (speed.gains.gain, speed.gains.integral_gain, speed.gains.torque_limit, speed.torque0)))
    if yaw is not None:
        values.update(zip(YAW_HOLD_PARAMETERS, (yaw.gains.gain, yaw.gains.integral_gain, yaw.heading_gain)))
        values.setdefault("torque_limit", yaw.gains.torque_limit)
    if follow is not None:
        values.update(zip(PATH_PARAMETERS, (follow.lookahead, follow.max_steer)))
    if inputs.traction is not None:
        traction = inputs.traction
        values.update(zip(TRACTION_PARAMETERS, (1.0, traction.slip_target, traction.rate, traction.gain)))
    out: dict[str, object] = {}
    for name, value in values.items():
        variable = unit_spec.mapping(name).variable
        if variable not in fmu.variables:
            problems.append(f"{DRIVER} ({fmu.path.name}): no parameter {variable!r}: the driver unit cannot"
                            f" {'play the schedules' if name == 'schedule' else 'close the loops the inputs ask for'}")
        out[variable] = value
    return out


def _offers_law(name: str, unit_spec, fmu: FmuFile, spec: SystemSpec, fmus: dict[str, FmuFile]) -> bool:
    """Whether wheel ``name`` and the chassis both have every port of the forces' law."""
    chassis = fmus.get(CHASSIS)
    return chassis is not None and all(
        unit_spec.mapping(p).variable in fmu.variables and spec.chassis.mapping(f"{name}.{p}").variable in chassis.variables
        for p in LAW_INPUTS)


def rover_system(spec: SystemSpec, inputs: DriveInputs, *, record_diagnostics: bool = True) -> RoverSystem:
    """The rover of ``spec`` driven by ``inputs`` as an engine system; raises
    :class:`ConfigurationError` listing every problem (FMUs closed again)."""
    if inputs.n_wheels != spec.n_wheels:
        raise ValueError(f"inputs for {inputs.n_wheels} wheels given to a {spec.n_wheels}-wheel system")
    problems: list[str] = []
    fmus = _open(spec, problems)
    try:
        result = _build(spec, inputs, fmus, problems, record_diagnostics)
    except BaseException:
        for f in {id(f): f for f in fmus.values()}.values():
            f.close()
        raise
    if problems:
        for f in {id(f): f for f in fmus.values()}.values():
            f.close()
        raise ConfigurationError(problems)
    return result


def _build(spec: SystemSpec, inputs: DriveInputs, fmus: dict[str, FmuFile], problems: list[str], record_diagnostics: bool) -> RoverSystem:
    ports: dict[str, dict[str, Port]] = {}
    units: list[Unit] = []
    skipped: dict[str, list[str]] = {}
    law_wheels: set[str] = set()  # the wheels that exchange the forces' law with the chassis
    for name in spec.unit_names():
        unit = _unit(name, spec, inputs, fmus, problems, record_diagnostics, skipped, law_wheels)
        if unit is not None:
            units.append(unit[0])
            ports[name] = unit[1]
    if CHASSIS in fmus:
        n_param = spec.chassis.mapping("n_wheels").variable
        if n_param not in fmus[CHASSIS].variables:
            problems.append(f"{CHASSIS} ({fmus[CHASSIS].path.name}): no parameter {n_param!r}:"
                            f" the chassis unit cannot be told it has {spec.n_wheels} wheels")
    if problems:
        return RoverSystem(System(units), {}, ports, skipped)
    connections, signals, bounds = _wiring(spec, inputs, ports, law_wheels)
    files = {f.path.resolve(): f for f in fmus.values()}
    return RoverSystem(System(units, connections, signals, bounds), files, ports, skipped)


def _unit(name: str, spec: SystemSpec, inputs: DriveInputs, fmus: dict[str, FmuFile], problems: list[str], record_diagnostics: bool,
          skipped: dict[str, list[str]], law_wheels: set[str]) -> tuple[Unit, dict[str, Port]] | None:
    """Unit ``name`` with its contract ports found through its port map and its parameters; None where it cannot be used."""
    unit_spec = spec.unit(name)
    contract = contract_ports(name)
    for key in unit_spec.port_map:
        if key not in contract:
            kind = name.rstrip("0123456789")
            problems.append(f"{name}: port map names {key!r}, which is not a port of the {kind} contract")
    fmu = fmus.get(name)
    if fmu is None:
        return None
    if name in NAMED_UNITS:
        capacity = wheel_capacity(name, unit_spec, fmu)
        if capacity < spec.n_wheels:
            problems.append(f"{name} ({fmu.path.name}): has ports for {capacity} wheels, the rover has {spec.n_wheels}")
            return None
    found: dict[str, Port] = {}
    for port_name, causality, required in PortNeeds.of(spec, inputs, diagnostics=record_diagnostics).wanted(name):
        mapping = unit_spec.mapping(port_name)
        if not required and mapping.variable not in fmu.variables:
            continue  # optional ports the unit lacks are skipped
        port = resolve_port(name, fmu, port_name, mapping, causality, contract[port_name].unit, problems)
        if port is not None:
            found[port_name] = port
    parameters: dict[str, object] = {}
    for contract_name, value in spec.contract_parameters(name).items():
        mapping = unit_spec.mapping(contract_name)
        var = fmu.variables.get(mapping.variable)
        if var is None or var.causality != "parameter":
            skipped.setdefault(name, []).append(contract_name)  # a third-party unit may not have every contract parameter
            continue
        port = resolve_port(name, fmu, contract_name, mapping, "parameter", contract[contract_name].unit, problems)
        if port is not None:
            found[contract_name] = port
            parameters[var.name] = port.raw(value) if var.is_real else value
    if name == DRIVER:
        parameters.update(_driver_parameters(spec, unit_spec, fmu, inputs, problems))
    if name.startswith("wheel"):
        parameters.update(_wheel_parameters(name, spec, inputs, fmus, problems, law_wheels))
    parameters.update(unit_spec.parameters)
    # a driver that announces its schedules' switches lets variable steps end on them
    next_event = unit_spec.mapping(NEXT_EVENT).variable if name == DRIVER else None
    return Unit(name, fmu.path, parameters, isolate=unit_spec.isolate, next_event=next_event if next_event in fmu.variables else None), found


def _wheel_parameters(name: str, spec: SystemSpec, inputs: DriveInputs, fmus: dict[str, FmuFile], problems: list[str],
                      law_wheels: set[str]) -> dict[str, object]:
    """A wheel's constant terrain height (no terrain unit) and whether it exchanges the forces' law (added to ``law_wheels``)."""
    unit_spec, fmu = spec.unit(name), fmus[name]
    parameters: dict[str, object] = {}
    if spec.terrain is None and unit_spec.mapping("terrain_z").variable in fmu.variables:
        terrain = inputs.terrain_z[int(name[5:]) - 1]
        if len(set(terrain.values)) > 1:
            problems.append(f"{name}: a terrain height that varies in time needs a terrain unit; give a constant")
        else:
            parameters[unit_spec.mapping("terrain_z").variable] = terrain.values[0]
    # the transient slip model is not stiff at rest (model §11): its forces are held as they were validated
    steady = not spec.rover.wheels[int(name[5:]) - 1].transient_slip
    if spec.force_law and steady and _offers_law(name, unit_spec, fmu, spec, fmus):
        law_wheels.add(name)
    coupling = unit_spec.mapping(LAW_COUPLING).variable
    if coupling in fmu.variables:
        parameters[coupling] = int(name in law_wheels)
    return parameters


def _wiring(spec: SystemSpec, inputs: DriveInputs, ports: dict[str, dict[str, Port]],
            law_wheels: set[str]) -> tuple[list[Connection], list[Signal], list[Bound]]:
    """Every connection, recorded signal and bound of the rover (the module docstring says which)."""
    chassis = ports[CHASSIS]
    connections: list[Connection] = []
    signals = [_signal(f"chassis.{p.contract}", CHASSIS, p) for p in chassis.values()
               if p.variable.causality == "output" and not p.contract.startswith("wheel")]
    bounds = [Bound(CHASSIS, chassis[f"wheel{i}.{h}"].variable.name, HUB_POSITION_BOUND if h == "hub_z" else HUB_SPEED_BOUND)
              for i in range(1, spec.n_wheels + 1) for h in HUB_OUTPUTS]
    for i in range(1, spec.n_wheels + 1):
        _wire_wheel(f"wheel{i}", spec, inputs, ports, f"wheel{i}" in law_wheels, connections, signals, bounds)
    if spec.terrain is not None:
        terrain = ports[TERRAIN]
        # The terrain is stateless and its outputs are predicted over the step where they are used;
        # it must see the pose of the communication point, or that prediction would count twice:
        # sampled, and left to the step control's judgement of those outputs.
        connections += [_connect(CHASSIS, chassis[p], TERRAIN, terrain[p], predictor="sample") for p in POSE]
        connections += [_connect(TERRAIN, terrain[g], CHASSIS, chassis[g]) for g in GRADE_INPUTS]
        signals += [_signal(f"terrain.{p}", TERRAIN, terrain[p]) for p in (*GRADE_INPUTS, "ground_z") if p in terrain]
    if spec.suspension is not None:
        # the controller commands from the speeds of the communication point, held over the step
        controller = ports[SUSPENSION]
        for i in range(1, spec.n_wheels + 1):
            name = f"wheel{i}"
            connections.append(_connect(CHASSIS, chassis[f"{name}.hub_vz"], SUSPENSION, controller[f"{name}.hub_vz"], predictor="hold"))
            connections.append(_connect(name, ports[name]["vz_unsprung"], SUSPENSION, controller[f"{name}.vz_unsprung"], predictor="hold"))
            connections.append(_connect(SUSPENSION, controller[f"{name}.damping"], name, ports[name]["damping"]))
            signals.append(_signal(f"{name}.damping", SUSPENSION, controller[f"{name}.damping"]))
            if spec.active_suspension is not None:
                connections.append(_connect(name, ports[name]["compression"], SUSPENSION, controller[f"{name}.compression"], predictor="hold"))
                connections.append(_connect(SUSPENSION, controller[f"{name}.actuator_command"], name, ports[name]["actuator_command"]))
                signals.append(_signal(f"{name}.actuator_command", SUSPENSION, controller[f"{name}.actuator_command"]))
        if spec.active_suspension is not None:
            connections += [_connect(CHASSIS, chassis[source], SUSPENSION, controller[target], predictor="hold")
                            for target, source in ACTIVE_BODY_INPUTS.items()]
            if spec.terrain is not None:
                connections += [_connect(TERRAIN, ports[TERRAIN][g], SUSPENSION, controller[g], predictor="hold") for g in GRADE_INPUTS]
    if spec.drivetrain is not None:
        _wire_drivetrain(spec, ports, connections, signals)
    # the driver extrapolates the rates to mid-step itself, and its continuous outputs are
    # predicted over the step where they are used (driver_fmu.fmu)
    connections += [_connect(CHASSIS, chassis[c], DRIVER, ports[DRIVER][c], predictor="hold") for c in inputs.closed_loop]
    signals += [_signal(f"driver.{p}", DRIVER, ports[DRIVER][p]) for p in PATH_OUTPUTS if p in ports[DRIVER]]
    return connections, signals, bounds


def _wire_wheel(name: str, spec: SystemSpec, inputs: DriveInputs, ports: dict[str, dict[str, Port]], law: bool,
                connections: list[Connection], signals: list[Signal], bounds: list[Bound]) -> None:
    """Wheel ``name``'s connections with the chassis, the driver and the terrain, and its signals and bounds."""
    chassis, wheel = ports[CHASSIS], ports[name]
    # a wheel that gives its forces' law predicts its hub velocity over the step itself (wheel_fmu.fmu)
    for hub in HUB_OUTPUTS:
        predictor = "self" if law and hub in LAW_PREDICTS else None
        connections.append(_connect(CHASSIS, chassis[f"{name}.{hub}"], name, wheel[hub], predictor=predictor))
    for force in FORCES:
        if not (law and force in LAW_REPLACES):
            connections.append(_connect(name, wheel[force], CHASSIS, chassis[f"{name}.{force}"]))
        bounds.append(Bound(name, wheel[force].variable.name, FORCE_BOUND))
    if law:
        connections += [_connect(name, wheel[p], CHASSIS, chassis[f"{name}.{p}"]) for p in LAW_INPUTS]
    driver_sources = ("drive_torque" if inputs.closes_torque else "torque", "drive_steer" if inputs.path is not None else "steer")
    motor = f"{MOTOR}{name[5:]}"
    for s, source in zip(DRIVER_SIGNALS, driver_sources):
        if s == "torque" and motor in ports:
            connections.append(_connect(DRIVER, ports[DRIVER][f"{name}.{source}"], motor, ports[motor]["torque_command"], predictor="hold"))
            connections.append(_connect(motor, ports[motor]["torque"], name, wheel[s], predictor=_EXTRAPOLATED))
            connections.append(_connect(name, wheel["omega"], motor, ports[motor]["omega"], predictor="hold"))
        else:
            connections.append(_connect(DRIVER, ports[DRIVER][f"{name}.{source}"], name, wheel[s]))
    if inputs.traction is not None:  # the cut integrates the slip of the communication point
        connections += [_connect(name, wheel[p], DRIVER, ports[DRIVER][f"{name}.{p}"], predictor="hold") for p in TRACTION_SIGNALS]
    if spec.terrain is not None:
        terrain = ports[TERRAIN]
        for g in GROUND_INPUTS + (tuple(f"ground.{f}" for f in SOIL_FIELDS) if spec.soil_map else ()):
            connections.append(_connect(TERRAIN, terrain[f"{name}.{g}"], name, wheel[g]))
        signals += [_signal(f"{name}.{p}", TERRAIN, terrain[f"{name}.{p}"]) for p in ("terrain_z", "rim_height") if f"{name}.{p}" in terrain]
    signals += [_signal(f"{name}.{p.contract}", name, p) for p in wheel.values()
                if p.variable.causality == "output" and p.contract not in LAW_INPUTS]
    signals += [_signal(f"{name}.{s}", name, wheel[s]) for s in DRIVER_SIGNALS]


def _wire_drivetrain(spec: SystemSpec, ports: dict[str, dict[str, Port]], connections: list[Connection], signals: list[Signal]) -> None:
    """The motors' connections with the battery, and the signals of both (the module docstring says which)."""
    battery = ports[BATTERY]
    for i in spec.motored():
        motor = f"{MOTOR}{i}"
        connections += [_connect(motor, ports[motor][p], BATTERY, battery[f"{motor}.{p}"], predictor="hold") for p in MOTOR_TO_BATTERY]
        connections.append(_connect(BATTERY, battery["torque_scale"], motor, ports[motor]["torque_scale"], predictor="hold"))
        signals += [_signal(f"{motor}.{p.contract}", motor, p) for p in ports[motor].values()
                    if p.variable.causality == "output" and not p.contract.startswith("demand.")]
    signals += [_signal(f"{BATTERY}.{p.contract}", BATTERY, p) for p in battery.values() if p.variable.causality == "output"]
