"""One wheel-suspension unit: quarter-car suspension, wheel spin and soil (SPEC §3).

States, measured from static equilibrium: ``z_unsprung`` [m] and
``vz_unsprung`` [m/s] of the unsprung mass (up positive) and the wheel spin
``omega`` [rad/s]; with the transient slip model (SPEC §11) also the shear
displacements ``shear_x``, ``shear_y`` [m] and the resistances' direction.
Inputs come from the chassis (hub position and velocity in the body frame),
the driver (``steer`` [rad], ``torque`` [N m]) and the ground (``terrain_z``
[m], ``ground_gravity`` [m/s^2]). Standard library only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from .soil import (
    NO_CONTACT,
    Contact,
    Fx_gross_and_derivative,
    Soil,
    Traction,
    TractionPartials,
    contact,
    contact_at_sinkage,
    sinkage,
    slip_angle,
    slip_ratio,
    slip_ratio_and_partials,
    traction,
    traction_and_partials,
)
from .transient import (
    resistance_damping,
    resistance_direction,
    resistance_direction_rate,
    shear_damping,
    shear_rates,
    traction_from_shear,
)
from .wong_reece import ContactTable, WongReece

SOIL_MODELS = ("thesis", "wong_reece")


@dataclass(frozen=True)
class WheelUnitParams:
    """Every parameter of one wheel-suspension unit (SI units).

    ``sprung_load`` is this wheel's static share of the sprung weight, m_s g / N.
    ``max_substep`` caps the internal integration step [s] (0: no cap);
    ``spin_tolerance`` is the relative local error allowed on the wheel spin.
    ``transient_slip`` selects the transient slip model of SPEC §11 (shear
    displacements as states, :mod:`wheel_fmu.transient`) over the steady one of
    §3; ``shear_damping_ratio`` is that model's damping of the shear rates.
    ``soil_model`` "wong_reece" replaces §3's longitudinal soil forces by SPEC §10's
    (:mod:`wheel_fmu.wong_reece`, parameters ``wong_reece``): slip sinkage, F_x,net = DP,
    J w' = T - T_s; the lateral force keeps §3's form on that contact. Steady slip only.
    """

    unsprung_mass: float = 100.0
    wheel_radius: float = 0.5
    wheel_width: float = 0.4
    spin_inertia: float = 7.5
    suspension_stiffness: float = 37899.0
    suspension_damping: float = 5027.0
    radial_stiffness: float = 58690.0
    sprung_load: float = 1080.0
    gravity: float = 1.62
    v_eps: float = 0.01
    max_substep: float = 0.0
    spin_tolerance: float = 1e-4
    shear_damping_ratio: float = 0.5
    transient_slip: bool = False
    soil: Soil = field(default_factory=Soil)
    soil_model: str = "thesis"
    wong_reece: WongReece = field(default_factory=WongReece)

    def __post_init__(self) -> None:
        if self.soil_model not in SOIL_MODELS:
            raise ValueError(f"soil_model must be one of {', '.join(SOIL_MODELS)}, got {self.soil_model!r}")
        if self.soil_model == "wong_reece" and self.transient_slip:
            raise ValueError("the Wong-Reece soil model runs with the steady slip model only (the transient one relaxes §3's shear)")

    @property
    def static_wheel_load(self) -> float:
        """W_0 = m_s g / N + m_u g [N] (Eq. 2.43 at rest)."""
        return self.sprung_load + self.unsprung_mass * self.gravity


class WheelState(NamedTuple):
    z_unsprung: float = 0.0
    vz_unsprung: float = 0.0
    omega: float = 0.0
    shear_x: float = 0.0  # transient slip only: shear displacements j_x, j_y [m]
    shear_y: float = 0.0
    resistance_direction: float = 0.0  # transient slip only: sigma of the resistances [-]


def state_size(p: WheelUnitParams) -> int:
    """How many of :class:`WheelState`'s fields the unit integrates."""
    return 6 if p.transient_slip else 3


def initial_state(p: WheelUnitParams, omega0: float) -> WheelState:
    """Static equilibrium, spinning at ``omega0`` [rad/s] without slip (the resistances
    of the transient model already opposing that rolling)."""
    if not p.transient_slip:
        return WheelState(0.0, 0.0, omega0)
    return WheelState(0.0, 0.0, omega0, 0.0, 0.0, (omega0 > 0.0) - (omega0 < 0.0))


class WheelInputs(NamedTuple):
    hub_z: float = 0.0
    hub_vz: float = 0.0
    hub_vx: float = 0.0
    hub_vy: float = 0.0
    steer: float = 0.0
    torque: float = 0.0
    terrain_z: float = 0.0
    ground_gravity: float | None = None  # g_z [m/s^2] on a grade (SPEC §7); None: level ground, the parameter gravity
    damping: float | None = None  # [N s/m] commanded by a semi-active controller (SPEC §9); None: the parameter c_s


def normal_gravity(p: WheelUnitParams, u: WheelInputs) -> float:
    """g_z, the gravity normal to the ground the wheel stands on [m/s^2]."""
    return p.gravity if u.ground_gravity is None else u.ground_gravity


def suspension_damping(p: WheelUnitParams, u: WheelInputs) -> float:
    """The damper's coefficient [N s/m]: a controller's command (clipped at 0) while one is connected, else c_s."""
    return p.suspension_damping if u.damping is None else max(u.damping, 0.0)


class WheelOutputs(NamedTuple):
    """The unit's outputs; names are the FMI port names of SPEC §5."""

    Fx: float  # body-frame longitudinal force on the chassis [N]
    Fy: float  # body-frame lateral force on the chassis [N]
    Fz: float  # suspension force on the chassis, up positive [N]
    wheel_load: float  # W [N]
    sinkage: float  # z [m]
    slip: float  # s [-]
    slip_angle: float  # alpha [rad]
    omega: float  # [rad/s]
    traction: float  # H [N]
    Fx_gross: float  # [N]
    Fy_gross: float  # [N]
    Fx_wheel: float  # net, wheel frame [N]
    Fy_wheel: float  # net, wheel frame [N]
    Rc: float  # [N]
    Rb: float  # [N]
    drawbar_pull: float  # H - Rc - Rb [N]
    z_unsprung: float  # [m]
    contact_length: float  # [m]
    vz_unsprung: float  # [m/s]


