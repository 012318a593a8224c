"""The forces' law over a step: how the wheel's body-frame forces change with the hub velocity,
F = F0 + D (v_hub - v*), in closed form for §3's steady model and by forward differences for the
others, with the spin's relaxation over the step. Standard library only."""

from __future__ import annotations

import math
from typing import NamedTuple

from .forces import assembled_outputs, net_wheel_forces, outputs, suspension_force, suspension_outputs, to_wheel_frame, wheel_contact, wheel_load
from .soil import (
    Contact,
    Traction,
    TractionPartials,
    traction_and_partials,
)
from .types import WheelInputs, WheelOutputs, WheelState, WheelUnitParams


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
    if p.soil_model != "thesis" or p.transient_slip or p.slip_sinkage != "none":  # the contact follows the slip: by differences
        out = outputs(p, x, u, patch)
        if out.wheel_load <= 0.0:
            return out, _NO_SENSITIVITY
        return out, _relaxed(p, h, *_difference_partials(p, x, u, patch, out))
    z_u, vz_u, omega = x.z_unsprung, x.vz_unsprung, x.omega
    fz = suspension_force(p, u, z_u, vz_u, x.actuator_force)
    load = wheel_load(p, u.terrain_z, z_u)
    if patch is None or patch.wheel_load != load:
        patch = wheel_contact(p, load)
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    tr, d = traction_and_partials(patch, p.wheel_radius * omega, v_xw, v_yw, p.soil, p.v_eps)
    fx_w, fy_w = net_wheel_forces(patch, tr.Fx_gross, tr.Fy_gross, tr.slip_angle, v_xw, p.v_eps)
    out = assembled_outputs(x, fz, patch, tr, fx_w, fy_w, u.steer, suspension_outputs(p, u, x))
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
    rate = p.traction_lever * gross_spin / p.spin_inertia * h if by_spin is not None and not p.spin_locked else 0.0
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
