"""Scenario files: a maneuver (or the static table) as TOML, mapped onto the system API.

Every key is checked: unknown keys, wrong types, missing fields and
impossible values raise :class:`ScenarioError`, whose message is one line
naming the file, the key path and what was expected. The format is documented
in the README with a complete example; ``scenarios/`` holds the thesis' maneuvers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from chassis_fmu.dynamics import wheel_label
from chassis_fmu.ports import DEFAULT_SEATS, MAX_SEATS
from driver_fmu.holds import DEFAULT_TORQUE_LIMIT, DEFAULT_YAW_BANDWIDTH, speed_hold_gains, yaw_rate_gains
from driver_fmu.path import Path as DriverPath
from driver_fmu.ports import DEFAULT_HEADING_GAIN, DEFAULT_LOOKAHEAD, DEFAULT_MAX_STEER
from driver_fmu.steering import GEOMETRIES, TORQUE_STEERED, torque_sides, wheel_angles, yaw_moment_arms
from suspension_fmu.laws import LAWS, DampingLaw
from terrain_fmu.ground import GroundPlane, ground
from terrain_fmu.surface import Terrain
from wheel_fmu.soil import Soil
from wheel_fmu.unit import SOIL_MODELS
from wheel_fmu.wong_reece import WongReece

from ..cosim import AdaptiveSteps
from ..rover.inputs import DriveInputs, PathFollowing, Schedule, SpeedHold, YawRateHold
from ..rover.run import COUPLINGS, EXTRAPOLATIONS, STEP_CONTROL
from ..rover.spec import PortMapping, SystemSpec, UnitSpec
from ..rover.static import climb_torque, holding_torque
from ..rover.topology import ParameterChange
from ..rover.vehicle import Rover
from .path_section import read_path
from .tables import ScenarioError, Table, read_toml
from .terrain_section import read_terrain

__all__ = ["Scenario", "ScenarioError", "load_scenario", "read_toml", "scenario_from_data"]

KINDS = ("maneuver", "static")
DRIVES = ("AWD", "FWD", "RWD")
STEERINGS = (*GEOMETRIES, "none")
TORQUE_UNITS = ("T_min", "N.m")
RECORD_FORMATS = ("csv", "parquet")
SLIP_MODELS = ("steady", "transient")
KMH = 1.0 / 3.6
CRAB_MAX_STEER_DEG = 89.0  # the path follower's largest command for crab steering

_CHASSIS_KEYS = {"sprung_mass", "unsprung_mass", "body_length", "body_radius", "I_xx", "I_yy", "I_zz", "x_front", "x_rear",
                 "half_track_left", "half_track_right", "roll_arm", "pitch_arm", "gravity"}
_WHEEL_KEYS = {"natural_frequency", "damping_ratio", "wheel_radius", "wheel_width", "spin_inertia", "suspension_stiffness",
               "suspension_damping", "radial_stiffness", "sprung_load", "v_eps", "max_substep", "spin_tolerance"}
_WONG_REECE_KEYS = ("wong_reece_c1", "wong_reece_c2", "wong_reece_rebound")
_SOIL_KEYS = {"n", "k_c", "k_phi", "cohesion", "friction_angle", "friction_angle_deg", "unit_weight", "shear_modulus", "K_c", "K_gamma"}
_SIGNED = {"roll_arm", "pitch_arm"}
_POSITIVE = {"sprung_mass", "unsprung_mass", "body_length", "body_radius", "I_xx", "I_yy", "I_zz", "wheel_radius", "wheel_width",
             "spin_inertia", "natural_frequency", "radial_stiffness", "sprung_load", "v_eps", "spin_tolerance", "gravity",
             "k_phi", "unit_weight", "shear_modulus"}


@dataclass(frozen=True)
class Scenario:
    """A scenario as read from its file, with its defaults filled in."""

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
    events: tuple[dict[str, Any], ...] = ()
    record: tuple[str, ...] | None = None
    record_format: str = "csv"
    static_wheels: tuple[int, ...] = (4, 6, 8)
    terrain: Terrain | None = None
    terrain_summary: dict[str, Any] = field(default_factory=dict)
    speed: Schedule | None = None  # speed-hold target [m/s]
    driver: dict[str, float] = field(default_factory=dict)  # the holds' and the path follower's settings of [driver]
    yaw_rate: Schedule | None = None  # yaw-rate hold target [rad/s]
    path: DriverPath | None = None
    lookahead: float = DEFAULT_LOOKAHEAD  # [m]
    suspension: dict[str, Any] | None = None  # [suspension]: the law and the settings given (the rest default per wheel)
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
            "events": list(self.events), "record": list(self.record) if self.record else None, "record_format": self.record_format,
            "static_wheels": list(self.static_wheels), "terrain": self.terrain_summary,
            "speed": None if self.speed is None else {"times": list(self.speed.times), "values_kmh": [v * 3.6 for v in self.speed.values],
                                                      "interpolation": self.speed.interpolation},
            "driver": self.driver,
            "yaw_rate": None if self.yaw_rate is None else {"times": list(self.yaw_rate.times),
                                                            "values_deg_s": [math.degrees(v) for v in self.yaw_rate.values],
                                                            "interpolation": self.yaw_rate.interpolation},
            "path": None if self.path is None else {"points": [list(p) for p in self.path.points], "lookahead": self.lookahead},
            "suspension": self.suspension, "seats": [list(s) for s in self.seats], "ride_start": self.ride_start,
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
        soil = replace(soil, **_soil_si(self.soil_overrides))
        per_wheel = {}
        for ref, values in self.per_wheel.items():
            index = self.wheel_index(ref, f"wheel.{ref}")
            values = dict(values)
            unit_soil = _soil_si({k[5:]: values.pop(k) for k in list(values) if k.startswith("soil.")})
            if unit_soil:
                values["soil"] = replace(soil, **unit_soil)
            per_wheel[index] = _wong_reece(values)
        try:
            return Rover.default(self.n_wheels, soil=soil, chassis=self.chassis_overrides, wheels=_wong_reece(self.wheel_overrides),
                                 wheel=per_wheel)
        except (TypeError, ValueError) as exc:
            raise ScenarioError(self.file, "vehicle", str(exc)) from None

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
        for ev in self.events:
            if "motor_failure" in ev:
                index = ev["wheel_index"]
                torques[index - 1] = _cut_at(torques[index - 1], ev["time"])
                shares[index - 1] = _cut_at(shares[index - 1], ev["time"])
        signs = torque_sides(rover.positions())
        sides = [Schedule.constant(sign) if i in driven else zero for i, sign in enumerate(signs, start=1)]
        for ev in self.events:
            if "motor_failure" in ev:
                index = ev["wheel_index"]
                sides[index - 1] = _cut_at(sides[index - 1], ev["time"])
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
        return DriveInputs(tuple(torques), tuple(steers), speed_hold=self._speed_hold(rover, tuple(shares)),
                           yaw_hold=self._yaw_hold(rover, tuple(sides)), path=self._path_following())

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

    def parameter_events(self) -> list[ParameterChange]:
        return [ParameterChange(ev["time"], ev["unit_name"], ev["parameter"], ev["value"]) for ev in self.events if "parameter" in ev]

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
        return SystemSpec(rover, chassis=specs.get("chassis", UnitSpec()), wheels=wheels, terrain=self.terrain,
                          terrain_unit=specs.get("terrain", UnitSpec()), initial_speed=self.initial_speed, fmu_dir=fmu_dir,
                          suspension=self.damping_law(rover), suspension_unit=specs.get("suspension", UnitSpec()), seats=self.seats)

    def damping_law(self, rover: Rover) -> DampingLaw | None:
        """The ``[suspension]`` law, its defaults from wheel 1's suspension (SPEC §9, docs/ride.md):
        c_min = 0.2 c_s, c_max = 2 c_s, c_sky = 2 sqrt(k_s m_s,wheel) (the body mode critically damped),
        c_ground = 2 sqrt((k_s + k_t) m_u) (the wheel-hop mode critically damped), alpha = 0.5."""
        if self.suspension is None:
            return None
        w = rover.wheels[0]
        defaults = {"c_min": 0.2 * w.suspension_damping, "c_max": 2.0 * w.suspension_damping,
                    "c_sky": 2.0 * math.sqrt(w.suspension_stiffness * w.sprung_load / w.gravity),
                    "c_ground": 2.0 * math.sqrt((w.suspension_stiffness + w.radial_stiffness) * w.unsprung_mass), "alpha": 0.5}
        settings = {**defaults, **{k: v for k, v in self.suspension.items() if k != "law"}}
        try:
            return DampingLaw(self.suspension["law"], **settings)
        except ValueError as exc:
            raise ScenarioError(self.file, "suspension", str(exc)) from None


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


def _schedule(table: Table, values_key: str, *, degrees: bool = False) -> Schedule:
    times = table.numbers("times")
    values = table.numbers(values_key)
    interpolation = table.string("interpolation", "hold", choices=("hold", "linear"))
    if len(times) != len(values):
        raise table.error(values_key, f"expected as many values as times ({len(times)}), got {len(values)}")
    for i, (a, b) in enumerate(zip(times, times[1:]), start=1):
        if b < a:
            raise ScenarioError(table.file, f"{table.key('times')}[{i}]", f"expected times in increasing order, got {b} after {a}")
    if times[0] < 0:
        raise ScenarioError(table.file, f"{table.key('times')}[0]", f"expected a time >= 0, got {times[0]}")
    if degrees:
        for i, v in enumerate(values):
            if abs(v) >= 90.0:
                raise ScenarioError(table.file, f"{table.key(values_key)}[{i}]", f"expected a steering angle within +-90 deg, got {v}")
        values = [math.radians(v) for v in values]
    table.done()
    return Schedule(tuple(times), tuple(values), interpolation)


def _target_schedule(table: Table, what: str, unit_key: str, unit: str, factor: float, si_unit: str, limit: float) -> Schedule:
    """A target schedule given as ``unit_key`` (in ``unit``, ``factor`` times SI) or ``values`` (SI),
    within +-``limit`` of ``unit_key``'s unit; returned in SI."""
    if table.has("values") == table.has(unit_key):
        raise table.error(unit_key, f"expected the target {what}s as {unit_key} [{unit}] or as values [{si_unit}] (one of them)")
    key = unit_key if table.has(unit_key) else "values"
    schedule = _schedule(table, key)
    bound = limit if key == unit_key else limit * factor
    for i, v in enumerate(schedule.values):
        if abs(v) > bound:
            raise ScenarioError(table.file, f"{table.key(key)}[{i}]", f"expected a {what} within +-{bound:g}, got {v:g}")
    return schedule.scaled(factor) if key == unit_key else schedule


