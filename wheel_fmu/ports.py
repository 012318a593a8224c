"""The wheel-suspension unit's FMI variables: the port contract of model §5.

Names, causalities, SI units and descriptions, and the output dependencies;
the FMU adapter registers them, ``build-fmus`` writes them into the model
description and the orchestrator checks third-party units against them.
"""

from __future__ import annotations

from dataclasses import fields

from fmu_common.ports import Port
from fmu_common.soil_ports import SOIL_FIELDS

from .soil import Soil
from .suspension import MAX_TABLE_POINTS
from .unit import FORCE_INPUTS, INPUT_NAMES, OUTPUT_NAMES, SENSITIVITY_NAMES, SLIP_SINKAGES, SOIL_MODELS, WheelUnitParams, wheel_unit_defaults
from .wong_reece import WongReece

_DEFAULTS = wheel_unit_defaults(6)

_FORCE_DEPS = FORCE_INPUTS
_SLIP_DEPS = ("hub_vx", "hub_vy", "steer")
_LOAD_DEPS = ("terrain_z",)

_INPUTS = [
    Port("hub_z", "input", "m", "Hub height in the body frame, from static equilibrium, up positive", 0.0),
    Port("hub_vz", "input", "m/s", "Hub vertical velocity, up positive", 0.0),
    Port("hub_vx", "input", "m/s", "Hub longitudinal velocity in the body frame", 0.0),
    Port("hub_vy", "input", "m/s", "Hub lateral velocity in the body frame, left positive", 0.0),
    Port("steer", "input", "rad", "Steering angle, positive to the left", 0.0),
    Port("torque", "input", "N.m", "Driving torque on the wheel", 0.0),
    Port("terrain_z", "input", "m", "Terrain height under the wheel, from the static contact", 0.0, nominal=0.01),
    Port("ground_gravity", "input", "m/s2",
         "Gravity normal to the ground g_z (model §7); until a master sets it, the parameter gravity (level ground)", 1.62),
    Port("damping", "input", "N.s/m",
         "Damper coefficient commanded by a semi-active controller (model §9), clipped at 0; until a master sets it,"
         " the parameter suspension_damping", 5027.0),
    Port("actuator_command", "input", "N", "Force an active suspension controller commands of the actuator, pushing the body up"
         " and the wheel down when positive (model §14; 0 until a master sets it; no effect without an actuator)", 0.0),
]
# the soil under the wheel from a terrain unit's soil map, used instead of soil.<name> when soil_from_ground = 1
GROUND_SOIL_INPUTS = [
    Port(f"ground.{name}", "input", unit, f"{desc}, of the ground under the wheel (soil map; used when soil_from_ground = 1)", start)
    for name, (unit, desc, start) in SOIL_FIELDS.items()
]

_OUTPUTS = [
    Port("Fx", "output", "N", "Longitudinal force on the chassis, body frame", depends_on=_FORCE_DEPS),
    Port("Fy", "output", "N", "Lateral force on the chassis, body frame, left positive", depends_on=_FORCE_DEPS),
    Port("Fz", "output", "N", "Total suspension force on the chassis, up positive", depends_on=("hub_z", "hub_vz", "damping")),
    Port("wheel_load", "output", "N", "Vertical wheel load W on the soil (Eq. 2.43)", depends_on=_LOAD_DEPS),
    Port("sinkage", "output", "m", "Static sinkage z (Eq. 3.2)", depends_on=_LOAD_DEPS),
    Port("slip", "output", "1", "Longitudinal slip ratio s (Eq. 3.6)", depends_on=_SLIP_DEPS),
    Port("slip_angle", "output", "rad", "Slip angle alpha in the wheel frame (Eq. 2.29)", depends_on=_SLIP_DEPS),
    Port("omega", "output", "rad/s", "Wheel spin rate"),
    Port("traction", "output", "N", "Gross traction H (Eq. 3.22)", depends_on=_FORCE_DEPS),
    Port("Fx_gross", "output", "N", "Longitudinal gross traction, wheel frame (Eq. 3.23)", depends_on=_FORCE_DEPS),
    Port("Fy_gross", "output", "N", "Lateral gross traction, wheel frame (Eq. 3.23)", depends_on=_FORCE_DEPS),
    Port("Fx_wheel", "output", "N", "Net longitudinal force, wheel frame (Eq. 3.25)", depends_on=_FORCE_DEPS),
    Port("Fy_wheel", "output", "N", "Net lateral force, wheel frame (Eq. 3.25)", depends_on=_FORCE_DEPS),
    Port("Rc", "output", "N", "Compaction resistance (Eq. 3.14)", depends_on=_LOAD_DEPS),
    Port("Rb", "output", "N", "Bulldozing resistance (Eq. 3.17)", depends_on=_LOAD_DEPS),
    Port("drawbar_pull", "output", "N", "Drawbar pull H - Rc - Rb (Eq. 3.21)", depends_on=_FORCE_DEPS),
    Port("z_unsprung", "output", "m", "Unsprung mass height from static equilibrium"),
    Port("contact_length", "output", "m", "Contact length l = r theta_f (Eq. 3.3)", depends_on=_LOAD_DEPS),
    Port("vz_unsprung", "output", "m/s", "Unsprung mass vertical velocity, up positive"),
    Port("compression", "output", "m", "Suspension compression z_unsprung - hub_z from the ride height, bound positive (model §14)",
         depends_on=("hub_z",)),
    Port("stop_force", "output", "N", "Force of the bump (positive) or rebound (negative) stop, part of Fz (model §14)",
         depends_on=("hub_z",)),
    Port("actuator_force", "output", "N", "Force of the active actuator, part of Fz (model §14; 0 without one)"),
    Port("actuator_power", "output", "W", "Power the actuator draws, max(u v_ext, 0) / efficiency + idle power (model §14)",
         depends_on=("hub_vz",)),
    Port("actuator_energy", "output", "J", "Energy the actuator has drawn since the start (model §14)"),
]

