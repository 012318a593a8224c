"""Active suspension laws (model §14): the actuator force each wheel's controller commands from the
body's motion and attitude.

The body's heave speed w [m/s] (up positive), pitch rate q and roll rate p [rad/s] (pitch positive
nose down, roll positive left side up, as the chassis reports them) and its attitude against local
gravity, pitch θ_g = θ + θ_p and roll φ_g = φ + φ_r [rad] (the chassis' pitch and roll relative to
the ground plane plus the ground's grades, model §7). Forces u_i [N] up on the body at the hubs
(x_i, y_i) [m] from the CoG give the heave force Σ u_i, the pitch moment −Σ x_i u_i and the roll
moment Σ y_i u_i; a law asks for those three and takes the least-norm u that makes them.

- ``active_skyhook``: dampers to the sky on heave, pitch and roll, F = −c_h w, M_θ = −c_θ q,
  M_φ = −c_φ p, each c = 2 ζ_sky √(K m) with the mode's suspension stiffness K (Σ k_s, Σ k_s x_i²,
  Σ k_s y_i²) and mass or inertia (m_s, I_yy, I_xx): ζ_sky = 1 damps each body mode critically.
  Each wheel's actuator also takes over ``damper_relief`` of its passive damper's force
  (u_i += relief c_s (v_body,i − v_wheel,i)), as a semi-active damper's c_min does: the body
  is then held to the sky and no longer pulled by the ground through the damper.
- ``levelling``: the attitude against gravity driven to its target (0 by default) by a moment
  integral (and, with ``levelling_gain`` > 0, proportional) in the error, M = −K (k_p e + ω_l ∫e dt)
  on pitch and roll, ω_l = 2π ``levelling_bandwidth``, with the skyhook's damping of pitch and roll
  rates: the moment grows at the rate the integral sets, where a proportional step would throw the
  unsprung masses off the ground (measured: k_p = 1 on the 10° cross slope lifts every uphill wheel).
  The integral is held while any wheel's compression is beyond ``TRAVEL_GUARD`` of its travel or any
  command is at the force limit (it levels as far as the travel and the actuators allow).
- ``active_skyhook_levelling``: both, summed.

Standard library only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ACTIVE_LAWS = ("active_skyhook", "levelling", "active_skyhook_levelling")
TRAVEL_GUARD = 0.9  # of the travel either way: beyond it the levelling's integral holds


@dataclass(frozen=True)
class BodyModes:
    """The rover's body as the active laws see it: hub positions x, y [m] from the CoG, each
    suspension's stiffness k_s [N/m] and damping c_s [N s/m], the sprung mass [kg] and inertias
    I_xx, I_yy [kg m^2]."""

    x: tuple[float, ...]
    y: tuple[float, ...]
    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    sprung_mass: float
    I_xx: float
    I_yy: float

    def __post_init__(self) -> None:
        n = len(self.x)
        if not (len(self.y) == len(self.stiffness) == len(self.damping) == n) or n < 3:
            raise ValueError(f"expected 3 or more hubs with a position, stiffness and damping each, got {n}")

    @property
    def stiffnesses(self) -> tuple[float, float, float]:
        """The suspension's heave [N/m], pitch and roll [N m/rad] stiffness."""
        return (sum(self.stiffness), sum(k * x * x for k, x in zip(self.stiffness, self.x)),
                sum(k * y * y for k, y in zip(self.stiffness, self.y)))

    def distribute(self, force: float, pitch_moment: float, roll_moment: float) -> list[float]:
        """The least-norm hub forces u [N] that make the heave ``force`` [N] and the moments [N m]:
        u = G^T (G G^T)^-1 b, G's rows 1, -x_i, y_i."""
        rows = ([1.0] * len(self.x), [-x for x in self.x], list(self.y))
        gram = [[sum(a * b for a, b in zip(r, s)) for s in rows] for r in rows]
        weights = _solve3(gram, [force, pitch_moment, roll_moment])
        return [sum(w * r[i] for w, r in zip(weights, rows)) for i in range(len(self.x))]