def _speed_schedule(table: Table) -> Schedule:
    """``[inputs.speed]``: the target speed, as ``values_kmh`` or ``values`` [m/s]."""
    return _target_schedule(table, "speed", "values_kmh", "km/h", KMH, "m/s", 72.0)


def _yaw_rate_schedule(table: Table) -> Schedule:
    """``[inputs.yaw_rate]``: the target yaw rate, as ``values_deg`` [deg/s] or ``values`` [rad/s]."""
    return _target_schedule(table, "yaw rate", "values_deg", "deg/s", math.pi / 180.0, "rad/s", 90.0)


_SPEED_SETTINGS = ("speed_bandwidth", "speed_gain", "speed_integral_gain")
_YAW_SETTINGS = ("yaw_bandwidth", "yaw_rate_gain", "yaw_rate_integral_gain", "heading_gain")


def _driver_settings(table: Table, speed: bool, yaw: bool, path: bool) -> dict[str, float]:
    """``[driver]``: the speed hold's and the yaw-rate hold's bandwidths [rad/s] or gains, the
    motor torque limit [N m] and the path follower's largest steering command ``max_steer_deg``."""
    out = {}
    for key in (*_SPEED_SETTINGS, *_YAW_SETTINGS, "torque_limit", "max_steer_deg"):
        if not table.has(key):
            continue
        if key in _SPEED_SETTINGS and not speed:
            raise table.error(key, "a speed-hold setting needs a target speed [inputs.speed]")
        if key in _YAW_SETTINGS and not yaw:
            raise table.error(key, "a yaw-rate-hold setting needs a target yaw rate [inputs.yaw_rate] or a skid-steered path")
        if key == "torque_limit" and not (speed or yaw):
            raise table.error(key, "the torque limit is the holds': it needs [inputs.speed] or [inputs.yaw_rate]")
        if key == "max_steer_deg":
            if not path:
                raise table.error(key, "the largest steering command is the path follower's: it needs [inputs.path]")
            out[key] = table.number(key, positive=True, maximum=89.0)
            continue
        out[key] = table.number(key, positive=key in ("speed_bandwidth", "yaw_bandwidth", "torque_limit"), minimum=0.0)
    table.done()
    return out