# The forces' linear law in the hub velocity over a step, F = F0 + D v_hub, for a chassis that treats the
# wheel's damping of the hub motion implicitly (wheel_fmu.unit.hub_sensitivity); optional in the contract.
LAW_OUTPUTS = [  # the same dependencies as the forces: a master reads them after the inputs they follow are set
    Port("law.Fx0", "output", "N", "Fx - (dFx/dvx hub_vx + dFx/dvy hub_vy) at the hub velocity the law was taken at (the end"
         " of the last step): the longitudinal force's linear law at zero hub velocity", depends_on=_FORCE_DEPS),
    Port("law.Fy0", "output", "N", "Fy - (dFy/dvx hub_vx + dFy/dvy hub_vy) at the hub velocity the law was taken at (the end"
         " of the last step): the lateral force's linear law at zero hub velocity", depends_on=_FORCE_DEPS),
    *(Port(f"law.{name}", "output", "N.s/m", f"d{name[1:3]}/d{name[-2:]} of the force on the chassis (body frame) over the last step,"
           " the spin's relaxation included", depends_on=_FORCE_DEPS)
      for name in SENSITIVITY_NAMES),
]
LAW_NAMES = tuple(p.name for p in LAW_OUTPUTS)

_UNIT_PARAMETERS = {
    "unsprung_mass": ("kg", "Unsprung mass m_u"),
    "wheel_radius": ("m", "Wheel radius r"),
    "wheel_width": ("m", "Wheel width b"),
    "spin_inertia": ("kg.m2", "Wheel spin inertia J_w"),
    "suspension_stiffness": ("N/m", "Suspension stiffness k_s"),
    "suspension_damping": ("N.s/m", "Suspension damping c_s"),
    "radial_stiffness": ("N/m", "Wheel radial (soil contact) stiffness k_t"),
    "sprung_load": ("N", "Static sprung load on this wheel, m_s g / N"),
    "gravity": ("m/s2", "Gravitational acceleration"),
    "v_eps": ("m/s", "Regularising speed of the slip ratio, slip angle and resistance direction"),
    "max_substep": ("s", "Largest internal integration step; 0: no cap"),
    "spin_tolerance": ("1", "Relative local error allowed on the wheel spin per internal step"),
    "shear_damping_ratio": ("1", "Transient slip only: damping of the shear displacement rates, fraction of critical (model §11)"),
}
# model §14's stops and actuator: set on a unit only where they differ from the defaults (a third-party unit need not have them)
_ELEMENT_PARAMETERS = {
    "bump_travel": ("m", "Compression from the ride height at which the bump stop begins (model §14)"),
    "rebound_travel": ("m", "Extension from the ride height at which the rebound stop begins (model §14)"),
    "stop_stiffness": ("N/m2", "Stop force k_stop d^2 on the penetration d into a stop (model §14)"),
    "actuator_force_max": ("N", "Active actuator's force limit u_max; 0: no actuator (model §14)"),
    "actuator_lag": ("s", "Active actuator's first-order lag tau_a, > 0"),
    "actuator_efficiency": ("1", "Active actuator's efficiency eta_a, in (0, 1]"),
    "actuator_idle_power": ("W", "Active actuator's idle power P_idle, drawn while it is fitted"),
}
# model §14's tables: (abscissa name, unit, description) of each; <table>_points of them are used (0: linear)
_TABLES = {
    "spring": ("deflection", "m", "compression from the ride height", "spring force beyond the static load"),
    "damper": ("speed", "m/s", "compression rate, bound positive", "damper force, bound positive"),
}
_SOIL_PARAMETERS = {name: (unit, desc) for name, (unit, desc, _) in SOIL_FIELDS.items()}
_WONG_REECE_PARAMETERS = {
    "c1": "Wong-Reece: maximum-stress angle theta_m = (c1 + c2 s) theta_f, constant part (model §10)",
    "c2": "Wong-Reece: maximum-stress angle, slip part",
    "rebound": "Wong-Reece: rebound ratio lambda of the exit angle",
}

