"""A scenario, in the rover's terms: what it asks of the rover, and how that maps onto the system.

:class:`Scenario` is built by keyword, by the scenario-file reader
(:mod:`orchestrator.apps.scenario`) or in code; its methods give the rover
(:meth:`~Scenario.rover`), its driver inputs with the holds' gains, the
system with its units and the damping law's defaults (:meth:`~Scenario.system`),
the events, and the engine's run settings. Where the file leaves the step
control to the scenario's kind, :func:`settle_step_control` chooses it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from chassis_fmu.dynamics import wheel_label
from chassis_fmu.ports import DEFAULT_SEATS
from driver_fmu.holds import DEFAULT_TORQUE_LIMIT, DEFAULT_YAW_BANDWIDTH, speed_hold_gains, yaw_rate_gains
from driver_fmu.path import Path as DriverPath
from driver_fmu.ports import DEFAULT_HEADING_GAIN, DEFAULT_LOOKAHEAD, DEFAULT_MAX_STEER
from driver_fmu.steering import TORQUE_STEERED, torque_sides, wheel_angles, yaw_moment_arms
from driver_fmu.traction import TractionControl
from drivetrain_fmu.battery import Battery
from drivetrain_fmu.motor import Motor
from suspension_fmu.active import ACTIVE_LAWS, ActiveLaw
from suspension_fmu.laws import DampingLaw
from terrain_fmu.ground import GroundPlane, ground
from terrain_fmu.surface import Terrain
from wheel_fmu.soil import Soil
from wheel_fmu.wong_reece import WongReece

from ..cosim import AdaptiveSteps, RunSettings
from .inputs import DriveInputs, PathFollowing, Schedule, SpeedHold, YawRateHold
from .spec import MOTOR, Drivetrain, PortMapping, SystemSpec, UnitSpec
from .static import climb_torque, holding_torque
from .topology import ParameterChange
from .vehicle import Rover

DAMPING_KEYS = ("c_min", "c_max", "c_sky", "c_ground", "alpha")  # [suspension]'s settings of the dampers' laws
ACTIVE_SETTINGS = ("sky_damping_ratio", "damper_relief", "levelling_bandwidth", "levelling_gain")

CRAB_MAX_STEER_DEG = 89.0  # the path follower's largest command for crab steering
WONG_REECE_KEYS = ("wong_reece_c1", "wong_reece_c2", "wong_reece_rebound")


class ScenarioError(ValueError):
    """A scenario that cannot be run: ``file: key: what was expected``."""

    def __init__(self, file: Path | str, key: str, expected: str) -> None:
        self.file, self.key, self.expected = str(file), key, expected
        super().__init__(f"{file}: {key}: {expected}" if key else f"{file}: {expected}")



@dataclass(frozen=True)
class MotorFailure:
    """The motor of one wheel fails at ``time`` [s]: its torque is zero from then on, and with
    ``locked`` the wheel is held still (a seized motor or gear) instead of turning freely."""

    time: float
    wheel: int | str  # as given: a number or a position label (``rear-left``)
    wheel_index: int  # 1-based
    locked: bool = False

    def as_dict(self) -> dict[str, Any]:
        return {"time": self.time, "motor_failure": self.wheel, "wheel_index": self.wheel_index, "mode": "locked" if self.locked else "free"}


@dataclass(frozen=True)
class ParameterSetting:
    """A unit's tunable parameter set to ``value`` (SI) at ``time`` [s]."""

    time: float
    unit: int | str  # as given: "chassis", a wheel number or a position label
    unit_name: str  # the unit's name in the system: chassis, wheel<i>
    parameter: str
    value: float

    def as_dict(self) -> dict[str, Any]:
        return {"time": self.time, "unit": self.unit, "unit_name": self.unit_name, "parameter": self.parameter, "value": self.value}


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """What a scenario asks of the rover, with its defaults filled in: built by keyword (the reader of
    scenario files, :mod:`orchestrator.apps.scenario`, or code), mapped here onto the rover's system,
    its driver inputs, its events and its run settings. Times in s, speeds in m/s, angles in rad."""

    file: Path
    name: str
    description: str
    kind: str
    n_wheels: int
    duration: float = 0.0
    step_size: float = 0.005
    output_interval: float | None = None
    coupling: str = "gauss-seidel"
    extrapolation: str = "linear"
    initial_speed: float = 0.0
    drive: str = "AWD"
    steering: str = "front"
    chassis_overrides: dict[str, float] = field(default_factory=dict)
    wheel_overrides: dict[str, float] = field(default_factory=dict)
    soil_overrides: dict[str, float] = field(default_factory=dict)
    per_wheel: dict[int | str, dict[str, float]] = field(default_factory=dict)
    units: dict[str, dict[str, Any]] = field(default_factory=dict)
    torque: Schedule = field(default_factory=Schedule)
    torque_unit: str = "T_min"
    steer: Schedule = field(default_factory=Schedule)
    events: tuple[MotorFailure | ParameterSetting, ...] = ()
    record: tuple[str, ...] | None = None
    record_format: str = "csv"
    static_wheels: tuple[int, ...] = (4, 6, 8)
    terrain: Terrain | None = None
    terrain_summary: dict[str, Any] = field(default_factory=dict)
    speed: Schedule | None = None  # speed-hold target [m/s]
    driver: dict[str, float] = field(default_factory=dict)  # [driver]: the holds', the path follower's and the traction control's settings
    yaw_rate: Schedule | None = None  # yaw-rate hold target [rad/s]
    path: DriverPath | None = None
    lookahead: float = DEFAULT_LOOKAHEAD  # [m]
    suspension: dict[str, Any] | None = None  # [suspension]: the law and the settings given (the rest default per wheel)
    drivetrain: dict[str, dict[str, float]] | None = None  # [drivetrain]: the motor's and the battery's fields given; None: none
    seats: tuple[tuple[float, float, float], ...] = DEFAULT_SEATS[:2]  # crew seats (x, y, z) [m] from the CoG
    ride_start: float = 0.0  # [s] ride comfort evaluated from then on
    checkpoint_interval: float | None = None  # [s] of simulated time between two checkpoints; None: none
    step_control: AdaptiveSteps | None = None  # error-controlled steps from step_size on; None: fixed steps of step_size
    step_control_chosen: bool = False  # the scenario's kind chose it ([run] step_control not given; see settle_step_control)

    def as_dict(self) -> dict[str, Any]:
        """The scenario as run (JSON-able), for the run's summary."""
        return {
            "file": str(self.file), "name": self.name, "description": self.description, "kind": self.kind,
            "n_wheels": self.n_wheels, "duration": self.duration, "step_size": self.step_size,
            "output_interval": self.output_interval, "coupling": self.coupling, "extrapolation": self.extrapolation,
            "checkpoint_interval": self.checkpoint_interval,
            "step_control": "fixed" if self.step_control is None else {"adaptive": asdict(self.step_control)},
            "step_control_chosen": self.step_control_chosen,
            "initial_speed": self.initial_speed, "drive": self.drive, "steering": self.steering,
            "chassis": self.chassis_overrides, "wheels": self.wheel_overrides, "soil": self.soil_overrides,
            "wheel": {str(k): v for k, v in self.per_wheel.items()}, "units": self.units,
            "torque": {"unit": self.torque_unit, "times": list(self.torque.times), "values": list(self.torque.values),
                       "interpolation": self.torque.interpolation},
            "steer": {"times": list(self.steer.times), "values_deg": [math.degrees(v) for v in self.steer.values],
                      "interpolation": self.steer.interpolation},
            "events": [e.as_dict() for e in self.events], "record": list(self.record) if self.record else None, "record_format": self.record_format,
            "static_wheels": list(self.static_wheels), "terrain": self.terrain_summary,
            "speed": None if self.speed is None else {"times": list(self.speed.times), "values_kmh": [v * 3.6 for v in self.speed.values],
                                                      "interpolation": self.speed.interpolation},
            "driver": self.driver,
            "yaw_rate": None if self.yaw_rate is None else {"times": list(self.yaw_rate.times),
                                                            "values_deg_s": [math.degrees(v) for v in self.yaw_rate.values],
                                                            "interpolation": self.yaw_rate.interpolation},
            "path": None if self.path is None else {"points": [list(p) for p in self.path.points], "lookahead": self.lookahead},
            "suspension": self.suspension, "drivetrain": self.drivetrain, "seats": [list(s) for s in self.seats], "ride_start": self.ride_start,
        }

    # --- mapping onto the system API ---------------------------------------

    def wheel_index(self, ref: int | str, key: str) -> int:
        """1-based index of a wheel given by number or position label (``rear-left``)."""
        labels = {wheel_label(i, self.n_wheels): i for i in range(1, self.n_wheels + 1)}
        if isinstance(ref, int) and not isinstance(ref, bool):
            if 1 <= ref <= self.n_wheels:
                return ref
            raise ScenarioError(self.file, key, f"expected a wheel number 1..{self.n_wheels}, got {ref}")
        if isinstance(ref, str):
            if ref in labels:
                return labels[ref]
            if ref.isdigit() and 1 <= int(ref) <= self.n_wheels:
                return int(ref)
        raise ScenarioError(self.file, key, f"expected a wheel number 1..{self.n_wheels} or one of {', '.join(labels)}, got {ref!r}")

    def rover(self) -> Rover:
        soil = Soil()
        soil = replace(soil, **soil_si(self.soil_overrides))
        per_wheel = {}
        for ref, values in self.per_wheel.items():
            index = self.wheel_index(ref, f"wheel.{ref}")
            values = dict(values)
            unit_soil = soil_si({k[5:]: values.pop(k) for k in list(values) if k.startswith("soil.")})
            if unit_soil:
                values["soil"] = replace(soil, **unit_soil)
            per_wheel[index] = _wong_reece(values)
        try:
            rover = Rover.default(self.n_wheels, soil=soil, chassis=self.chassis_overrides, wheels=_wong_reece(self.wheel_overrides),
                                  wheel=per_wheel)
        except (TypeError, ValueError) as exc:
            raise ScenarioError(self.file, "vehicle", str(exc)) from None
        if self.suspension is not None and self.suspension["law"] in ACTIVE_LAWS:
            # an active law with no actuator given: one that holds the spring anywhere in its travel (model §14)
            rover = replace(rover, wheels=tuple(w if w.actuator.fitted else replace(w, actuator_force_max=w.suspension_stiffness * w.bump_travel)
                                                for w in rover.wheels))
        drivetrain = self.drivetrain_spec()
        if drivetrain is None:
            return rover
        # the rotor turns G times the wheel: its inertia counts G^2 times in the wheel's spin
        rotor = drivetrain.motor.rotor_inertia * drivetrain.motor.gear_ratio ** 2
        wheels = tuple(replace(w, spin_inertia=w.spin_inertia + rotor) if i in drivetrain.motored else w
                       for i, w in enumerate(rover.wheels, start=1))
        return replace(rover, wheels=wheels)

    def drivetrain_spec(self) -> Drivetrain | None:
        """The ``[drivetrain]``: a motor on every driven wheel, and the battery (None without the section)."""
        if self.drivetrain is None:
            return None
        return Drivetrain(Motor(**self.drivetrain.get("motor", {})), Battery(**self.drivetrain.get("battery", {})), self.driven_wheels())

    def driven_wheels(self) -> tuple[int, ...]:
        n = self.n_wheels
        return {"AWD": tuple(range(1, n + 1)), "FWD": (1, 2), "RWD": (n - 1, n)}[self.drive]

    def inputs(self, rover: Rover) -> DriveInputs:
        n = self.n_wheels
        torque = self.torque.scaled(rover.minimum_torque()) if self.torque_unit == "T_min" else self.torque
        zero = Schedule.constant(0.0)
        driven = self.driven_wheels()
        torques = [torque if i in driven else zero for i in range(1, n + 1)]
        shares = [Schedule.constant(1.0) if i in driven else zero for i in range(1, n + 1)]
        for failure in self.motor_failures():
            index = failure.wheel_index
            torques[index - 1] = _cut_at(torques[index - 1], failure.time)
            shares[index - 1] = _cut_at(shares[index - 1], failure.time)
        signs = torque_sides(rover.positions())
        sides = [Schedule.constant(sign) if i in driven else zero for i, sign in enumerate(signs, start=1)]
        for failure in self.motor_failures():
            sides[failure.wheel_index - 1] = _cut_at(sides[failure.wheel_index - 1], failure.time)
        if self.steering == "point_turn":  # a positive torque turns left: the right side forward, the left side back
            torques = [t.scaled(sign) for t, sign in zip(torques, signs)]
        front, rear = (1, 2), (n - 1, n)
        steers = []
        if self.steering in ("front", "double", "none"):
            for i in range(1, n + 1):
                if self.steering != "none" and i in front:
                    steers.append(self.steer)
                elif self.steering == "double" and i in rear:
                    steers.append(self.steer.scaled(-1.0))
                else:
                    steers.append(zero)
        else:
            # each breakpoint's command through the geometry (between the points of a linear schedule the angles are interpolated)
            angles = [wheel_angles(self.steering, v, rover.positions()) for v in self.steer.values]
            steers = [Schedule(self.steer.times, tuple(a[i] for a in angles), self.steer.interpolation) for i in range(n)]
        traction = (TractionControl(*(self.driver[k] for k in ("slip_target", "traction_control_rate", "traction_control_gain")))
                    if self.driver.get("traction_control") else None)
        return DriveInputs(tuple(torques), tuple(steers), speed_hold=self._speed_hold(rover, tuple(shares)),
                           yaw_hold=self._yaw_hold(rover, tuple(sides)), path=self._path_following(), traction=traction)

    def _yaw_hold(self, rover: Rover, sides: tuple[Schedule, ...]) -> YawRateHold | None:
        """The yaw-rate hold of ``[inputs.yaw_rate]`` or of a skid-steered path."""
        if self.yaw_rate is None and not (self.path is not None and self.steering == "skid"):
            return None
        arms = yaw_moment_arms(self.steering, rover.positions())
        arms = [arms[i - 1] for i in self.driven_wheels()]
        settings = self.driver
        gains = yaw_rate_gains(rover.chassis.I_zz, rover.wheels[0].wheel_radius, arms, bandwidth=settings.get("yaw_bandwidth", DEFAULT_YAW_BANDWIDTH),
                               torque_limit=settings.get("torque_limit", DEFAULT_TORQUE_LIMIT))
        gains = replace(gains, gain=settings.get("yaw_rate_gain", gains.gain),
                        integral_gain=settings.get("yaw_rate_integral_gain", gains.integral_gain))
        return YawRateHold(self.yaw_rate, gains, sides, settings.get("heading_gain", DEFAULT_HEADING_GAIN))

    def _path_following(self) -> PathFollowing | None:
        if self.path is None:
            return None
        # a crab-steered rover's wheels point where it goes: up to square to its heading
        default = math.radians(CRAB_MAX_STEER_DEG) if self.steering == "crab" else DEFAULT_MAX_STEER
        max_steer = math.radians(self.driver["max_steer_deg"]) if "max_steer_deg" in self.driver else default
        return PathFollowing(self.path, self.steering, self.lookahead, max_steer)

    def _speed_hold(self, rover: Rover, shares: tuple[Schedule, ...]) -> SpeedHold | None:
        """The speed hold of ``[inputs.speed]``; its integral starts at the steady torque of the
        grade under the start pose (the throttle a driver would hold), per driven wheel."""
        if self.speed is None:
            return None
        driven = len(self.driven_wheels())
        settings = self.driver
        gains = speed_hold_gains(rover.chassis.planar_mass, rover.wheels[0].wheel_radius, driven,
                                 bandwidth=settings.get("speed_bandwidth", 0.5), torque_limit=settings.get("torque_limit", DEFAULT_TORQUE_LIMIT))
        gains = replace(gains, gain=settings.get("speed_gain", gains.gain), integral_gain=settings.get("speed_integral_gain", gains.integral_gain))
        grade = 0.0
        if self.terrain is not None:
            start = ground(self.terrain, GroundPlane(rover.positions()), 0.0, 0.0, 0.0, rover.wheels[0].wheel_radius, rover.chassis.gravity)
            grade = -start.grade_pitch
        if self.initial_speed != 0.0:
            torque0 = climb_torque(rover, grade, driven=driven) * math.copysign(1.0, self.initial_speed)
        else:
            torque0 = holding_torque(rover, grade, driven=driven)
        return SpeedHold(self.speed, gains, shares, min(max(torque0, -gains.torque_limit), gains.torque_limit), self.steering == "crab")

    def motor_failures(self) -> list[MotorFailure]:
        return [e for e in self.events if isinstance(e, MotorFailure)]

    def parameter_events(self) -> list[ParameterChange]:
        """The parameter settings, a locked wheel's ``spin_locked``, and with a drivetrain each failed motor's
        ``failed`` (its losses stop too)."""
        changes = [ParameterChange(e.time, e.unit_name, e.parameter, e.value) for e in self.events if isinstance(e, ParameterSetting)]
        changes += [ParameterChange(f.time, f"wheel{f.wheel_index}", "spin_locked", 1) for f in self.motor_failures() if f.locked]
        if self.drivetrain is not None:
            changes += [ParameterChange(f.time, f"{MOTOR}{f.wheel_index}", "failed", 1) for f in self.motor_failures()
                        if f.wheel_index in self.driven_wheels()]
        return changes

    def run_settings(self, **overrides) -> RunSettings:
        """The engine's settings of this scenario's run (:class:`~orchestrator.cosim.RunSettings`), with ``overrides``."""
        settings = RunSettings(stop_time=self.duration, step_size=self.step_size, output_interval=self.output_interval,
                               algorithm=self.coupling, predictor=self.extrapolation, record=self.record,
                               checkpoint_interval=self.checkpoint_interval, step_control=self.step_control)
        return settings.replace(**overrides)

    def system(self, fmu_dir: Path | None = None) -> SystemSpec:
        rover = self.rover()
        specs = {}
        for unit_name, unit in self.units.items():
            fmu = unit.get("fmu")
            specs[unit_name] = UnitSpec(
                fmu=None if fmu in (None, "default") else Path(fmu),
                port_map={k: (PortMapping(**v) if isinstance(v, dict) else v) for k, v in unit.get("port_map", {}).items()},
                parameters=dict(unit.get("parameters", {})),
                isolate=unit.get("isolate", False),
            )
        wheels = tuple(specs.get(f"wheel{i}", UnitSpec()) for i in range(1, self.n_wheels + 1))
        motors = {int(name[len(MOTOR):]): unit for name, unit in specs.items() if name.startswith(MOTOR)}
        return SystemSpec(rover, chassis=specs.get("chassis", UnitSpec()), wheels=wheels, terrain=self.terrain,
                          terrain_unit=specs.get("terrain", UnitSpec()), initial_speed=self.initial_speed, fmu_dir=fmu_dir,
                          suspension=self.damping_law(rover), active_suspension=self.active_law(rover),
                          suspension_unit=specs.get("suspension", UnitSpec()), seats=self.seats,
                          drivetrain=self.drivetrain_spec(), motor_units=motors, battery_unit=specs.get("battery", UnitSpec()))

    @property
    def settling_time(self) -> float | None:
        """[s] from which a run with a suspension controller counts the cabin's tilt (``[suspension] settling_time``,
        default the ride's start); None without one."""
        if self.suspension is None:
            return None
        return self.suspension.get("settling_time", self.ride_start)

    def damping_law(self, rover: Rover) -> DampingLaw | None:
        """The ``[suspension]`` law, its defaults from wheel 1's suspension (model §9, docs/ride.md):
        c_min = 0.2 c_s, c_max = 2 c_s, c_sky = 2 sqrt(k_s m_s,wheel) (the body mode critically damped),
        c_ground = 2 sqrt((k_s + k_t) m_u) (the wheel-hop mode critically damped), alpha = 0.5."""
        if self.suspension is None:
            return None
        w = rover.wheels[0]
        defaults = {"c_min": 0.2 * w.suspension_damping, "c_max": 2.0 * w.suspension_damping,
                    "c_sky": 2.0 * math.sqrt(w.suspension_stiffness * w.sprung_load / w.gravity),
                    "c_ground": 2.0 * math.sqrt((w.suspension_stiffness + w.radial_stiffness) * w.unsprung_mass), "alpha": 0.5}
        settings = {**defaults, **{k: v for k, v in self.suspension.items() if k in DAMPING_KEYS}}
        law = self.suspension["law"]
        try:
            return DampingLaw("passive" if law in ACTIVE_LAWS else law, **settings)
        except ValueError as exc:
            raise ScenarioError(self.file, "suspension", str(exc)) from None

    def active_law(self, rover: Rover) -> ActiveLaw | None:
        """The ``[suspension]`` active law (model §14), its limits those of the wheels' actuators and travel; None
        with a passive or semi-active law."""
        if self.suspension is None or self.suspension["law"] not in ACTIVE_LAWS:
            return None
        settings = {k: v for k, v in self.suspension.items() if k in ACTIVE_SETTINGS}
        settings.update({k[:-4]: math.radians(v) for k, v in self.suspension.items() if k in ("target_pitch_deg", "target_roll_deg")})
        return ActiveLaw(self.suspension["law"], force_max=min(w.actuator_force_max for w in rover.wheels),
                         bump_travel=min(w.bump_travel for w in rover.wheels), rebound_travel=min(w.rebound_travel for w in rover.wheels),
                         **settings)