def _suspension(table: Table) -> dict[str, Any] | None:
    """``[suspension]``: the damping law and the settings given (N s/m; alpha in [0, 1])."""
    if not table.data:
        return None
    out: dict[str, Any] = {"law": table.string("law", required=True, choices=LAWS)}
    for key in ("c_min", "c_max", "c_sky", "c_ground", "alpha"):
        if table.has(key):
            out[key] = table.number(key, minimum=0.0, maximum=1.0 if key == "alpha" else None)
    table.done()
    return out


def _ride(table: Table, duration: float) -> tuple[tuple[tuple[float, float, float], ...], float]:
    """``[ride]``: the crew seats (x, y, z) [m] from the CoG, 1 to MAX_SEATS of them, and ``start``,
    the time [s] from which ride comfort is evaluated (default 0)."""
    start = table.number("start", 0.0, minimum=0.0)
    if start >= duration:
        raise table.error("start", f"expected a time before the end of the run ({duration:g} s), got {start:g}")
    if not table.has("seats"):
        table.done()
        return DEFAULT_SEATS[:2], start
    seats = table.vectors("seats", 3, "a seat position [x, y, z] in m", count=(1, MAX_SEATS))
    table.done()
    return tuple(seats), start


def _soil_si(values: Mapping[str, float]) -> dict[str, float]:
    """Soil keys as the wheel unit's names in SI: friction_angle_deg becomes friction_angle [rad]."""
    out = dict(values)
    if "friction_angle_deg" in out:
        out["friction_angle"] = math.radians(out.pop("friction_angle_deg"))
    return out