_PARAMETERS = [
    *(Port(name, "parameter", unit, desc, float(getattr(_DEFAULTS, name))) for name, (unit, desc) in _UNIT_PARAMETERS.items()),
    *(Port(f"soil.{name}", "parameter", unit, desc, float(getattr(_DEFAULTS.soil, name))) for name, (unit, desc) in _SOIL_PARAMETERS.items()),
    Port("omega0", "parameter", "rad/s", "Initial wheel spin rate", 0.0),
    Port("soil_from_ground", "parameter", "1", "Soil: 0 the soil.<name> parameters, 1 the ground.<name> inputs (a soil map)",
         0, variability="fixed", type="Integer"),
    Port("transient_slip", "parameter", "1", "Slip model: 0 steady (model §3), 1 transient, shear displacements as states (model §11)",
         0, variability="fixed", type="Integer"),
    Port("law_coupling", "parameter", "1",
         "1: coupled through the forces' law (law.* computed each step; the master holds hub_vx, hub_vy between communication"
         " points and the unit extrapolates them itself); 0: through the forces alone (law.* are 0; the master sets its"
         " predicted mean of hub_vx, hub_vy over the step)", 1, variability="fixed", type="Integer"),
    Port("soil_model", "parameter", "1", "Wheel-soil model: 0 the thesis' (model §3), 1 Wong-Reece with slip sinkage (model §10; steady slip only)",
         0, variability="fixed", type="Integer"),
    *(Port(f"wong_reece.{name}", "parameter", "1", desc, getattr(WongReece(), name), variability="fixed")
      for name, desc in _WONG_REECE_PARAMETERS.items()),
    Port("slip_sinkage", "parameter", "1", "Slip sinkage: 0 none, 1 Ding's, sinkage exponent n + n1 max(s, 0) (model §12; steady slip only)",
         0, variability="fixed", type="Integer"),
    Port("grouser_height", "parameter", "m", "Grouser height h; the traction acts at the grouser tips (model §12; 0: a smooth rim)",
         0.0, variability="fixed"),
    Port("grouser_count", "parameter", "1", "Number of grousers on the rim (0 with a smooth rim)", 0, variability="fixed", type="Integer"),
    *(Port(name, "parameter", unit, desc, float(getattr(_DEFAULTS, name)), variability="fixed")
      for name, (unit, desc) in _ELEMENT_PARAMETERS.items()),
    *(port for table, (abscissa, unit, x_desc, f_desc) in _TABLES.items() for port in (
        Port(f"{table}_points", "parameter", "1", f"Points of the {table}'s table in use, 0: linear (the {table} coefficient;"
             f" {MAX_TABLE_POINTS} at most; model §14)", 0, variability="fixed", type="Integer"),
        *(Port(f"{table}.{abscissa}[{k}]", "parameter", unit, f"{table.capitalize()} table, point {k}: {x_desc}", 0.0, variability="fixed")
          for k in range(1, MAX_TABLE_POINTS + 1)),
        *(Port(f"{table}.force[{k}]", "parameter", "N", f"{table.capitalize()} table, point {k}: {f_desc}", 0.0, variability="fixed")
          for k in range(1, MAX_TABLE_POINTS + 1)),
    )),
    Port("spin_locked", "parameter", "1", "1: the wheel is held still (a seized motor or gear): its spin stays 0 whatever the"
         " torque, and the ground skids it; 0: it turns (tunable: a failure sets it during a run)", 0, type="Integer"),
]