def _cut_at(schedule: Schedule, t: float) -> Schedule:
    """``schedule`` until ``t``, zero from ``t`` on (a motor that fails at ``t``)."""
    times = [x for x in schedule.times if x < t]
    values = [v for x, v in zip(schedule.times, schedule.values) if x < t]
    if schedule.interpolation == "linear" and times:
        times.append(t)
        values.append(schedule(t))
        times.append(t)
        values.append(0.0)
        return Schedule(tuple(times), tuple(values), "linear")
    return Schedule((*times, t) if times else (t,), (*values, 0.0) if times else (0.0,), "hold")


def soil_si(values: Mapping[str, float]) -> dict[str, float]:
    """Soil keys as the wheel unit's names in SI: friction_angle_deg becomes friction_angle [rad]."""
    out = dict(values)
    if "friction_angle_deg" in out:
        out["friction_angle"] = math.radians(out.pop("friction_angle_deg"))
    return out



def _wong_reece(values: dict[str, Any]) -> dict[str, Any]:
    """``values`` with its ``wong_reece_*`` keys gathered into the unit's WongReece parameters."""
    out = {k: v for k, v in values.items() if k not in WONG_REECE_KEYS}
    given = {k[len("wong_reece_"):]: v for k, v in values.items() if k in WONG_REECE_KEYS}
    if given:
        out["wong_reece"] = WongReece(**given)
    return out