OUTPUT_NAMES: tuple[str, ...] = WheelOutputs._fields
INPUT_NAMES: tuple[str, ...] = WheelInputs._fields
FORCE_INPUTS: tuple[str, ...] = ("hub_vx", "hub_vy", "steer", "terrain_z")  # the inputs Fx and Fy depend on, besides the state


def linearised_soil_stiffness(wheel_load: float, wheel_sinkage: float, soil: Soil) -> float:
    """dW/dz of Eq. 3.2 at a load: ((2n+1)/2) W/z [N/m] (SPEC §2 default of k_t)."""
    return (2.0 * soil.n + 1.0) / 2.0 * wheel_load / wheel_sinkage


def wheel_unit_defaults(
    n_wheels: int,
    *,
    sprung_mass: float = 4000.0,
    unsprung_mass: float = 100.0,
    gravity: float = 1.62,
    natural_frequency: float = 1.2,
    damping_ratio: float = 0.5,
    wheel_radius: float = 0.5,
    wheel_width: float = 0.4,
    soil: Soil | None = None,
    **overrides: float,
) -> WheelUnitParams:
    """Parameters of one unit of an ``n_wheels`` rover (SPEC §2, Eq. 5.4-5.5).

    The suspension is tuned per configuration on the sprung mass share
    m_sw = m_s/N; k_t defaults to the linearised soil stiffness at the static
    load. ``overrides`` replaces any field after the derivation.
    """
    if n_wheels < 2:
        raise ValueError(f"n_wheels must be at least 2, got {n_wheels}")
    soil = soil or Soil()
    m_sw = sprung_mass / n_wheels
    k_s = (2.0 * math.pi * natural_frequency) ** 2 * m_sw
    c_s = 2.0 * damping_ratio * math.sqrt(k_s * m_sw)
    sprung_load = m_sw * gravity
    w0 = sprung_load + unsprung_mass * gravity
    z0 = sinkage(w0, wheel_width, 2.0 * wheel_radius, soil)
    values = dict(
        unsprung_mass=unsprung_mass,
        wheel_radius=wheel_radius,
        wheel_width=wheel_width,
        spin_inertia=0.3 * unsprung_mass * wheel_radius**2,
        suspension_stiffness=k_s,
        suspension_damping=c_s,
        radial_stiffness=linearised_soil_stiffness(w0, z0, soil),
        sprung_load=sprung_load,
        gravity=gravity,
        soil=soil,
    )
    values.update(overrides)
    return WheelUnitParams(**values)


def suspension_force(p: WheelUnitParams, u: WheelInputs, z_u: float, vz_u: float) -> float:
    """Total suspension force on the chassis, up positive [N] (SPEC §3)."""
    return p.sprung_load - p.suspension_stiffness * (u.hub_z - z_u) - suspension_damping(p, u) * (u.hub_vz - vz_u)


def wheel_load(p: WheelUnitParams, terrain_z: float, z_u: float) -> float:
    """Vertical wheel load W (Eq. 2.43); 0 when the wheel has lifted off [N]."""
    w = p.static_wheel_load + p.radial_stiffness * (terrain_z - z_u)
    return w if w > 0.0 else 0.0


def to_wheel_frame(vx: float, vy: float, steer: float) -> tuple[float, float]:
    """Body-frame hub velocity rotated into the wheel frame of steering angle ``steer``."""
    c = math.cos(steer)
    s = math.sin(steer)
    return vx * c + vy * s, -vx * s + vy * c


def to_body_frame(fx_w: float, fy_w: float, steer: float) -> tuple[float, float]:
    """Wheel-frame force rotated into the body frame (Eq. 2.39)."""
    c = math.cos(steer)
    s = math.sin(steer)
    return fx_w * c - fy_w * s, fx_w * s + fy_w * c


def net_wheel_forces(patch: Contact, Fx_gross: float, Fy_gross: float, alpha: float, v_xw: float, v_eps: float,
                     direction: float | None = None) -> tuple[float, float]:
    """Net wheel-frame forces (Eq. 3.24-3.25) with resistances opposing the motion.

    The longitudinal resistance takes the sign of the travel direction through
    tanh(v/v_eps), so it vanishes at rest (or ``direction``, the transient
    model's state); the lateral bulldozing term uses the signed sin(alpha)
    (SPEC §3 decision) so it opposes sliding either way.
    """
    rb = patch.bulldozing_resistance
    if direction is None:
        direction = math.tanh(v_xw / v_eps)
    fx = Fx_gross - (patch.compaction_resistance + rb * math.cos(alpha)) * direction
    fy = Fy_gross + rb * math.sin(alpha)
    return fx, fy


# --- the Wong–Reece soil model (SPEC §10) -------------------------------------

_TABLES: dict[tuple, ContactTable] = {}  # one per wheel and soil: the identical wheels of a rover share it
TABLE_LOAD_RANGE = 4.0  # the table covers loads up to this many static loads; beyond, the sinkage is solved exactly


def wong_reece_table(p: WheelUnitParams) -> ContactTable:
    """The contact table of this wheel on its soil (built on first use, ~0.3 s)."""
    key = (p.wheel_radius, p.wheel_width, p.soil, p.wong_reece, p.static_wheel_load)
    table = _TABLES.get(key)
    if table is None:
        table = _TABLES[key] = ContactTable(p.wheel_radius, p.wheel_width, p.soil, TABLE_LOAD_RANGE * p.static_wheel_load, p.wong_reece)
    return table