def _solve3(m: list[list[float]], b: list[float]) -> list[float]:
    """m x = b for a symmetric positive definite 3 x 3 m (Cramer's rule)."""
    def det(a: list[list[float]]) -> float:
        return (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
    d = det(m)
    if d == 0.0:
        raise ValueError("the hubs lie on one line: no pitch or roll moment can be made")
    out = []
    for c in range(3):
        a = [row[:] for row in m]
        for r in range(3):
            a[r][c] = b[r]
        out.append(det(a) / d)
    return out


@dataclass(frozen=True)
class ActiveLaw:
    """A law of :data:`ACTIVE_LAWS` with its settings (see the module docstring)."""

    law: str
    sky_damping_ratio: float = 1.0
    damper_relief: float = 0.8
    levelling_bandwidth: float = 0.2  # [Hz]
    levelling_gain: float = 0.0  # the proportional part, in units of the mode's stiffness per rad
    target_pitch: float = 0.0  # [rad] against gravity
    target_roll: float = 0.0
    force_max: float = math.inf  # [N] the actuators' limit, for the integral's hold
    bump_travel: float = math.inf  # [m]
    rebound_travel: float = math.inf

    def __post_init__(self) -> None:
        if self.law not in ACTIVE_LAWS:
            raise ValueError(f"active law must be one of {', '.join(ACTIVE_LAWS)}, got {self.law!r}")
        for name in ("sky_damping_ratio", "levelling_bandwidth", "levelling_gain"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name}: expected a number >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.damper_relief <= 1.0:
            raise ValueError(f"damper_relief: expected a share of the passive damper in [0, 1], got {self.damper_relief}")

    @property
    def skyhook(self) -> bool:
        return self.law in ("active_skyhook", "active_skyhook_levelling")

    @property
    def levelling(self) -> bool:
        return self.law in ("levelling", "active_skyhook_levelling")


@dataclass(frozen=True)
class BodyMotion:
    """What an active law reads at a communication point (units in the module docstring); per wheel the
    body's and the wheel's vertical speeds [m/s] and the compression [m]."""

    heave_rate: float
    pitch: float
    roll: float
    pitch_rate: float
    roll_rate: float
    grade_pitch: float
    grade_roll: float
    hub_vz: tuple[float, ...]
    vz_unsprung: tuple[float, ...]
    compression: tuple[float, ...]


def attitude_error(law: ActiveLaw, motion: BodyMotion) -> tuple[float, float]:
    """(pitch, roll) of the body against gravity less the targets [rad]."""
    return motion.pitch + motion.grade_pitch - law.target_pitch, motion.roll + motion.grade_roll - law.target_roll


def actuator_commands(law: ActiveLaw, body: BodyModes, motion: BodyMotion, integral: tuple[float, float]) -> list[float]:
    """The force [N] each actuator is commanded, with the levelling's ``integral`` of the (pitch, roll) error [rad s]."""
    force = pitch_moment = roll_moment = 0.0
    k_heave, k_pitch, k_roll = body.stiffnesses
    zeta = 2.0 * law.sky_damping_ratio
    if law.skyhook:
        force -= zeta * math.sqrt(k_heave * body.sprung_mass) * motion.heave_rate
    if law.skyhook or law.levelling:  # the levelling damps the attitude it moves
        pitch_moment -= zeta * math.sqrt(k_pitch * body.I_yy) * motion.pitch_rate
        roll_moment -= zeta * math.sqrt(k_roll * body.I_xx) * motion.roll_rate
    if law.levelling:
        rate = 2.0 * math.pi * law.levelling_bandwidth
        e_pitch, e_roll = attitude_error(law, motion)
        pitch_moment -= k_pitch * (law.levelling_gain * e_pitch + rate * integral[0])
        roll_moment -= k_roll * (law.levelling_gain * e_roll + rate * integral[1])
    u = body.distribute(force, pitch_moment, roll_moment)
    if law.skyhook and law.damper_relief > 0.0:
        relief = law.damper_relief
        u = [ui + relief * c * (vb - vw) for ui, c, vb, vw in zip(u, body.damping, motion.hub_vz, motion.vz_unsprung)]
    return u


def integral_rate(law: ActiveLaw, motion: BodyMotion, commands: list[float]) -> tuple[float, float]:
    """d/dt of the levelling's integral [rad]: the attitude error, or 0 while it holds (see the module docstring)."""
    if not law.levelling:
        return 0.0, 0.0
    beyond_travel = any(x > TRAVEL_GUARD * law.bump_travel or x < -TRAVEL_GUARD * law.rebound_travel for x in motion.compression)
    saturated = any(abs(u) >= law.force_max for u in commands)
    if beyond_travel or saturated:
        return 0.0, 0.0
    return attitude_error(law, motion)