def adaptive_validated(scenario: Scenario) -> bool:
    """Whether adaptive steps were validated for runs like ``scenario``: the thesis maneuvers' kind
    (benchmarks/step_size_table.py) and the grades' (benchmarks/scenario_table.py) — level ground or
    inclined planes of one soil; an open-loop driver or a speed hold; the default units with the thesis
    soil model and the steady slip model (no slip sinkage, no grousers), no suspension controller, no
    drivetrain. Elsewhere benchmarks/scenario_table.py found them less accurate than fixed steps or slower
    (docs/coupling.md)."""
    wheels = [scenario.wheel_overrides, *scenario.per_wheel.values()]
    return ((scenario.terrain is None or scenario.terrain.is_planar) and scenario.drivetrain is None and scenario.yaw_rate is None
            and scenario.path is None
            and scenario.suspension is None and not scenario.units and scenario.steering not in TORQUE_STEERED
            and not any(w.get("transient_slip") or w.get("grouser_height") for w in wheels)
            and all(w.get("soil_model", "thesis") == "thesis" and w.get("slip_sinkage", "none") == "none" for w in wheels))


def settle_step_control(scenario: Scenario) -> Scenario:
    """Where the file left the step control to the scenario's kind: adaptive steps where they were
    validated (:func:`adaptive_validated`) and fit the run, fixed steps elsewhere; then the checkpoint
    interval checked against the grid of the steps chosen."""
    control = scenario.step_control
    if scenario.step_control_chosen and control is not None:
        fits = control.min_step <= scenario.step_size <= control.max_step and whole_steps(scenario.duration, control.min_step)
        if not (fits and adaptive_validated(scenario)):
            scenario = replace(scenario, step_control=None)
    interval = scenario.checkpoint_interval
    grid, what = (scenario.step_size, "step") if scenario.step_control is None else (scenario.step_control.min_step, "min_step")
    if interval is not None and not whole_steps(interval, grid):
        raise ScenarioError(scenario.file, "run.checkpoint_interval", f"expected a multiple of the {what} ({grid} s), got {interval}")
    return scenario


def whole_steps(interval: float, step: float) -> bool:
    steps = interval / step
    return abs(steps - round(steps)) <= 1e-9 * max(1.0, steps) and round(steps) >= 1


def with_checkpoints(scenario: Scenario, interval: float) -> Scenario:
    """``scenario`` writing a checkpoint every ``interval`` [s] of simulated time (``--checkpoint-every``)."""
    grid, what = (scenario.step_size, "step") if scenario.step_control is None else (scenario.step_control.min_step, "min_step")
    if not (math.isfinite(interval) and interval > 0 and whole_steps(interval, grid)):
        raise ScenarioError(scenario.file, "--checkpoint-every", f"expected a positive multiple of the {what} ({grid} s), got {interval}")
    if scenario.record_format != "csv":
        raise ScenarioError(scenario.file, "--checkpoint-every", "a run with checkpoints records as 'csv' ([record] format): "
                            "a parquet file is unreadable until it is closed")
    return replace(scenario, checkpoint_interval=interval)