def _wong_reece_forces(p: WheelUnitParams, load: float, rim_speed: float, v_xw: float) -> tuple[float, float, float, float]:
    """(sinkage, F_x,gross = T_s / r, DP, dF_x,gross / d(r w)) in the wheel frame, either way of travel:
    backwards the model is mirrored (the slip and the forces change sign).

    At s = 0 the model's shear, and with it T_s, is not zero (the rim's geometry shears the soil
    as it rolls): a torque resisting the rolling. Like §3's resistances it fades as
    tanh(V / v_eps) with V = max(|r w|, |v|) when nothing moves, or a wheel at rest would be
    spun backwards by the soil."""
    v_eps = p.v_eps
    s = slip_ratio(rim_speed, v_xw, v_eps)
    sign = -1.0 if v_xw < 0.0 or (v_xw == 0.0 and rim_speed < 0.0) else 1.0
    table = wong_reece_table(p)
    z, pull, torque, _, dtorque = table.contact(load, sign * s)
    rolling = table.rolling_torque(load)
    moving = max(abs(rim_speed), abs(v_xw)) / v_eps
    still = 1.0 - math.tanh(moving)
    r = p.wheel_radius
    slope = dtorque * slip_ratio_and_partials(rim_speed, v_xw, v_eps)[1]
    if moving < 20.0 and abs(rim_speed) >= abs(v_xw):  # d still / d(r w), where V is the rim speed
        slope += rolling * still * (2.0 - still) / v_eps * (1.0 if rim_speed >= 0.0 else -1.0) * sign  # tanh' = 1 - tanh^2
    torque -= rolling * still
    pull -= rolling / r * still
    return z, sign * torque / r, sign * pull, slope / r


def wheel_contact(p: WheelUnitParams, load: float) -> Contact:
    """The load-dependent contact the spin update needs: §3's, or for Wong–Reece a patch whose
    shear capacity bounds T_s / r at this load (its slip-dependent rest comes from the table)."""
    if p.soil_model == "thesis":
        return contact(load, p.wheel_radius, p.wheel_width, p.soil)
    if load <= 0.0:
        return NO_CONTACT
    table = wong_reece_table(p)
    bound = max(abs(table.contact(load, 1.0)[2]), abs(table.contact(load, -1.0)[2])) / p.wheel_radius
    return Contact(load, 0.0, 0.0, 0.0, 1.5 * bound, 0.0, 0.0)


def gross_and_derivative(p: WheelUnitParams, patch: Contact, rim_speed: float, v_xw: float, v_yw: float) -> tuple[float, float]:
    """F_x,gross [N] and its derivative in the rim speed [N s/m] of the unit's soil model."""
    if p.soil_model == "thesis":
        return Fx_gross_and_derivative(patch, rim_speed, v_xw, v_yw, p.soil, p.v_eps)
    if patch.wheel_load <= 0.0:
        return 0.0, 0.0
    _, force, _, slope = _wong_reece_forces(p, patch.wheel_load, rim_speed, v_xw)
    return force, slope


def _wong_reece_outputs(p: WheelUnitParams, x: WheelState, u: WheelInputs, fz: float, load: float) -> WheelOutputs:
    """The outputs with SPEC §10's longitudinal forces: F_x,net = DP away from rest (the motion
    resistance T_s / r - DP fading with tanh(v / v_eps) at rest, as §3's resistances do); the
    lateral force of §3 on this contact. ``Rc`` is that motion resistance, ``Rb`` Eq. 3.17 at this sinkage."""
    z_u, vz_u, omega = x[:3]
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    rim_speed = p.wheel_radius * omega
    if load > 0.0:
        z, f_gross, pull, _ = _wong_reece_forces(p, load, rim_speed, v_xw)
        patch = contact_at_sinkage(load, z, p.wheel_radius, p.wheel_width, p.soil)
    else:
        f_gross = pull = 0.0
        patch = NO_CONTACT
    tr = traction(patch, rim_speed, v_xw, v_yw, p.soil, p.v_eps)
    resistance = abs(f_gross - pull)
    fx_w = f_gross - resistance * math.tanh(v_xw / p.v_eps)
    fy_w = tr.Fy_gross + patch.bulldozing_resistance * math.sin(tr.slip_angle)
    fx, fy = to_body_frame(fx_w, fy_w, u.steer)
    return WheelOutputs(
        fx, fy, fz, load, patch.sinkage, tr.slip, tr.slip_angle, omega, math.hypot(f_gross, tr.Fy_gross), f_gross, tr.Fy_gross,
        fx_w, fy_w, resistance, patch.bulldozing_resistance, pull, z_u, patch.contact_length, vz_u,
    )


def outputs(p: WheelUnitParams, x: WheelState, u: WheelInputs, patch: Contact | None = None) -> WheelOutputs:
    """All outputs of the unit at state ``x`` under inputs ``u``.

    ``patch`` may carry a contact computed before; it is used only if its load
    is this state's.
    """
    z_u, vz_u, omega, shear_x, shear_y, sigma = x
    fz = suspension_force(p, u, z_u, vz_u)
    load = wheel_load(p, u.terrain_z, z_u)
    if p.soil_model == "wong_reece":
        return _wong_reece_outputs(p, x, u, fz, load)
    if patch is None or patch.wheel_load != load:
        patch = contact(load, p.wheel_radius, p.wheel_width, p.soil)
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    rim_speed = p.wheel_radius * omega
    if p.transient_slip:
        rates = shear_rates(rim_speed, v_xw, v_yw, shear_x, shear_y, patch.contact_length, p.v_eps)
        damping = shear_damping(patch, p.soil, p.spin_inertia, p.wheel_radius, p.shear_damping_ratio)
        tr = Traction(slip_ratio(rim_speed, v_xw, p.v_eps), slip_angle(v_xw, v_yw, p.v_eps),
                      *traction_from_shear(patch, shear_x, shear_y, p.soil, rates, damping))
        fx_w, fy_w = net_wheel_forces(patch, tr.Fx_gross, tr.Fy_gross, tr.slip_angle, v_xw, p.v_eps, sigma)
        fx_w -= resistance_damping(patch, p.static_wheel_load, p.gravity, p.shear_damping_ratio) * (v_xw - abs(v_xw) * sigma)
    else:
        tr = traction(patch, rim_speed, v_xw, v_yw, p.soil, p.v_eps)
        fx_w, fy_w = net_wheel_forces(patch, tr.Fx_gross, tr.Fy_gross, tr.slip_angle, v_xw, p.v_eps)
    return _assembled_outputs(x, fz, patch, tr, fx_w, fy_w, u.steer)


