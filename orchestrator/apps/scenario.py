"""Scenario files: a maneuver (or the static table) as TOML, read into a :class:`~orchestrator.rover.scenario.Scenario`.

Every key is checked: unknown keys, wrong types, missing fields and
impossible values raise :class:`ScenarioError`, whose message is one line
naming the file, the key path and what was expected. The format is documented
in the README with a complete example; ``scenarios/`` holds the thesis' maneuvers.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from chassis_fmu.ports import DEFAULT_SEATS, MAX_SEATS
from driver_fmu.ports import DEFAULT_LOOKAHEAD
from driver_fmu.steering import GEOMETRIES, TORQUE_STEERED
from driver_fmu.traction import DEFAULT_GAIN, DEFAULT_RATE, DEFAULT_SLIP_TARGET
from drivetrain_fmu.battery import Battery
from drivetrain_fmu.motor import Motor
from suspension_fmu.active import ACTIVE_LAWS
from suspension_fmu.laws import LAWS
from wheel_fmu.suspension import MAX_TABLE_POINTS, MIN_TABLE_POINTS, ForceTable
from wheel_fmu.unit import SLIP_SINKAGES, SOIL_MODELS

from ..cosim import AdaptiveSteps
from ..rover.inputs import Schedule
from ..rover.run import COUPLINGS, EXTRAPOLATIONS, STEP_CONTROL
from ..rover.scenario import WONG_REECE_KEYS, MotorFailure, ParameterSetting, Scenario, settle_step_control, soil_si, whole_steps, with_checkpoints
from ..rover.spec import Drivetrain
from .path_section import read_path
from .tables import ScenarioError, Table, read_toml
from .terrain_section import read_terrain

__all__ = ["Scenario", "ScenarioError", "load_scenario", "read_toml", "scenario_from_data", "with_checkpoints"]

KINDS = ("maneuver", "static")
DRIVES = ("AWD", "FWD", "RWD")
STEERINGS = (*GEOMETRIES, "none")
TORQUE_UNITS = ("T_min", "N.m")
RECORD_FORMATS = ("csv", "parquet")
SLIP_MODELS = ("steady", "transient")
KMH = 1.0 / 3.6

_CHASSIS_KEYS = {"sprung_mass", "unsprung_mass", "body_length", "body_radius", "I_xx", "I_yy", "I_zz", "x_front", "x_rear",
                 "half_track_left", "half_track_right", "roll_arm", "pitch_arm", "gravity"}
_WHEEL_KEYS = {"natural_frequency", "damping_ratio", "wheel_radius", "wheel_width", "spin_inertia", "suspension_stiffness",
               "suspension_damping", "radial_stiffness", "sprung_load", "v_eps", "max_substep", "spin_tolerance", "grouser_height",
               "stop_stiffness", "actuator_force_max", "actuator_lag", "actuator_efficiency", "actuator_idle_power"}
_SOIL_KEYS = {"n", "k_c", "k_phi", "cohesion", "friction_angle", "friction_angle_deg", "unit_weight", "shear_modulus", "K_c", "K_gamma", "n1"}
_SIGNED = {"roll_arm", "pitch_arm"}
_POSITIVE = {"sprung_mass", "unsprung_mass", "body_length", "body_radius", "I_xx", "I_yy", "I_zz", "wheel_radius", "wheel_width",
             "spin_inertia", "natural_frequency", "radial_stiffness", "sprung_load", "v_eps", "spin_tolerance", "gravity",
             "k_phi", "unit_weight", "shear_modulus", "actuator_lag", "actuator_efficiency"}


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
FAILURE_MODES = ("free", "locked")  # a failed motor's wheel turns freely, or is held still
_TRACTION_SETTINGS = ("slip_target", "traction_control_rate", "traction_control_gain")


def _driver_settings(table: Table, speed: bool, yaw: bool, path: bool) -> dict[str, float]:
    """``[driver]``: the speed hold's and the yaw-rate hold's bandwidths [rad/s] or gains, the
    motor torque limit [N m], the path follower's largest steering command ``max_steer_deg``, and
    ``traction_control`` (true/false) with its ``slip_target``, ``traction_control_rate`` [1/s] and
    ``traction_control_gain``."""
    out: dict[str, float] = {}
    if table.boolean("traction_control"):
        out["traction_control"] = 1.0
        out["slip_target"] = table.number("slip_target", DEFAULT_SLIP_TARGET, positive=True, maximum=0.99)
        out["traction_control_rate"] = table.number("traction_control_rate", DEFAULT_RATE, positive=True)
        out["traction_control_gain"] = table.number("traction_control_gain", DEFAULT_GAIN, minimum=0.0)
    for key in _TRACTION_SETTINGS:
        if table.has(key) and "traction_control" not in out:
            raise table.error(key, "a traction-control setting needs traction_control = true")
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


ACTIVE_KEYS = ("sky_damping_ratio", "damper_relief", "levelling_bandwidth", "levelling_gain", "target_pitch_deg", "target_roll_deg")


def _suspension(table: Table) -> dict[str, Any] | None:
    """``[suspension]``: the law and the settings given (N s/m; alpha, damper_relief in [0, 1]; the active
    laws' settings of model §14, the targets in degrees)."""
    if not table.data:
        return None
    out: dict[str, Any] = {"law": table.string("law", required=True, choices=(*LAWS, *ACTIVE_LAWS))}
    for key in ("c_min", "c_max", "c_sky", "c_ground", "alpha"):
        if table.has(key):
            out[key] = table.number(key, minimum=0.0, maximum=1.0 if key == "alpha" else None)
    if table.has("settling_time"):
        out["settling_time"] = table.number("settling_time", minimum=0.0)
    for key in ACTIVE_KEYS:
        if table.has(key):
            if out["law"] not in ACTIVE_LAWS:
                raise table.error(key, f"a setting of the active laws ({', '.join(ACTIVE_LAWS)}), not of law {out['law']!r}")
            target = key.startswith("target_")
            out[key] = table.number(key, minimum=-30.0 if target else 0.0, maximum=30.0 if target else (1.0 if key == "damper_relief" else None))
    table.done()
    return out


def _drivetrain(top: Table) -> dict[str, dict[str, float]] | None:
    """``[drivetrain]``: a motor with its gear on every driven wheel and the battery (model §13), with the
    ``motor`` and ``battery`` fields given (SI: N m at the motor shaft, W, rad/s, Ohm, V, A h), the rest
    default; ``hotel_load`` [W] may stand in the section itself. Without the section: no drivetrain."""
    if not top.has("drivetrain"):
        return None
    table = top.table("drivetrain")
    out: dict[str, dict[str, float]] = {}
    for part, kind in (("motor", Motor), ("battery", Battery)):
        sub = table.table(part)
        out[part] = {f: sub.number(f) for f in kind.__dataclass_fields__ if sub.has(f)}
        sub.done()
    if table.has("hotel_load"):
        if "hotel_load" in out["battery"]:
            raise table.error("hotel_load", "given twice: here and in [drivetrain.battery]; keep one")
        out["battery"]["hotel_load"] = table.number("hotel_load")
    table.done()
    problems = Drivetrain(Motor(**out["motor"]), Battery(**out["battery"])).problems()
    if problems:
        key, _, expected = problems[0].partition(": ")
        raise table.error(key, expected)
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


def soil_values(table: Table) -> dict[str, float]:
    """Soil keys of a table, checked, in SI."""
    return soil_si(_overrides(table, _SOIL_KEYS))


def _wheel_overrides(table: Table) -> dict[str, float | bool | str]:
    """A wheel table: the numeric overrides, ``slip_model`` (model §3 steady or §11 transient) and
    ``soil_model`` (model §3 thesis or §10 wong_reece, with ``wong_reece_c1/c2/rebound``), ``slip_sinkage``
    and ``grouser_count`` (model §12)."""
    slip_model = table.string("slip_model", None, choices=SLIP_MODELS)
    soil_model = table.string("soil_model", None, choices=SOIL_MODELS)
    slip_sinkage = table.string("slip_sinkage", None, choices=SLIP_SINKAGES)
    grouser_count = table.integer("grouser_count", None)
    if grouser_count is not None and grouser_count < 0:
        raise table.error("grouser_count", f"expected a count >= 0, got {grouser_count}")
    wong_reece = {key: table.number(key, minimum=0.0) for key in WONG_REECE_KEYS if table.has(key)}
    elements = _suspension_elements(table)
    if "wong_reece_rebound" in wong_reece and wong_reece["wong_reece_rebound"] > 1.0:
        raise table.error("wong_reece_rebound", f"expected a rebound ratio within [0, 1], got {wong_reece['wong_reece_rebound']}")
    values: dict[str, float | bool | str] = dict(_overrides(table, _WHEEL_KEYS))
    if slip_model is not None:
        values["transient_slip"] = slip_model == "transient"
    if soil_model is not None:
        values["soil_model"] = soil_model
    if slip_sinkage is not None:
        values["slip_sinkage"] = slip_sinkage
    if grouser_count is not None:
        values["grouser_count"] = grouser_count
    return {**values, **wong_reece, **elements}


_ELEMENT_TABLES = {"spring_table": "a [compression m, force N] pair", "damper_table": "a [compression rate m/s, force N] pair"}


def _suspension_elements(table: Table) -> dict[str, Any]:
    """``spring_table``, ``damper_table`` and ``travel`` (one number both ways, or [bump, rebound]) of a wheel
    table (model §14), checked as the wheel unit checks them."""
    values: dict[str, Any] = {}
    for key, what in _ELEMENT_TABLES.items():
        if table.has(key):
            points = tuple(table.vectors(key, 2, what, count=(MIN_TABLE_POINTS, MAX_TABLE_POINTS)))
            try:
                ForceTable.of(points)
            except ValueError as exc:
                raise table.error(key, str(exc)) from None
            values[key] = points
    if table.has("travel"):
        raw = table.raw("travel")
        if isinstance(raw, list):
            bump, rebound = table.pair("travel")
        else:
            bump = rebound = table.number("travel")
        if not (bump > 0.0 and rebound > 0.0):
            raise table.error("travel", f"expected a travel > 0 m (one number, or [bump, rebound]), got {raw!r}")
        values.update(bump_travel=bump, rebound_travel=rebound)
    return values


def _overrides(table: Table, allowed: set[str]) -> dict[str, float]:
    out = {}
    for key in list(table.data):
        if key not in allowed:
            continue
        positive = key in _POSITIVE
        out[key] = table.number(key, positive=positive, minimum=None if positive or key in _SIGNED else 0.0)
    if out.get("actuator_efficiency", 1.0) > 1.0:
        raise table.error("actuator_efficiency", f"expected an efficiency in (0, 1], got {out['actuator_efficiency']}")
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
    if not whole_steps(duration, min_step):
        raise run.error("min_step", f"expected the duration ({duration} s) to be a whole number of min_step, got {min_step}")
    return replace(STEP_CONTROL, tolerance=tolerance, min_step=min_step, max_step=max_step, reject=reject), False


def load_scenario(path: str | Path, *, n_wheels: int | None = None, step_size: float | None = None,
                  slip_model: str | None = None, soil_model: str | None = None, step_control: str | None = None,
                  tolerance: float | None = None, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Read and check a scenario file; ``overrides`` (file keys, dotted: ``"run.duration"``) change its keys before
    they are checked, and ``n_wheels`` / ``step_size`` / ``slip_model``, ``soil_model`` (every wheel's),
    ``step_control`` and ``tolerance`` override it as the command line's options do.

    A different wheel count re-derives every N-dependent default (model §2).
    """
    file = Path(path)
    data = apply_overrides(read_toml(file), overrides or {}, file)
    scenario = scenario_from_data(data, file, n_wheels=n_wheels, step_size=step_size, step_control=step_control, tolerance=tolerance)
    return with_models(scenario, slip_model=slip_model, soil_model=soil_model)


def apply_overrides(data: Mapping[str, Any], overrides: Mapping[str, Any], file: Path) -> dict[str, Any]:
    """A deep copy of ``data`` with each override set: a dotted key (``"soil.cohesion"``) or a nested table, merged."""
    out = copy.deepcopy(dict(data))
    for key, value in overrides.items():
        parts = key.split(".")
        table = out
        for depth, part in enumerate(parts[:-1]):
            child = table.setdefault(part, {})
            if not isinstance(child, dict):
                raise ScenarioError(file, ".".join(parts[:depth + 1]), f"is {child!r}, not a table: cannot set {key!r} in it")
            table = child
        last = parts[-1]
        if isinstance(value, Mapping) and isinstance(table.get(last), dict):
            table[last] = apply_overrides(table[last], value, file)
        else:
            table[last] = copy.deepcopy(value)
    return out


def with_models(scenario: Scenario, *, slip_model: str | None = None, soil_model: str | None = None) -> Scenario:
    """``scenario`` with every wheel's slip model and/or soil model replaced (None: as it is)."""
    file = scenario.file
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
    """Check a scenario given as parsed TOML, one reader per section; ``file`` names it in errors and
    anchors its relative FMU paths. ``step_control`` and ``tolerance`` override its ``[run]`` keys."""
    top = Table(data, "", file)
    about = {"file": file, "name": top.string("name", file.stem), "description": top.string("description", ""),
             "kind": top.string("kind", "maneuver", choices=KINDS)}
    vehicle = top.table("vehicle")
    wheels = vehicle.integer("wheels", None, required=about["kind"] == "maneuver" and n_wheels is None)
    if n_wheels is not None:
        wheels = n_wheels
        vehicle.seen.add("wheels")
    if about["kind"] == "static":
        counts = _static_wheels(top.table("static"), wheels if n_wheels is not None else None)
        vehicle.done()
        top.done()
        return Scenario(**about, n_wheels=counts[0], static_wheels=counts)
    if wheels < 4 or wheels % 2:
        raise ScenarioError(file, "vehicle.wheels", f"expected an even wheel count >= 4, got {wheels}")
    motion = _vehicle(vehicle)
    probe = Scenario(**about, n_wheels=wheels)  # resolves wheel references while reading
    body = _body(top, probe)
    run = _run(top.table("run"), step_size, step_control, tolerance)
    inputs = _inputs(top.table("inputs"), motion["steering"])
    driver = _driver_settings(top.table("driver"), inputs["speed"] is not None,
                              inputs["yaw_rate"] is not None or (inputs["path"] is not None and motion["steering"] == "skid"),
                              inputs["path"] is not None)
    suspension = _suspension(top.table("suspension"))
    drivetrain = _drivetrain(top)
    seats, ride_start = _ride(top.table("ride"), run["duration"])
    terrain, terrain_summary = read_terrain(top.table("terrain"), soil_values)
    if terrain is not None and terrain.soil_regions and any(k.startswith("soil.") for v in body["per_wheel"].values() for k in v):
        raise ScenarioError(file, "wheel", "with a soil map ([[terrain.soil]]) the map gives every wheel its soil; drop the per-wheel soil")
    units = _units(top.table("units"), wheels)
    events = _events(top, probe, run["duration"])
    record = _record(top.table("record"), run["checkpoint_interval"])
    top.done()
    scenario = Scenario(**about, n_wheels=wheels, **motion, **body, **run, **inputs, driver=driver, suspension=suspension,
                        drivetrain=drivetrain, seats=seats, ride_start=ride_start, terrain=terrain, terrain_summary=terrain_summary, units=units,
                        events=events, **record)
    return settle_step_control(scenario)


def _static_wheels(static: Table, given: int | None) -> tuple[int, ...]:
    """``[static] wheels``: the wheel counts of the static table (``given``: ``--wheels``, which replaces them)."""
    counts = static.raw("wheels", [4, 6, 8])
    if not isinstance(counts, list) or not counts or not all(isinstance(c, int) and not isinstance(c, bool) for c in counts):
        raise static.error("wheels", f"expected a list of wheel counts, got {counts!r}")
    for c in counts:
        if c < 4 or c % 2:
            raise static.error("wheels", f"expected even wheel counts >= 4, got {c}")
    static.done()
    return (given,) if given is not None else tuple(counts)


def _vehicle(vehicle: Table) -> dict[str, Any]:
    """``[vehicle]`` but its wheel count: the drive, the steering and the initial speed [m/s]."""
    drive = vehicle.string("drive", "AWD", choices=DRIVES)
    steering = vehicle.string("steering", "front", choices=STEERINGS)
    if vehicle.has("initial_speed") and vehicle.has("initial_speed_kmh"):
        raise vehicle.error("initial_speed_kmh", "give either initial_speed [m/s] or initial_speed_kmh, not both")
    v0 = vehicle.number("initial_speed", None, minimum=-20.0, maximum=20.0)
    v0_kmh = vehicle.number("initial_speed_kmh", None, minimum=-72.0, maximum=72.0)
    vehicle.done()
    return {"drive": drive, "steering": steering, "initial_speed": v0 if v0 is not None else (v0_kmh * KMH if v0_kmh is not None else 0.0)}


def _body(top: Table, probe: Scenario) -> dict[str, Any]:
    """``[chassis]``, ``[soil]`` and ``[wheel]`` (every wheel's keys, and tables per wheel, each with its ``[soil]``)."""
    chassis = _overrides(top.table("chassis"), _CHASSIS_KEYS)
    soil = _overrides(top.table("soil"), _SOIL_KEYS)
    wheel_table = top.table("wheel")
    per_wheel: dict[int | str, dict[str, float]] = {}
    for ref in [k for k, v in wheel_table.data.items() if isinstance(v, Mapping)]:
        sub = wheel_table.table(ref)
        values = _wheel_overrides(Table({k: v for k, v in sub.data.items() if k != "soil"}, sub.path, sub.file))
        if "soil" in sub.data:
            values.update({f"soil.{k}": v for k, v in _overrides(sub.table("soil"), _SOIL_KEYS).items()})
        key = int(ref) if ref.isdigit() else ref
        probe.wheel_index(key, wheel_table.key(ref))  # a wheel this rover has
        per_wheel[key] = values
    every = _wheel_overrides(Table({k: v for k, v in wheel_table.data.items() if not isinstance(v, Mapping)}, wheel_table.path, wheel_table.file))
    return {"chassis_overrides": chassis, "soil_overrides": soil, "wheel_overrides": every, "per_wheel": per_wheel}


def _run(run: Table, step_size: float | None, step_control: str | None, tolerance: float | None) -> dict[str, Any]:
    """``[run]``: duration, step, recording interval, coupling, step control and checkpoints (the arguments: the command line's)."""
    duration = run.number("duration", required=True, positive=True)
    step = run.number("step", 0.005, positive=True)
    if step_size is not None:
        step = step_size
    if step > duration:
        raise run.error("step", f"expected a step no longer than the duration ({duration} s), got {step}")
    output_interval = run.number("output_interval", None, positive=True)
    coupling = run.string("coupling", "gauss-seidel", choices=COUPLINGS)
    extrapolation = run.string("extrapolation", "linear", choices=EXTRAPOLATIONS)
    control, chosen = _step_control(run, duration, step, step_control, tolerance)
    checkpoint_interval = run.number("checkpoint_interval", None, positive=True)
    run.done()
    return {"duration": duration, "step_size": step, "output_interval": output_interval, "coupling": coupling,
            "extrapolation": extrapolation, "step_control": control, "step_control_chosen": chosen, "checkpoint_interval": checkpoint_interval}


def _inputs(inputs: Table, steering: str) -> dict[str, Any]:
    """``[inputs]``: the torque and steering schedules, the speed and yaw-rate targets, the path to follow."""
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
    return {"torque": torque, "torque_unit": torque_unit, "steer": steer, "speed": speed, "yaw_rate": yaw_rate,
            "path": None if followed is None else followed[0], "lookahead": DEFAULT_LOOKAHEAD if followed is None else followed[1]}


def _units(units_table: Table, wheels: int) -> dict[str, dict[str, Any]]:
    """``[units.NAME]``: a unit's FMU (default: the project's), port map, isolation and parameters."""
    units: dict[str, dict[str, Any]] = {}
    for unit_name in list(units_table.data):
        sub = units_table.table(unit_name)
        if unit_name not in ("chassis", "terrain", "suspension", "battery"):
            kind = next((k for k in ("wheel", "motor") if unit_name.startswith(k) and unit_name[len(k):].isdigit()), None)
            if kind is None or not 1 <= int(unit_name[len(kind):]) <= wheels:
                raise units_table.error(unit_name, f"expected 'chassis', 'terrain', 'suspension', 'battery', wheel1..wheel{wheels}"
                                                   f" or motor1..motor{wheels}")
        entry: dict[str, Any] = {}
        fmu = sub.string("fmu", "default")
        if fmu != "default":
            fmu_path = (sub.file.parent / fmu).resolve() if not Path(fmu).is_absolute() else Path(fmu)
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
    return units


def _events(top: Table, probe: Scenario, duration: float) -> tuple[MotorFailure | ParameterSetting, ...]:
    """``[[events]]``: motor failures and parameter settings, each at its time within the run."""
    events: list[MotorFailure | ParameterSetting] = []
    raw_events = top.raw("events", [])
    if not isinstance(raw_events, list):
        raise ScenarioError(top.file, "events", f"expected an array of tables [[events]], got {raw_events!r}")
    for i, ev in enumerate(raw_events):
        if not isinstance(ev, Mapping):
            raise ScenarioError(top.file, f"events[{i}]", f"expected a table, got {ev!r}")
        t = Table(ev, f"events[{i}]", top.file)
        time = t.number("time", required=True, minimum=0.0, maximum=duration)
        if t.has("motor_failure"):
            ref = t.raw("motor_failure")
            mode = t.string("mode", "free", choices=FAILURE_MODES)
            events.append(MotorFailure(time, ref, probe.wheel_index(ref, t.key("motor_failure")), locked=mode == "locked"))
        elif t.has("parameter"):
            unit_ref = t.raw("unit")
            if unit_ref is None:
                raise t.error("unit", "missing; expected 'chassis', a wheel number or a wheel position")
            unit_name = "chassis" if unit_ref == "chassis" else f"wheel{probe.wheel_index(unit_ref, t.key('unit'))}"
            parameter = t.string("parameter", required=True)
            value = t.number("value", required=True)
            events.append(ParameterSetting(time, unit_ref, unit_name, parameter, value))
        else:
            raise t.error("motor_failure", "missing; an event needs motor_failure = <wheel> or parameter = <name>")
        t.done()
    return tuple(events)


def _record(record_table: Table, checkpoint_interval: float | None) -> dict[str, Any]:
    """``[record]``: the signals recorded (names or patterns; default all) and the file format."""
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
    return {"record": record, "record_format": record_format}