PORTS: list[Port] = [*_INPUTS, *GROUND_SOIL_INPUTS, *_OUTPUTS, *LAW_OUTPUTS, *_PARAMETERS]

assert tuple(p.name for p in _INPUTS) == INPUT_NAMES and tuple(p.name for p in _OUTPUTS) == OUTPUT_NAMES
assert set(_UNIT_PARAMETERS) == {f.name for f in fields(WheelUnitParams)} - {"soil", "transient_slip", "soil_model", "wong_reece",
                                                                        "slip_sinkage", "grouser_height", "grouser_count", "spin_locked",
                                                                        "spring_table", "damper_table", *_ELEMENT_PARAMETERS}
assert set(_WONG_REECE_PARAMETERS) == {f.name for f in fields(WongReece)}
assert set(_SOIL_PARAMETERS) == {f.name for f in fields(Soil)}
assert all(getattr(Soil(), name) == start for name, (_, _, start) in SOIL_FIELDS.items())


def parameter_values(p: WheelUnitParams) -> dict[str, float]:
    """FMU parameter values of a unit's parameters (``omega0`` excluded)."""
    values: dict[str, float | int] = {name: float(getattr(p, name)) for name in _UNIT_PARAMETERS}
    values.update({f"soil.{name}": float(getattr(p.soil, name)) for name in _SOIL_PARAMETERS})
    if p.transient_slip:  # the FMU's default is the steady model; a third-party unit need not know the option
        values["transient_slip"] = 1
    if p.soil_model != "thesis":  # likewise the soil model and its parameters
        values["soil_model"] = SOIL_MODELS.index(p.soil_model)
        values.update({f"wong_reece.{name}": float(getattr(p.wong_reece, name)) for name in _WONG_REECE_PARAMETERS})
    if p.slip_sinkage != "none":  # and the options of model §12
        values["slip_sinkage"] = SLIP_SINKAGES.index(p.slip_sinkage)
    if p.grouser_height > 0.0:
        values.update(grouser_height=p.grouser_height, grouser_count=p.grouser_count)
    values.update({name: float(getattr(p, name)) for name in _ELEMENT_PARAMETERS if getattr(p, name) != getattr(_DEFAULTS, name)})
    for table, (abscissa, _, _, _) in _TABLES.items():
        points = getattr(p, f"{table}_table")
        if points:
            values[f"{table}_points"] = len(points)
            for k, (x, f) in enumerate(points, start=1):
                values[f"{table}.{abscissa}[{k}]"] = float(x)
                values[f"{table}.force[{k}]"] = float(f)
    return values


def _table_from_values(values: dict[str, float], table: str) -> tuple[tuple[float, float], ...]:
    abscissa = _TABLES[table][0]
    count = int(values[f"{table}_points"])
    if not 0 <= count <= MAX_TABLE_POINTS:
        raise ValueError(f"{table}_points: expected 0 (linear) to {MAX_TABLE_POINTS}, got {count}")
    return tuple((values[f"{table}.{abscissa}[{k}]"], values[f"{table}.force[{k}]"]) for k in range(1, count + 1))


def params_from_values(values: dict[str, float]) -> WheelUnitParams:
    soil = Soil(**{name: values[f"soil.{name}"] for name in _SOIL_PARAMETERS})
    wong_reece = WongReece(**{name: values[f"wong_reece.{name}"] for name in _WONG_REECE_PARAMETERS})
    return WheelUnitParams(soil=soil, transient_slip=bool(values["transient_slip"]), soil_model=SOIL_MODELS[int(values["soil_model"])],
                           wong_reece=wong_reece, slip_sinkage=SLIP_SINKAGES[int(values["slip_sinkage"])],
                           grouser_height=values["grouser_height"], grouser_count=int(values["grouser_count"]),
                           spin_locked=bool(values["spin_locked"]), spring_table=_table_from_values(values, "spring"),
                           damper_table=_table_from_values(values, "damper"),
                           **{name: values[name] for name in (*_UNIT_PARAMETERS, *_ELEMENT_PARAMETERS)})


def ground_soil(values: dict[str, float]) -> Soil:
    """The soil of the ``ground.<name>`` inputs."""
    return Soil(**{name: values[f"ground.{name}"] for name in _SOIL_PARAMETERS})
