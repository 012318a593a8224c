"""The wheel's forces: suspension, wheel load and contact patch, traction and resistances, the
outputs of a state, and the state's rates (model §3, §10). Standard library only."""

from __future__ import annotations

import math
from typing import NamedTuple

from .soil import (
    NO_CONTACT,
    Contact,
    Fx_gross_and_derivative,
    Traction,
    contact,
    contact_at_sinkage,
    slip_angle,
    slip_ratio,
    slip_ratio_and_partials,
    traction,
)
from .transient import (
    resistance_damping,
    resistance_direction_rate,
    shear_damping,
    shear_rates,
    traction_from_shear,
)
from .types import WheelInputs, WheelOutputs, WheelState, WheelUnitParams, normal_gravity, suspension_damping
from .wong_reece import ContactTable


def suspension_force(p: WheelUnitParams, u: WheelInputs, z_u: float, vz_u: float, actuator: float = 0.0) -> float:
    """Total suspension force on the chassis, up positive [N] (model §3, §14): the static load, the spring
    and the damper (linear or from their tables; a damping command replaces the damper), the stops, and
    the ``actuator``'s force [N]."""
    compression = z_u - u.hub_z
    if p.linear_suspension:
        force = p.sprung_load + p.suspension_stiffness * compression + suspension_damping(p, u) * (vz_u - u.hub_vz)
    else:
        rate = vz_u - u.hub_vz
        spring = p.suspension_stiffness * compression if p.spring is None else p.spring.value(compression)
        damper = suspension_damping(p, u) * rate if p.damper is None or u.damping is not None else p.damper.value(rate)
        force = p.sprung_load + spring + damper
    if not -p.rebound_travel <= compression <= p.bump_travel:
        force += p.stops.force(compression)
    return force + actuator if actuator else force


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
    (model §3 decision) so it opposes sliding either way.
    """
    rb = patch.bulldozing_resistance
    if direction is None:
        direction = math.tanh(v_xw / v_eps)
    fx = Fx_gross - (patch.compaction_resistance + rb * math.cos(alpha)) * direction
    fy = Fy_gross + rb * math.sin(alpha)
    return fx, fy


# --- the Wong–Reece soil model (model §10) -------------------------------------

_TABLES: dict[tuple, ContactTable] = {}  # one per wheel and soil: the identical wheels of a rover share it
TABLE_LOAD_RANGE = 4.0  # the table covers loads up to this many static loads; beyond, the sinkage is solved exactly


def wong_reece_table(p: WheelUnitParams) -> ContactTable:
    """The contact table of this wheel on its soil (built on first use, ~0.3 s)."""
    soil = p.contact_soil
    key = (p.wheel_radius, p.wheel_width, soil, p.wong_reece, p.static_wheel_load, p.grouser_height)
    table = _TABLES.get(key)
    if table is None:
        table = _TABLES[key] = ContactTable(p.wheel_radius, p.wheel_width, soil, TABLE_LOAD_RANGE * p.static_wheel_load, p.wong_reece,
                                            grouser_height=p.grouser_height)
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


def wheel_contact(p: WheelUnitParams, load: float, slip: float = 0.0) -> Contact:
    """The load-dependent contact the spin update needs: §3's (with slip sinkage, at the exponent of
    ``slip``: model §12), or for Wong–Reece a patch whose shear capacity bounds T_s / r at this load
    (its slip-dependent rest comes from the table)."""
    if p.soil_model == "thesis":
        if p.slip_sinkage == "none":
            return contact(load, p.wheel_radius, p.wheel_width, p.contact_soil, p.grouser_height)
        return contact(load, p.wheel_radius, p.wheel_width, p.contact_soil.at_slip(slip), p.grouser_height, slip)
    if load <= 0.0:
        return NO_CONTACT
    table = wong_reece_table(p)
    bound = max(abs(table.contact(load, 1.0)[2]), abs(table.contact(load, -1.0)[2])) / p.wheel_radius
    return Contact(load, 0.0, 0.0, 0.0, 1.5 * bound, 0.0, 0.0)


def contact_is_current(p: WheelUnitParams, patch: Contact | None, load: float, slip: float) -> bool:
    """Whether ``patch`` (made before) is this wheel's contact at ``load`` and ``slip``."""
    if patch is None or patch.wheel_load != load:
        return False
    return p.slip_sinkage == "none" or p.soil_model != "thesis" or patch.slip == slip


def gross_and_derivative(p: WheelUnitParams, patch: Contact, rim_speed: float, v_xw: float, v_yw: float) -> tuple[float, float]:
    """F_x,gross [N] and its derivative in the rim speed [N s/m] of the unit's soil model."""
    if p.soil_model == "thesis":
        return Fx_gross_and_derivative(patch, rim_speed, v_xw, v_yw, p.soil, p.v_eps)
    if patch.wheel_load <= 0.0:
        return 0.0, 0.0
    _, force, _, slope = _wong_reece_forces(p, patch.wheel_load, rim_speed, v_xw)
    return force, slope