def soil_values(table: Table) -> dict[str, float]:
    """Soil keys of a table, checked, in SI."""
    return _soil_si(_overrides(table, _SOIL_KEYS))


def _wheel_overrides(table: Table) -> dict[str, float | bool | str]:
    """A wheel table: the numeric overrides, ``slip_model`` (SPEC §3 steady or §11 transient) and
    ``soil_model`` (SPEC §3 thesis or §10 wong_reece, with ``wong_reece_c1/c2/rebound``)."""
    slip_model = table.string("slip_model", None, choices=SLIP_MODELS)
    soil_model = table.string("soil_model", None, choices=SOIL_MODELS)
    wong_reece = {key: table.number(key, minimum=0.0) for key in _WONG_REECE_KEYS if table.has(key)}
    if "wong_reece_rebound" in wong_reece and wong_reece["wong_reece_rebound"] > 1.0:
        raise table.error("wong_reece_rebound", f"expected a rebound ratio within [0, 1], got {wong_reece['wong_reece_rebound']}")
    values: dict[str, float | bool | str] = dict(_overrides(table, _WHEEL_KEYS))
    if slip_model is not None:
        values["transient_slip"] = slip_model == "transient"
    if soil_model is not None:
        values["soil_model"] = soil_model
    return {**values, **wong_reece}


def _wong_reece(values: dict[str, Any]) -> dict[str, Any]:
    """``values`` with its ``wong_reece_*`` keys gathered into the unit's WongReece parameters."""
    out = {k: v for k, v in values.items() if k not in _WONG_REECE_KEYS}
    given = {k[len("wong_reece_"):]: v for k, v in values.items() if k in _WONG_REECE_KEYS}
    if given:
        out["wong_reece"] = WongReece(**given)
    return out


def _overrides(table: Table, allowed: set[str]) -> dict[str, float]:
    out = {}
    for key in list(table.data):
        if key not in allowed:
            continue
        positive = key in _POSITIVE
        out[key] = table.number(key, positive=positive, minimum=None if positive or key in _SIGNED else 0.0)
    if "friction_angle_deg" in out and not 0.0 < out["friction_angle_deg"] < 90.0:
        raise table.error("friction_angle_deg", f"expected an angle in (0, 90) deg, got {out['friction_angle_deg']}")
    table.done()
    return out


def _port_map(table: Table) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in table.data.items():
        table.seen.add(key)
        if isinstance(value, str):
            out[key] = value
        elif isinstance(value, Mapping):
            sub = Table(value, table.key(key), table.file)
            variable = sub.string("variable", required=True)
            scale = sub.number("scale", 1.0)
            offset = sub.number("offset", 0.0)
            if scale == 0.0:
                raise sub.error("scale", "expected a non-zero number")
            sub.done()
            out[key] = {"variable": variable, "scale": scale, "offset": offset}
        else:
            raise table.error(key, f"expected a variable name or a table {{ variable, scale, offset }}, got {value!r}")
    return out