def _assembled_outputs(x: WheelState, fz: float, patch: Contact, tr: Traction, fx_w: float, fy_w: float, steer: float) -> WheelOutputs:
    """The outputs from the wheel-frame forces, turned into the body frame by the steering angle."""
    rc = patch.compaction_resistance
    rb = patch.bulldozing_resistance
    fx, fy = to_body_frame(fx_w, fy_w, steer)
    return WheelOutputs(
        fx, fy, fz, patch.wheel_load, patch.sinkage, tr.slip, tr.slip_angle, x[2],
        tr.gross_traction, tr.Fx_gross, tr.Fy_gross, fx_w, fy_w, rc, rb,
        tr.gross_traction - rc - rb, x[0], patch.contact_length, x[1],
    )


class HubSensitivity(NamedTuple):
    """How the body-frame forces on the chassis follow the hub velocity over a step [N s/m]."""

    dFx_dvx: float
    dFx_dvy: float
    dFy_dvx: float
    dFy_dvy: float


SENSITIVITY_NAMES: tuple[str, ...] = HubSensitivity._fields
_NO_SENSITIVITY = HubSensitivity(0.0, 0.0, 0.0, 0.0)
_PERTURBATION = 1e-7  # of the speed scale max(|v|, |r w|, v_eps), for the forward differences


def hub_sensitivity(p: WheelUnitParams, x: WheelState, u: WheelInputs, h: float, patch: Contact | None = None) -> HubSensitivity:
    """d(Fx, Fy)/d(hub_vx, hub_vy) of the unit at ``x`` under ``u``, averaged over a step ``h`` [s].

    A chassis that applies the forces' linear law F = F0 + D v_hub within its
    step treats the wheel's damping of the hub motion implicitly. Below v_eps
    that damping is the stiffest coupling of the rover (~1e6 N s/m per wheel:
    §3's regularised slip ratio and slip angle), and held forces then make the
    co-simulation oscillate from step to step unless the step is below ~1 ms.

    With the steady slip models the spin follows a change of the hub velocity,
    J dw/dt = T - r F_x,gross(w, v), at the rate k = r dF_x,gross/dw / J: from
    the force change at a fixed spin it relaxes towards the one at the shifted
    spin equilibrium, and over a step the mean is 1 - (1 - e^-kh)/(kh) of the
    way (at rest k ~ 3e4 1/s: nearly all of it; rolling at 10 km/h ~60 1/s).
    The transient model's forces follow the shear states, so only their
    direct dependence on the hub velocity counts. §3's soil has its derivatives
    in closed form (:func:`~wheel_fmu.soil.traction_and_partials`); the other models
    take forward differences of :func:`outputs`. Where the forces have a kink,
    the derivative is the one on the side of an increase.
    """
    return outputs_and_sensitivity(p, x, u, h, patch)[1]


def outputs_and_sensitivity(p: WheelUnitParams, x: WheelState, u: WheelInputs, h: float,
                            patch: Contact | None = None) -> tuple[WheelOutputs, HubSensitivity]:
    """:func:`outputs` and :func:`hub_sensitivity` at once (for §3's steady model, one pass of the traction)."""
    if p.soil_model != "thesis" or p.transient_slip:
        out = outputs(p, x, u, patch)
        if out.wheel_load <= 0.0:
            return out, _NO_SENSITIVITY
        return out, _relaxed(p, h, *_difference_partials(p, x, u, patch, out))
    z_u, vz_u, omega = x[0], x[1], x[2]
    fz = suspension_force(p, u, z_u, vz_u)
    load = wheel_load(p, u.terrain_z, z_u)
    if patch is None or patch.wheel_load != load:
        patch = contact(load, p.wheel_radius, p.wheel_width, p.soil)
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    tr, d = traction_and_partials(patch, p.wheel_radius * omega, v_xw, v_yw, p.soil, p.v_eps)
    fx_w, fy_w = net_wheel_forces(patch, tr.Fx_gross, tr.Fy_gross, tr.slip_angle, v_xw, p.v_eps)
    out = _assembled_outputs(x, fz, patch, tr, fx_w, fy_w, u.steer)
    if load <= 0.0:
        return out, _NO_SENSITIVITY
    return out, _relaxed(p, h, *_closed_form_partials(p, patch, tr, d, v_xw, u.steer))


def _closed_form_partials(p: WheelUnitParams, patch: Contact, tr: Traction, d: TractionPartials, v_xw: float,
                          steer: float) -> tuple[tuple[float, float, float, float], tuple[float, float], tuple[float, float], float]:
    """The arguments of :func:`_relaxed` from the traction's derivatives ``d``: the wheel frame's derivatives A,
    rows fx_w, fy_w (Eq. 3.24-3.25), columns v_xw, v_yw; the body-frame forces are those turned by the steering
    angle, F = R F_w, and v_w = R^T v: their derivative is R A R^T."""
    r, v_eps = p.wheel_radius, p.v_eps
    rb = patch.bulldozing_resistance
    sin_a, cos_a = math.sin(tr.slip_angle), math.cos(tr.slip_angle)
    direction = math.tanh(v_xw / v_eps)
    a11 = d.dFx_dvx + rb * sin_a * d.dalpha_dvx * direction - (patch.compaction_resistance + rb * cos_a) * (1.0 - direction * direction) / v_eps
    a12 = d.dFx_dvy + rb * sin_a * d.dalpha_dvy * direction
    a21 = d.dFy_dvx + rb * cos_a * d.dalpha_dvx
    a22 = d.dFy_dvy + rb * cos_a * d.dalpha_dvy
    c, s = math.cos(steer), math.sin(steer)
    b11, b12, b21, b22 = a11 * c - a12 * s, a11 * s + a12 * c, a21 * c - a22 * s, a21 * s + a22 * c  # A R^T
    fixed = (c * b11 - s * b21, c * b12 - s * b22, s * b11 + c * b21, s * b12 + c * b22)
    by_spin = (r * (c * d.dFx_drim - s * d.dFy_drim), r * (s * d.dFx_drim + c * d.dFy_drim))
    gross_by_v = (d.dFx_dvx * c - d.dFx_dvy * s, d.dFx_dvx * s + d.dFx_dvy * c)
    return fixed, by_spin, gross_by_v, r * d.dFx_drim