def _wong_reece_outputs(p: WheelUnitParams, x: WheelState, u: WheelInputs, fz: float, load: float) -> WheelOutputs:
    """The outputs with model §10's longitudinal forces: F_x,net = DP away from rest (the motion
    resistance T_s / r - DP fading with tanh(v / v_eps) at rest, as §3's resistances do); the
    lateral force of §3 on this contact. ``Rc`` is that motion resistance, ``Rb`` Eq. 3.17 at this sinkage."""
    z_u, vz_u, omega = x[:3]
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    rim_speed = p.wheel_radius * omega
    if load > 0.0:
        z, f_gross, pull, _ = _wong_reece_forces(p, load, rim_speed, v_xw)
        patch = contact_at_sinkage(load, z, p.wheel_radius, p.wheel_width, p.soil, p.grouser_height)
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
        fx_w, fy_w, resistance, patch.bulldozing_resistance, pull, z_u, patch.contact_length, vz_u, *suspension_outputs(p, u, x),
    )


def outputs(p: WheelUnitParams, x: WheelState, u: WheelInputs, patch: Contact | None = None) -> WheelOutputs:
    """All outputs of the unit at state ``x`` under inputs ``u``.

    ``patch`` may carry a contact computed before; it is used only if its load
    is this state's.
    """
    z_u, vz_u, omega, shear_x, shear_y, sigma = x[:6]
    fz = suspension_force(p, u, z_u, vz_u, x.actuator_force)
    load = wheel_load(p, u.terrain_z, z_u)
    if p.soil_model == "wong_reece":
        return _wong_reece_outputs(p, x, u, fz, load)
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    rim_speed = p.wheel_radius * omega
    slip = slip_ratio(rim_speed, v_xw, p.v_eps) if p.slip_sinkage != "none" else 0.0
    if not contact_is_current(p, patch, load, slip):
        patch = wheel_contact(p, load, slip)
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
    return assembled_outputs(x, fz, patch, tr, fx_w, fy_w, u.steer, suspension_outputs(p, u, x))


def suspension_outputs(p: WheelUnitParams, u: WheelInputs, x: WheelState) -> tuple[float, float, float, float, float]:
    """(compression [m], the stops' force [N], the actuator's force [N], power [W] and energy [J]) at ``x`` (model §14)."""
    compression = x.z_unsprung - u.hub_z
    stop = 0.0 if -p.rebound_travel <= compression <= p.bump_travel else p.stops.force(compression)
    power = p.actuator.power(x.actuator_force, u.hub_vz - x.vz_unsprung) if p.actuator_force_max > 0.0 else 0.0
    return compression, stop, x.actuator_force, power, x.actuator_energy


def assembled_outputs(x: WheelState, fz: float, patch: Contact, tr: Traction, fx_w: float, fy_w: float, steer: float,
                      suspension: tuple[float, ...]) -> WheelOutputs:
    """The outputs from the wheel-frame forces, turned into the body frame by the steering angle, and the
    ``suspension``'s (:func:`suspension_outputs`)."""
    rc = patch.compaction_resistance
    rb = patch.bulldozing_resistance
    fx, fy = to_body_frame(fx_w, fy_w, steer)
    return WheelOutputs(
        fx, fy, fz, patch.wheel_load, patch.sinkage, tr.slip, tr.slip_angle, x.omega,
        tr.gross_traction, tr.Fx_gross, tr.Fy_gross, fx_w, fy_w, rc, rb,
        tr.gross_traction - rc - rb, x.z_unsprung, patch.contact_length, x.vz_unsprung, *suspension,
    )


def derivative(p: WheelUnitParams, x: WheelState, u: WheelInputs, out: WheelOutputs | None = None) -> tuple[float, ...]:
    """Time derivative of the integrated states (:func:`~.types.state_fields`, model §3, §11, §14):
    (dz_u/dt, dvz_u/dt, domega/dt[, dj_x/dt, dj_y/dt, dsigma/dt][, du_a/dt, dE_a/dt]).

    Pass ``out = outputs(p, x, u)`` when it is at hand, to skip recomputing it.
    """
    if out is None:
        out = outputs(p, x, u)
    rates = (
        x.vz_unsprung,
        (out.wheel_load - out.Fz) / p.unsprung_mass - normal_gravity(p, u),
        0.0 if p.spin_locked else (u.torque - p.traction_lever * out.Fx_gross) / p.spin_inertia,
    )
    if p.transient_slip:
        v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
        shear = shear_rates(p.wheel_radius * x.omega, v_xw, v_yw, x.shear_x, x.shear_y, out.contact_length, p.v_eps)
        rates += (*shear, resistance_direction_rate(x.resistance_direction, v_xw, out.contact_length))
    if p.actuator.fitted:
        actuator = p.actuator
        target = actuator.target(u.actuator_command)
        rates += ((target - x.actuator_force) / actuator.lag, out.actuator_power)
    return rates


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
    """Sinkage, resistances and the steady driving torque at the static load: §3's patch whatever the
    soil model (the thesis' T_min, which also scales a Wong–Reece rover's torque commands)."""
    patch = contact(p.static_wheel_load, p.wheel_radius, p.wheel_width, p.contact_soil, p.grouser_height)
    rc = patch.compaction_resistance
    rb = patch.bulldozing_resistance
    return StaticPoint(patch.wheel_load, patch.sinkage, patch.entry_angle, patch.contact_length, rc, rb, p.wheel_radius * (rc + rb))