ADAPTIVE_KEYS = ("tolerance", "min_step", "max_step", "reject")


def _step_control(run: Table, duration: float, step: float, kind: str | None, tolerance: float | None) -> tuple[AdaptiveSteps | None, bool]:
    """``[run] step_control`` and its settings (None: fixed steps), and whether the scenario's kind is to choose
    (nothing said: :func:`settle_step_control`); ``kind`` and ``tolerance`` override the file's."""
    written = run.string("step_control", None, choices=("adaptive", "fixed"))
    if written is None and kind is None and tolerance is None and not any(run.has(k) for k in ADAPTIVE_KEYS):
        return STEP_CONTROL, True
    kind = kind or written or "adaptive"  # adaptive settings given: adaptive steps
    if kind == "fixed":
        if tolerance is not None:
            raise ScenarioError(run.file, "--tolerance", "applies to adaptive steps only; this run has fixed steps")
        for key in ADAPTIVE_KEYS:
            if written == "fixed" and run.has(key):
                raise run.error(key, "applies to step_control = 'adaptive' only; this run has fixed steps")
            run.raw(key)  # given for adaptive steps, which the command line turned off
        return None, False
    if tolerance is None:
        tolerance = run.number("tolerance", STEP_CONTROL.tolerance, positive=True)
    elif not (math.isfinite(tolerance) and tolerance > 0.0):
        raise ScenarioError(run.file, "--tolerance", f"expected a positive number, got {tolerance}")
    else:
        run.raw("tolerance")  # the file's, overridden
    min_step = run.number("min_step", STEP_CONTROL.min_step, positive=True)
    max_step = run.number("max_step", STEP_CONTROL.max_step, positive=True)
    reject = run.boolean("reject", STEP_CONTROL.reject)
    if not min_step <= step <= max_step:
        raise run.error("step", f"expected the first step between min_step ({min_step} s) and max_step ({max_step} s), got {step}")
    if not _whole_steps(duration, min_step):
        raise run.error("min_step", f"expected the duration ({duration} s) to be a whole number of min_step, got {min_step}")
    return replace(STEP_CONTROL, tolerance=tolerance, min_step=min_step, max_step=max_step, reject=reject), False


def adaptive_validated(scenario: Scenario) -> bool:
    """Whether adaptive steps were validated for runs like ``scenario``: the thesis maneuvers' kind
    (benchmarks/step_size_table.py) — level ground, an open-loop driver, the default units with the
    thesis soil model and the steady slip model, no suspension controller. Elsewhere the slow tests
    found them outside the tolerances (docs/engine.md)."""
    wheels = [scenario.wheel_overrides, *scenario.per_wheel.values()]
    return (scenario.terrain is None and scenario.speed is None and scenario.yaw_rate is None and scenario.path is None
            and scenario.suspension is None and not scenario.units and scenario.steering not in TORQUE_STEERED
            and not any(w.get("transient_slip") for w in wheels) and all(w.get("soil_model", "thesis") == "thesis" for w in wheels))


def settle_step_control(scenario: Scenario) -> Scenario:
    """Where the file left the step control to the scenario's kind: adaptive steps where they were
    validated (:func:`adaptive_validated`) and fit the run, fixed steps elsewhere; then the checkpoint
    interval checked against the grid of the steps chosen."""
    control = scenario.step_control
    if scenario.step_control_chosen and control is not None:
        fits = control.min_step <= scenario.step_size <= control.max_step and _whole_steps(scenario.duration, control.min_step)
        if not (fits and adaptive_validated(scenario)):
            scenario = replace(scenario, step_control=None)
    interval = scenario.checkpoint_interval
    grid, what = (scenario.step_size, "step") if scenario.step_control is None else (scenario.step_control.min_step, "min_step")
    if interval is not None and not _whole_steps(interval, grid):
        raise ScenarioError(scenario.file, "run.checkpoint_interval", f"expected a multiple of the {what} ({grid} s), got {interval}")
    return scenario


def _whole_steps(interval: float, step: float) -> bool:
    steps = interval / step
    return abs(steps - round(steps)) <= 1e-9 * max(1.0, steps) and round(steps) >= 1