def _relaxed(p: WheelUnitParams, h: float, fixed: tuple[float, float, float, float], by_spin: tuple[float, float] | None,
             gross_by_v: tuple[float, float], gross_spin: float) -> HubSensitivity:
    """The sensitivity over a step ``h`` from the forces' derivatives at a fixed spin ``fixed``, in the
    spin ``by_spin`` (None: the forces do not follow the spin's relaxation), and F_x,gross's in the hub
    velocity ``gross_by_v`` and the spin ``gross_spin`` (see :func:`hub_sensitivity`)."""
    d = list(fixed)
    rate = p.wheel_radius * gross_spin / p.spin_inertia * h if by_spin is not None else 0.0
    if rate > 1e-9:
        share = 1.0 - (1.0 - math.exp(-rate)) / rate if rate > 1e-4 else 0.5 * rate
        shift_vx = -gross_by_v[0] / gross_spin  # d w_eq / d v
        shift_vy = -gross_by_v[1] / gross_spin
        fx_spin = share * by_spin[0]
        fy_spin = share * by_spin[1]
        d[0] += fx_spin * shift_vx
        d[1] += fx_spin * shift_vy
        d[2] += fy_spin * shift_vx
        d[3] += fy_spin * shift_vy
    return HubSensitivity(*d)


def _difference_partials(p: WheelUnitParams, x: WheelState, u: WheelInputs, patch: Contact | None,
                         out: WheelOutputs) -> tuple[tuple[float, float, float, float], tuple[float, float] | None, tuple[float, float], float]:
    """The arguments of :func:`_relaxed` by forward differences of :func:`outputs` (the spin's part None
    for the transient model, whose forces follow their shear states)."""
    scale = _PERTURBATION * max(abs(u.hub_vx), abs(u.hub_vy), abs(p.wheel_radius * x.omega), p.v_eps)
    at_vx = outputs(p, x, u._replace(hub_vx=u.hub_vx + scale), patch)
    at_vy = outputs(p, x, u._replace(hub_vy=u.hub_vy + scale), patch)
    fixed = ((at_vx.Fx - out.Fx) / scale, (at_vy.Fx - out.Fx) / scale, (at_vx.Fy - out.Fy) / scale, (at_vy.Fy - out.Fy) / scale)
    gross_by_v = ((at_vx.Fx_gross - out.Fx_gross) / scale, (at_vy.Fx_gross - out.Fx_gross) / scale)
    if p.transient_slip:
        return fixed, None, gross_by_v, 0.0
    spin = scale / p.wheel_radius
    at_spin = outputs(p, x._replace(omega=x.omega + spin), u, patch)
    return fixed, ((at_spin.Fx - out.Fx) / spin, (at_spin.Fy - out.Fy) / spin), gross_by_v, (at_spin.Fx_gross - out.Fx_gross) / spin


def derivative(p: WheelUnitParams, x: WheelState, u: WheelInputs, out: WheelOutputs | None = None) -> tuple[float, ...]:
    """Time derivative of the :func:`state_size` integrated states (SPEC §3, §11):
    (dz_u/dt, dvz_u/dt, domega/dt[, dj_x/dt, dj_y/dt]).

    Pass ``out = outputs(p, x, u)`` when it is at hand, to skip recomputing it.
    """
    if out is None:
        out = outputs(p, x, u)
    rates = (
        x[1],
        (out.wheel_load - out.Fz) / p.unsprung_mass - normal_gravity(p, u),
        (u[5] - p.wheel_radius * out.Fx_gross) / p.spin_inertia,
    )
    if not p.transient_slip:
        return rates
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    shear = shear_rates(p.wheel_radius * x.omega, v_xw, v_yw, x.shear_x, x.shear_y, out.contact_length, p.v_eps)
    return rates + shear + (resistance_direction_rate(x.resistance_direction, v_xw, out.contact_length),)


# --- implicit integration over a communication step -------------------------

_NEWTON_ACCEPT = 1e-7  # relative Newton correction below which the iterate is taken

_PROPAGATORS: dict[tuple[float, float, float, float], tuple[float, float, float, float, float, float]] = {}


def _oscillator_propagator(k: float, c: float, m: float, h: float) -> tuple[float, float, float, float, float, float]:
    """The coefficients of e^{A h} for m z'' + c z' + k z = f, k > 0: (e^{a h}, C, S, a, -k/m, -c/m - a),
    e^{At} = e^{at} [C I + S (A - a I)] with A = [[0, 1], [-k/m, -c/m]]. A steady roll steps the same
    oscillator over the same lengths again and again: they are kept (the last few hundred)."""
    key = (k, c, m, h)
    found = _PROPAGATORS.get(key)
    if found is not None:
        return found
    a = -c / (2.0 * m)
    disc = a * a - k / m
    if disc > 0.0:
        beta = math.sqrt(disc)
        cs = math.cosh(beta * h)
        sn = math.sinh(beta * h) / beta
    elif disc < 0.0:
        beta = math.sqrt(-disc)
        cs = math.cos(beta * h)
        sn = math.sin(beta * h) / beta
    else:
        cs = 1.0
        sn = h
    if len(_PROPAGATORS) >= 256:  # adaptive steps take ever new lengths
        _PROPAGATORS.clear()
    found = _PROPAGATORS[key] = (math.exp(a * h), cs, sn, a, -k / m, -c / m - a)
    return found


def _linear_oscillator_step(z0: float, w0: float, k: float, c: float, m: float, f: float, h: float) -> tuple[float, float]:
    """Exact solution after ``h`` of m z'' + c z' + k z = f, k > 0 (any h, no stability limit)."""
    z_eq = f / k
    y1 = z0 - z_eq
    y2 = w0
    if y1 == 0.0 and y2 == 0.0:  # at rest in its equilibrium: stays there
        return z0, w0
    e, cs, sn, a, stiffness, damping = _oscillator_propagator(k, c, m, h)
    z1 = e * (cs * y1 + sn * (-a * y1 + y2))
    w1 = e * (cs * y2 + sn * (stiffness * y1 + damping * y2))
    return z_eq + z1, w1


class _VerticalMotion:
    """The unsprung mass under held hub inputs ``u``: linear within a contact mode (ground contact or
    lifted), each mode integrated exactly, the mode being the one consistent with the load at the
    end of the step."""

    __slots__ = ("p", "terrain_z", "modes", "c", "m")

    def __init__(self, p: WheelUnitParams, u: WheelInputs) -> None:
        m = self.m = p.unsprung_mass
        g_z = normal_gravity(p, u)
        k_s = p.suspension_stiffness
        c = self.c = suspension_damping(p, u)
        base = k_s * u.hub_z + c * u.hub_vz
        f_contact = base + p.radial_stiffness * u.terrain_z
        if g_z != p.gravity:  # W_0 holds m_u g, the weight is m_u g_z
            f_contact += m * (p.gravity - g_z)
        self.p = p
        self.terrain_z = u.terrain_z
        self.modes = ((k_s, base - p.sprung_load - m * g_z), (k_s + p.radial_stiffness, f_contact))  # (k, f), lifted and in contact

    def step(self, z0: float, w0: float, h: float) -> tuple[float, float]:
        """(z_u, vz_u) after ``h`` [s] from (``z0``, ``w0``)."""
        p, terrain_z = self.p, self.terrain_z
        start_contact = wheel_load(p, terrain_z, z0) > 0.0
        z1, w1 = self._solve(start_contact, z0, w0, h)
        if (wheel_load(p, terrain_z, z1) > 0.0) != start_contact:
            z_alt, w_alt = self._solve(not start_contact, z0, w0, h)
            if (wheel_load(p, terrain_z, z_alt) > 0.0) != start_contact:
                z1, w1 = z_alt, w_alt
        return z1, w1

    def _solve(self, in_contact: bool, z0: float, w0: float, h: float) -> tuple[float, float]:
        k, f = self.modes[in_contact]
        if k <= 0.0:
            # no spring at all: constant acceleration under the damper, explicit in w
            acc = (f - self.c * w0) / self.m
            return z0 + h * w0 + 0.5 * h * h * acc, w0 + h * acc
        return _linear_oscillator_step(z0, w0, k, self.c, self.m, f, h)


def _spin_step(
    p: WheelUnitParams, omega0: float, patch: Contact, v_xw: float, v_yw: float, torque: float, h: float, guess: float | None = None
) -> tuple[float, float]:
    """Backward-Euler update of J w' = T - r F_x,gross(w) with the hub velocity held.

    The wheel spin is stiff (time constant ~2 ms at 1 km/h, -> 0 at rest), so
    the update is implicit: G(w) = w - w0 - h/J (T - r F(w)) = 0, solved by
    Newton's method inside the bracket that |F| <= A c + W tan(phi) gives, with
    bisection as the fallback. G is non-decreasing in w, so the root is unique.
    ``guess`` is where the iteration starts (default ``omega0``). Returns the
    root and G'(root) = 1 + h r^2 F'/J, the stiffness of the step.
    """
    r = p.wheel_radius
    gain = h / p.spin_inertia
    bound = gain * r * patch.shear_capacity
    free = omega0 + gain * torque
    if bound == 0.0:
        return free, 1.0
    lo = free - bound
    hi = free + bound
    w = min(max(omega0 if guess is None else guess, lo), hi)
    for _ in range(60):
        F, dF = gross_and_derivative(p, patch, r * w, v_xw, v_yw)
        G = w - free + gain * r * F
        slope = 1.0 + gain * r * r * dF
        if G > 0.0:
            hi = w
        elif G < 0.0:
            lo = w
        else:
            return w, slope
        newton = G / slope
        if abs(newton) <= _NEWTON_ACCEPT * (1.0 + abs(w)):
            # quadratic convergence: the next correction would be ~1e-14
            return w - newton, slope
        w -= newton
        if not lo < w < hi:
            w = 0.5 * (lo + hi)
    return w, slope


RAMP_SPEEDS = 20.0  # no ramp below this many v_eps of hub speed (see hub_acceleration)


def hub_acceleration(p: WheelUnitParams, held: tuple[float, float], before: tuple[tuple[float, float], float] | None,
                     h: float) -> tuple[float, float]:
    """(d hub_vx/dt, d hub_vy/dt) [m/s^2] over a step ``h`` [s] for :func:`advance`'s ramp.

    ``held`` is the hub velocity (v_x, v_y) [m/s] set for this step, ``before`` the one set
    for the step before and that step's length (None: no step before). The held values are
    a master's means over consecutive steps, so their difference over the distance of the
    mid-steps is the acceleration. A held velocity would let the stiff spin settle on the
    mean, not on the velocity at the end of the step, and bias the traction by the slope
    times half a step. Below ``RAMP_SPEEDS`` v_eps the rover creeps, the regularised slip
    is stiff and the difference of two held values is noise: no ramp there.
    """
    if before is None:
        return 0.0, 0.0
    (vx0, vy0), h0 = before
    if min(abs(held[0]), abs(vx0)) <= RAMP_SPEEDS * p.v_eps:
        return 0.0, 0.0
    span = 0.5 * (h0 + h)
    return (held[0] - vx0) / span, (held[1] - vy0) / span