def with_checkpoints(scenario: Scenario, interval: float) -> Scenario:
    """``scenario`` writing a checkpoint every ``interval`` [s] of simulated time (``--checkpoint-every``)."""
    grid, what = (scenario.step_size, "step") if scenario.step_control is None else (scenario.step_control.min_step, "min_step")
    if not (math.isfinite(interval) and interval > 0 and _whole_steps(interval, grid)):
        raise ScenarioError(scenario.file, "--checkpoint-every", f"expected a positive multiple of the {what} ({grid} s), got {interval}")
    if scenario.record_format != "csv":
        raise ScenarioError(scenario.file, "--checkpoint-every", "a run with checkpoints records as 'csv' ([record] format): "
                            "a parquet file is unreadable until it is closed")
    return replace(scenario, checkpoint_interval=interval)


def load_scenario(path: str | Path, *, n_wheels: int | None = None, step_size: float | None = None,
                  slip_model: str | None = None, soil_model: str | None = None, step_control: str | None = None,
                  tolerance: float | None = None) -> Scenario:
    """Read and check a scenario file; ``n_wheels`` / ``step_size`` / ``slip_model``,
    ``soil_model`` (every wheel's), ``step_control`` and ``tolerance`` override the file's.

    A different wheel count re-derives every N-dependent default (SPEC §2).
    """
    file = Path(path)
    scenario = scenario_from_data(read_toml(file), file, n_wheels=n_wheels, step_size=step_size, step_control=step_control,
                                  tolerance=tolerance)
    changes: dict[str, Any] = {}
    if slip_model is not None:
        if slip_model not in SLIP_MODELS:
            raise ScenarioError(file, "wheel.slip_model", f"expected one of {', '.join(SLIP_MODELS)}, got {slip_model!r}")
        changes["transient_slip"] = slip_model == "transient"
    if soil_model is not None:
        if soil_model not in SOIL_MODELS:
            raise ScenarioError(file, "wheel.soil_model", f"expected one of {', '.join(SOIL_MODELS)}, got {soil_model!r}")
        changes["soil_model"] = soil_model
    if not changes:
        return scenario
    per_wheel = {ref: {**values, **changes} for ref, values in scenario.per_wheel.items()}
    scenario = replace(scenario, wheel_overrides={**scenario.wheel_overrides, **changes}, per_wheel=per_wheel)
    scenario.rover()  # a combination the wheels refuse (Wong-Reece with transient slip) fails here, naming the file
    if scenario.step_control_chosen:
        scenario = settle_step_control(replace(scenario, step_control=STEP_CONTROL))
    return scenario