def hub_velocity_path(p: WheelUnitParams, now: tuple[float, float], before: tuple[tuple[float, float], float] | None,
                      h: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The hub velocity over a step ``h`` [s] from its values at the communication points: (the mean
    (v_x, v_y) [m/s], the ramp (d hub_vx/dt, d hub_vy/dt) [m/s^2]) for :func:`advance`.

    ``now`` is the velocity set at the start of the step, ``before`` the one set a step
    earlier and that step's length (None: no step before: held). Rolling, it is extrapolated
    linearly from ``now``, as a master's linear predictor would, and ramped (see
    :func:`hub_acceleration`). Where the rover creeps (below ``RAMP_SPEEDS`` v_eps) it ramps
    from ``before`` to ``now`` instead: an extrapolated velocity there feeds a step-to-step
    oscillation of the regularised, stiff slip, and a held one jumps at every communication
    point, which the spin (time constant ~35 us) answers with a transient its substeps must
    resolve. The transient model holds its extrapolated mean (see :func:`advance`).
    """
    if before is None or h <= 0.0:
        return now, (0.0, 0.0)
    (vx0, vy0), h0 = before
    if not p.transient_slip and min(abs(now[0]), abs(vx0)) <= RAMP_SPEEDS * p.v_eps:
        return (0.5 * (vx0 + now[0]), 0.5 * (vy0 + now[1])), ((now[0] - vx0) / h, (now[1] - vy0) / h)
    slope = ((now[0] - vx0) / h0, (now[1] - vy0) / h0)
    mean = (now[0] + 0.5 * h * slope[0], now[1] + 0.5 * h * slope[1])
    return mean, ((0.0, 0.0) if p.transient_slip else slope)


# Alexander's two-stage SDIRK: L-stable, second order, stiffly accurate.
_GAMMA = 1.0 - math.sqrt(0.5)
_STIFF_SUBSTEP = 10.0  # 1 + gamma dt r^2 F'/J above which a substep is checked against backward Euler too


class StepResult(NamedTuple):
    state: WheelState
    substep: float  # internal step to try first in the next call [s]
    patch: Contact | None = None  # the contact at the end of the step, for :func:`outputs`


def advance(
    p: WheelUnitParams, x: WheelState, u: WheelInputs, h: float, substep: float = 0.0, patch: Contact | None = None,
    hub_acceleration: tuple[float, float] = (0.0, 0.0),
) -> StepResult:
    """The state after a communication step ``h`` [s] with the inputs held.

    The unsprung mass is integrated exactly (:class:`_VerticalMotion`). The
    spin uses an L-stable second-order SDIRK method whose embedded first-order
    solution gives the local error; internal substeps adapt to keep it within
    ``spin_tolerance``, so a steady roll takes one substep per communication
    step and a transient as many as it needs. ``substep`` is the step to try
    first (the ``substep`` of the previous call's result; 0: try ``h``), and
    ``patch`` the contact of the previous call's result, reused while the load
    stays the same. ``hub_acceleration`` (d hub_vx/dt, d hub_vy/dt [m/s^2]) ramps
    the hub velocity through its value in ``u`` at mid-step, for the spin to
    follow it. The transient slip model holds it: ramped, its 6-wheel motor loss
    parted from its reference by 0.19 % of v_x's range at 5 ms (0.15 % allowed).
    """
    if h <= 0.0:
        return StepResult(x, substep, patch)
    if p.transient_slip:
        return _advance_transient(p, x, u, h, substep, patch)
    ax, ay = hub_acceleration
    ramp = ax != 0.0 or ay != 0.0
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    elapsed = [0.0]

    def velocity(at: float) -> tuple[float, float]:
        if not ramp:
            return v_xw, v_yw
        lag = at - 0.5 * h
        return to_wheel_frame(u.hub_vx + ax * lag, u.hub_vy + ay * lag, u.steer)

    r = p.wheel_radius
    rtol = p.spin_tolerance
    atol = rtol * p.v_eps / r
    state = list(x[:3])  # z_u, vz_u, omega
    cache = [patch]  # a steady roll keeps the load, and with it the contact patch, unchanged
    vertical = _VerticalMotion(p, u)

    def attempt(dt: float):
        z_u, vz_u, omega = state
        gdt = _GAMMA * dt
        z_g, _ = vertical.step(z_u, vz_u, gdt)
        z_1, vz_1 = vertical.step(z_u, vz_u, dt)
        load_g = wheel_load(p, u.terrain_z, z_g)
        load_1 = wheel_load(p, u.terrain_z, z_1)
        patch = cache[0]
        if patch is None or patch.wheel_load != load_g:
            patch = wheel_contact(p, load_g)
        patch_g = patch
        if patch.wheel_load != load_1:
            patch = wheel_contact(p, load_1)
        cache[0] = patch
        stage1, _ = _spin_step(p, omega, patch_g, *velocity(elapsed[0] + gdt), u.torque, gdt)
        k1 = (stage1 - omega) / gdt
        base = omega + (1.0 - _GAMMA) * dt * k1
        omega_1, stiffness = _spin_step(p, base, patch, *velocity(elapsed[0] + dt), u.torque, gdt, guess=base + gdt * k1)
        # the embedded first-order solution omega + dt k1 is explicit-like: on a
        # stiff spin it overestimates the error by about (1 - gamma dt f'),
        # which the filter of Hairer & Wanner (IV.8) divides out
        scale = atol + rtol * max(abs(omega), abs(omega_1))
        ratio = abs(omega_1 - omega - dt * k1) / stiffness / scale
        if ratio > 1.0 and stiffness > _STIFF_SUBSTEP:
            # Far past the spin's time constant the filtered estimate still sees the decay of a
            # shifted equilibrium (a rover creeping: tau ~ 35 us), and shorter substeps make it
            # worse; backward Euler, L-stable too, takes the measure of what the decay leaves.
            omega_be, _ = _spin_step(p, omega, patch, *velocity(elapsed[0] + dt), u.torque, dt, guess=omega_1)
            ratio = min(ratio, abs(omega_1 - omega_be) / scale)

        def commit() -> None:
            state[:] = (z_1, vz_1, omega_1)
            elapsed[0] += dt

        return ratio, commit

    hint = _substeps(h, substep, p.max_substep, attempt)
    return StepResult(WheelState(*state), hint, cache[0])


def _substeps(h: float, substep: float, max_substep: float, attempt) -> float:
    """Cover a communication step ``h`` with adaptive internal steps; returns the one to try first next time.

    ``attempt(dt)`` tries a step of ``dt`` from the state reached so far and
    returns its error ratio (at most 1: accepted) and a function that makes it
    the new state. ``substep`` is the step to try first (0: ``h``),
    ``max_substep`` a cap (0: none).
    """
    dt_cap = max_substep if max_substep > 0.0 else h
    dt = min(substep if substep > 0.0 else h, dt_cap, h)
    dt_min = 1e-9 * h
    t = 0.0
    while True:
        remaining = h - t
        planned = dt
        last = dt >= remaining * (1.0 - 1e-12)
        if last:
            dt = remaining
        ratio, commit = attempt(dt)
        factor = min(4.0, max(0.2, 0.9 / math.sqrt(ratio))) if ratio > 0.0 else 4.0
        if ratio <= 1.0 or dt <= dt_min:
            commit()
            t += dt
            if last:
                # a step cut short to land on h says little about the next one
                hint = max(dt * factor, planned) if dt < planned else dt * factor
                return min(hint, dt_cap)
        dt = min(max(dt * factor, dt_min), dt_cap)


# Verwer et al.'s ROS2: a two-stage L-stable Rosenbrock method with an embedded first-order solution.
_ROS2_GAMMA = 1.0 + math.sqrt(0.5)


def _solve3(m: list[list[float]], b: list[float]) -> list[float]:
    """m x = b for a 3 x 3 system, Gaussian elimination with partial pivoting."""
    a = [row[:] + [v] for row, v in zip(m, b)]
    for col in range(3):
        pivot = max(range(col, 3), key=lambda r: abs(a[r][col]))
        a[col], a[pivot] = a[pivot], a[col]
        for r in range(col + 1, 3):
            f = a[r][col] / a[col][col]
            for c in range(col, 4):
                a[r][c] -= f * a[col][c]
    x = [0.0, 0.0, 0.0]
    for r in (2, 1, 0):
        x[r] = (a[r][3] - sum(a[r][c] * x[c] for c in range(r + 1, 3))) / a[r][r]
    return x


def _ros2_step(rates, y: list[float], dt: float, scales: tuple[float, ...], rtol: float) -> tuple[list[float], float]:
    """One ROS2 step of ``dt`` from ``y``: the new state and its error ratio (<= 1: within tolerance).

    ``rates(y, stage)`` gives dy/dt at the start (stage 0) or the end (stage 1) of
    the step; the Jacobian is taken by forward differences at the start.
    """
    n = len(y)
    f0 = rates(y, 0)
    jacobian = [[0.0] * n for _ in range(n)]
    for c in range(n):
        delta = 1e-7 * max(abs(y[c]), scales[c] / rtol)
        probe = y[:]
        probe[c] += delta
        fc = rates(probe, 0)
        for row in range(n):
            jacobian[row][c] = (fc[row] - f0[row]) / delta
    gdt = _ROS2_GAMMA * dt
    m = [[(1.0 if i == k else 0.0) - gdt * jacobian[i][k] for k in range(n)] for i in range(n)]
    k1 = _solve3(m, f0)
    f1 = rates([a + dt * b for a, b in zip(y, k1)], 1)
    k2 = _solve3(m, [a - 2.0 * b for a, b in zip(f1, k1)])
    y_1 = [a + dt * (1.5 * b + 0.5 * c) for a, b, c in zip(y, k1, k2)]
    ratio = max(abs(0.5 * dt * (a + b)) / (sc + rtol * max(abs(ya), abs(yb))) for a, b, sc, ya, yb in zip(k1, k2, scales, y, y_1))
    return y_1, ratio


def _advance_transient(p: WheelUnitParams, x: WheelState, u: WheelInputs, h: float, substep: float, patch: Contact | None) -> StepResult:
    """:func:`advance` for the transient slip model: spin and shear displacements (SPEC §11)
    by ROS2 with adaptive substeps (the same tolerances as the steady spin, the
    displacements to ``spin_tolerance`` of the contact length), the resistance
    direction and the unsprung mass exactly (inputs held)."""
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    r, inertia, soil, v_eps = p.wheel_radius, p.spin_inertia, p.soil, p.v_eps
    rtol = p.spin_tolerance
    state = list(x)  # z_u, vz_u, omega, shear_x, shear_y, sigma
    cache = [patch]
    vertical = _VerticalMotion(p, u)

    def attempt(dt: float):
        z_u, vz_u = state[0], state[1]
        z_1, vz_1 = vertical.step(z_u, vz_u, dt)
        load_0 = wheel_load(p, u.terrain_z, z_u)
        patch = cache[0]
        if patch is None or patch.wheel_load != load_0:
            patch = cache[0] = contact(load_0, r, p.wheel_width, soil)
        load_1 = wheel_load(p, u.terrain_z, z_1)
        patch_1 = patch if patch.wheel_load == load_1 else contact(load_1, r, p.wheel_width, soil)
        stages = [(q, shear_damping(q, soil, inertia, r, p.shear_damping_ratio)) for q in (patch, patch_1)]

        def rates(y: list[float], stage: int) -> list[float]:
            q, damping = stages[stage]
            dj = shear_rates(r * y[0], v_xw, v_yw, y[1], y[2], q.contact_length, v_eps)
            _, fx, _ = traction_from_shear(q, y[1], y[2], soil, dj, damping)
            return [(u.torque - r * fx) / inertia, dj[0], dj[1]]

        length = max(patch.contact_length, patch_1.contact_length, 1e-3)
        y_1, ratio = _ros2_step(rates, state[2:5], dt, (rtol * v_eps / r, rtol * length, rtol * length), rtol)

        def commit() -> None:
            sigma_1 = resistance_direction(state[5], v_xw, 0.5 * (patch.contact_length + patch_1.contact_length), dt)
            state[:] = [z_1, vz_1, *y_1, sigma_1]
            cache[0] = patch_1

        return ratio, commit

    hint = _substeps(h, substep, p.max_substep, attempt)
    return StepResult(WheelState(*state), hint, cache[0])


class StaticPoint(NamedTuple):
    """The unit rolling steadily at its static load (thesis §5.1, Table 5.4)."""

    wheel_load: float  # W_0 [N]
    sinkage: float  # [m]
    entry_angle: float  # [rad]
    contact_length: float  # [m]
    Rc: float  # [N]
    Rb: float  # [N]
    minimum_torque: float  # T_min = r (R_c + R_b) [N m] (Eq. 3.26, alpha = 0)


def static_operating_point(p: WheelUnitParams) -> StaticPoint:
    """Sinkage, resistances and the steady driving torque at the static load."""
    patch = contact(p.static_wheel_load, p.wheel_radius, p.wheel_width, p.soil)
    rc = patch.compaction_resistance
    rb = patch.bulldozing_resistance
    return StaticPoint(patch.wheel_load, patch.sinkage, patch.entry_angle, patch.contact_length, rc, rb, p.wheel_radius * (rc + rb))