def scenario_from_data(data: Mapping[str, Any], file: Path, *, n_wheels: int | None = None, step_size: float | None = None,
                       step_control: str | None = None, tolerance: float | None = None) -> Scenario:
    """Check a scenario given as parsed TOML; ``file`` names it in errors and
    anchors its relative FMU paths. ``step_control`` and ``tolerance`` override its ``[run]`` keys."""
    top = Table(data, "", file)
    name = top.string("name", file.stem)
    description = top.string("description", "")
    kind = top.string("kind", "maneuver", choices=KINDS)

    vehicle = top.table("vehicle")
    wheels = vehicle.integer("wheels", None, required=kind == "maneuver" and n_wheels is None)
    if n_wheels is not None:
        wheels = n_wheels
        vehicle.seen.add("wheels")
    if kind == "static":
        static = top.table("static")
        counts = static.raw("wheels", [4, 6, 8])
        if not isinstance(counts, list) or not counts or not all(isinstance(c, int) and not isinstance(c, bool) for c in counts):
            raise static.error("wheels", f"expected a list of wheel counts, got {counts!r}")
        for c in counts:
            if c < 4 or c % 2:
                raise static.error("wheels", f"expected even wheel counts >= 4, got {c}")
        static.done()
        vehicle.done()
        top.done()
        counts = [wheels] if n_wheels is not None else counts
        return Scenario(file, name, description, kind, counts[0], static_wheels=tuple(counts))
    if wheels < 4 or wheels % 2:
        raise ScenarioError(file, "vehicle.wheels", f"expected an even wheel count >= 4, got {wheels}")
    drive = vehicle.string("drive", "AWD", choices=DRIVES)
    steering = vehicle.string("steering", "front", choices=STEERINGS)
    if vehicle.has("initial_speed") and vehicle.has("initial_speed_kmh"):
        raise vehicle.error("initial_speed_kmh", "give either initial_speed [m/s] or initial_speed_kmh, not both")
    v0 = vehicle.number("initial_speed", None, minimum=-20.0, maximum=20.0)
    v0_kmh = vehicle.number("initial_speed_kmh", None, minimum=-72.0, maximum=72.0)
    initial_speed = v0 if v0 is not None else (v0_kmh * KMH if v0_kmh is not None else 0.0)
    vehicle.done()
    probe = Scenario(file, name, description, kind, wheels)  # resolves wheel references while reading
    chassis = _overrides(top.table("chassis"), _CHASSIS_KEYS)
    soil = _overrides(top.table("soil"), _SOIL_KEYS)
    wheel_table = top.table("wheel")
    per_wheel: dict[int | str, dict[str, float]] = {}
    for ref in [k for k, v in wheel_table.data.items() if isinstance(v, Mapping)]:
        sub = wheel_table.table(ref)
        values = _wheel_overrides(Table({k: v for k, v in sub.data.items() if k != "soil"}, sub.path, file))
        if "soil" in sub.data:
            values.update({f"soil.{k}": v for k, v in _overrides(sub.table("soil"), _SOIL_KEYS).items()})
        key = int(ref) if ref.isdigit() else ref
        probe.wheel_index(key, wheel_table.key(ref))  # a wheel this rover has
        per_wheel[key] = values
    wheel_all = _wheel_overrides(Table({k: v for k, v in wheel_table.data.items() if not isinstance(v, Mapping)}, wheel_table.path, file))

    run = top.table("run")
    duration = run.number("duration", required=True, positive=True)
    step = run.number("step", 0.005, positive=True)
    if step_size is not None:
        step = step_size
    if step > duration:
        raise run.error("step", f"expected a step no longer than the duration ({duration} s), got {step}")
    output_interval = run.number("output_interval", None, positive=True)
    coupling = run.string("coupling", "gauss-seidel", choices=COUPLINGS)
    extrapolation = run.string("extrapolation", "linear", choices=EXTRAPOLATIONS)
    step_control, chosen = _step_control(run, duration, step, step_control, tolerance)
    checkpoint_interval = run.number("checkpoint_interval", None, positive=True)
    run.done()

    inputs = top.table("inputs")
    torque_table = inputs.table("torque")
    torque_unit = torque_table.string("unit", "T_min", choices=TORQUE_UNITS)
    torque = _schedule(torque_table, "values") if torque_table.data.keys() - {"unit"} else Schedule.constant(0.0)
    steer_table = inputs.table("steer")
    steer = _schedule(steer_table, "values_deg", degrees=True) if steer_table.data else Schedule.constant(0.0)
    if steering in ("none", *TORQUE_STEERED) and any(v != 0.0 for v in steer.values):
        how = "turns by the torque difference between its sides" if steering in TORQUE_STEERED else "does not steer"
        raise steer_table.error("values_deg", f"the vehicle has steering = {steering!r}, which {how}: the steering input must stay 0")
    speed = _speed_schedule(inputs.table("speed")) if inputs.has("speed") else None
    yaw_rate = _yaw_rate_schedule(inputs.table("yaw_rate")) if inputs.has("yaw_rate") else None
    path_table = inputs.table("path")
    followed = read_path(path_table)
    inputs.done()
    if yaw_rate is not None and steering not in TORQUE_STEERED:
        raise inputs.error("yaw_rate", f"a yaw-rate target steers by torque: it needs steering = 'skid' or 'point_turn', not {steering!r}")
    if followed is not None:
        if steering in ("none", "point_turn"):
            raise path_table.error("points" if path_table.has("points") else "file", f"a rover with steering = {steering!r} cannot follow a path")
        if steer_table.data or yaw_rate is not None:
            raise inputs.error("path", "the path follower steers: give [inputs.path] without [inputs.steer] or [inputs.yaw_rate]")
    driver = _driver_settings(top.table("driver"), speed is not None, yaw_rate is not None or (followed is not None and steering == "skid"),
                              followed is not None)
    suspension = _suspension(top.table("suspension"))
    seats, ride_start = _ride(top.table("ride"), duration)
    terrain, terrain_summary = read_terrain(top.table("terrain"), soil_values)
    if terrain is not None and terrain.soil_regions and any(k.startswith("soil.") for v in per_wheel.values() for k in v):
        raise ScenarioError(file, "wheel", "with a soil map ([[terrain.soil]]) the map gives every wheel its soil; drop the per-wheel soil")

    units: dict[str, dict[str, Any]] = {}
    units_table = top.table("units")
    for unit_name in list(units_table.data):
        sub = units_table.table(unit_name)
        if unit_name not in ("chassis", "terrain", "suspension"):
            ref = unit_name[5:] if unit_name.startswith("wheel") and unit_name[5:].isdigit() else None
            if ref is None or not 1 <= int(ref) <= wheels:
                raise units_table.error(unit_name, f"expected 'chassis', 'terrain', 'suspension' or wheel1..wheel{wheels}")
        entry: dict[str, Any] = {}
        fmu = sub.string("fmu", "default")
        if fmu != "default":
            fmu_path = (file.parent / fmu).resolve() if not Path(fmu).is_absolute() else Path(fmu)
            if not fmu_path.is_file():
                raise sub.error("fmu", f"expected an FMU file, {fmu_path} does not exist")
            entry["fmu"] = str(fmu_path)
        entry["port_map"] = _port_map(sub.table("port_map"))
        if sub.boolean("isolate"):
            entry["isolate"] = True
        params = sub.table("parameters")
        entry["parameters"] = {k: params.number(k) for k in list(params.data)}
        params.done()
        sub.done()
        units[unit_name] = entry

    events = []
    raw_events = top.raw("events", [])
    if not isinstance(raw_events, list):
        raise ScenarioError(file, "events", f"expected an array of tables [[events]], got {raw_events!r}")
    for i, ev in enumerate(raw_events):
        if not isinstance(ev, Mapping):
            raise ScenarioError(file, f"events[{i}]", f"expected a table, got {ev!r}")
        t = Table(ev, f"events[{i}]", file)
        time = t.number("time", required=True, minimum=0.0, maximum=duration)
        if t.has("motor_failure"):
            ref = t.raw("motor_failure")
            events.append({"time": time, "motor_failure": ref, "wheel_index": probe.wheel_index(ref, t.key("motor_failure"))})
        elif t.has("parameter"):
            unit_ref = t.raw("unit")
            if unit_ref is None:
                raise t.error("unit", "missing; expected 'chassis', a wheel number or a wheel position")
            unit_name = "chassis" if unit_ref == "chassis" else f"wheel{probe.wheel_index(unit_ref, t.key('unit'))}"
            parameter = t.string("parameter", required=True)
            value = t.number("value", required=True)
            events.append({"time": time, "unit": unit_ref, "unit_name": unit_name, "parameter": parameter, "value": value})
        else:
            raise t.error("motor_failure", "missing; an event needs motor_failure = <wheel> or parameter = <name>")
        t.done()

    record_table = top.table("record")
    record = None
    if record_table.has("signals"):
        signals = record_table.raw("signals")
        if not isinstance(signals, list) or not all(isinstance(s, str) for s in signals) or not signals:
            raise record_table.error("signals", f"expected a non-empty list of signal names or patterns, got {signals!r}")
        record = tuple(signals)
    record_format = record_table.string("format", "csv", choices=RECORD_FORMATS)
    if checkpoint_interval is not None and record_format != "csv":
        raise record_table.error("format", "a run with checkpoints ([run] checkpoint_interval) records as 'csv': a parquet file "
                                 "is unreadable until it is closed")
    record_table.done()
    top.done()

    scenario = Scenario(
        file, name, description, kind, wheels, duration, step, output_interval, coupling, extrapolation, initial_speed, drive,
        steering, chassis, wheel_all, soil, per_wheel, units, torque, torque_unit, steer, tuple(events), record,
        record_format=record_format, terrain=terrain, terrain_summary=terrain_summary, speed=speed, driver=driver,
        yaw_rate=yaw_rate, path=None if followed is None else followed[0], lookahead=DEFAULT_LOOKAHEAD if followed is None else followed[1],
        suspension=suspension, seats=seats, ride_start=ride_start, checkpoint_interval=checkpoint_interval, step_control=step_control,
        step_control_chosen=chosen,
    )
    return settle_step_control(scenario)
