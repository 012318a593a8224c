"""Integrating the unit over one communication step: the unsprung mass's exact linear motion, the
stiff wheel spin by a two-stage SDIRK with Newton, the hub velocity's path over the step, and the
transient slip model's states by a Rosenbrock method (model §3, §11). Standard library only."""

from __future__ import annotations

import math
from typing import NamedTuple

from .forces import contact_is_current, gross_and_derivative, to_wheel_frame, wheel_contact, wheel_load
from .soil import (
    Contact,
    contact,
    slip_ratio,
)
from .transient import (
    resistance_direction,
    shear_damping,
    shear_rates,
    traction_from_shear,
)
from .types import WheelInputs, WheelState, WheelUnitParams, normal_gravity, suspension_damping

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
    end of the step. A step that begins or ends beyond a stop is taken again by :class:`_ElementMotion`
    (the oscillator's periods, >= 0.2 s, are far longer than a communication step: a step does not
    cross the travel and come back within itself)."""

    __slots__ = ("p", "u", "terrain_z", "modes", "c", "m", "lowest", "highest", "_elements")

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
        self.u = u
        self.terrain_z = u.terrain_z
        self.modes = ((k_s, base - p.sprung_load - m * g_z), (k_s + p.radial_stiffness, f_contact))  # (k, f), lifted and in contact
        self.lowest = u.hub_z - p.rebound_travel  # the unsprung heights of the stops
        self.highest = u.hub_z + p.bump_travel
        self._elements: _ElementMotion | None = None

    def step(self, z0: float, w0: float, h: float, actuator: float = 0.0) -> tuple[float, float]:
        """(z_u, vz_u) after ``h`` [s] from (``z0``, ``w0``), under an ``actuator`` force [N] (its mean over the step)."""
        p, terrain_z = self.p, self.terrain_z
        start_contact = wheel_load(p, terrain_z, z0) > 0.0
        z1, w1 = self._solve(start_contact, z0, w0, h, actuator)
        if (wheel_load(p, terrain_z, z1) > 0.0) != start_contact:
            z_alt, w_alt = self._solve(not start_contact, z0, w0, h, actuator)
            if (wheel_load(p, terrain_z, z_alt) > 0.0) != start_contact:
                z1, w1 = z_alt, w_alt
        if not (self.lowest <= z1 <= self.highest and self.lowest <= z0 <= self.highest):
            if self._elements is None:
                self._elements = _ElementMotion(p, self.u)
            return self._elements.step(z0, w0, h, actuator)
        return z1, w1

    def _solve(self, in_contact: bool, z0: float, w0: float, h: float, actuator: float) -> tuple[float, float]:
        k, f = self.modes[in_contact]
        if actuator:
            f -= actuator
        if k <= 0.0:
            # no spring at all: constant acceleration under the damper, explicit in w
            acc = (f - self.c * w0) / self.m
            return z0 + h * w0 + 0.5 * h * h * acc, w0 + h * acc
        return _linear_oscillator_step(z0, w0, k, self.c, self.m, f, h)


_STOP_COURANT = 0.1  # in a stop, substep x its local rate sqrt(k/m): the linearised stop's error per substep ~ 1e-4 of the motion's
_CROSSING_RESOLUTION = 1e-4  # of the step: how closely a substep finds where the motion passes into another piece


class _ElementMotion:
    """The unsprung mass under held hub inputs ``u`` with the elements of model §14: tables, stops.

    The spring's and the damper's tables are piecewise linear: within one piece of each the motion
    is a linear oscillator, stepped exactly, in the contact mode consistent with the substep's end
    (as :class:`_VerticalMotion` takes it). A substep that ends in another
    piece is halved until it stays in its own (down to ``_CROSSING_RESOLUTION`` of the step, where
    it passes). In a stop, the force k_stop d^2 is linearised at the substep's start, the substeps
    limited by ``_STOP_COURANT``."""

    __slots__ = ("p", "u", "m", "g_z", "damping")

    def __init__(self, p: WheelUnitParams, u: WheelInputs) -> None:
        self.p = p
        self.u = u
        self.m = p.unsprung_mass
        self.g_z = normal_gravity(p, u)
        # a damping command replaces the damper, table or not (model §9)
        self.damping = suspension_damping(p, u) if p.damper is None or u.damping is not None else None

    def _piece(self, z: float, w: float) -> tuple[int, int, int]:
        """Which piece of each element (spring segment, damper segment, stop side) carries (z, w)."""
        p, u = self.p, self.u
        compression = z - u.hub_z
        spring = -1 if p.spring is None else p.spring.segment(compression)
        damper = -1 if self.damping is not None else p.damper.segment(w - u.hub_vz)
        d = p.stops.penetration(compression)
        return spring, damper, (d > 0.0) - (d < 0.0)

    def _in_contact(self, z: float) -> bool:
        return wheel_load(self.p, self.u.terrain_z, z) > 0.0

    def _linear_law(self, z: float, piece: tuple[int, int, int], in_contact: bool, actuator: float) -> tuple[float, float, float]:
        """(k, c, f) of m z'' + c z' + k z = f, the motion's law in ``piece`` and contact mode under an ``actuator``
        force [N], the stop linearised at z."""
        p, u = self.p, self.u
        spring, damper, stop = piece
        compression = z - u.hub_z
        f = -p.sprung_load - self.m * self.g_z - actuator
        if in_contact:
            k = p.radial_stiffness
            f += p.static_wheel_load + p.radial_stiffness * u.terrain_z
        else:
            k = 0.0
        if spring < 0:
            slope, at_zero = p.suspension_stiffness, 0.0
        else:
            slope, at_zero = p.spring.line(spring)
        k += slope
        f -= at_zero - slope * u.hub_z  # spring(x) = at_zero + slope (z - hub_z)
        if damper < 0:
            c, at_rest = self.damping, 0.0
        else:
            c, at_rest = p.damper.line(damper)
        f -= at_rest - c * u.hub_vz
        if stop:
            stop_slope = p.stops.slope(compression)
            k += stop_slope
            f -= p.stops.force(compression) - stop_slope * z
        return k, c, f

    def _linear_step(self, z: float, w: float, dt: float, piece: tuple[int, int, int], in_contact: bool,
                     actuator: float) -> tuple[float, float]:
        k, c, f = self._linear_law(z, piece, in_contact, actuator)
        m = self.m
        if k != 0.0:  # (k < 0, a runaway, too: the propagator's roots are then real)
            return _linear_oscillator_step(z, w, k, c, m, f, dt)
        if c > 0.0:  # no spring: the damper relaxes w to f / c
            w_end = f / c
            decay = math.exp(-c * dt / m)
            return z + w_end * dt + (w - w_end) * m / c * (1.0 - decay), w_end + (w - w_end) * decay
        acc = f / m
        return z + dt * w + 0.5 * dt * dt * acc, w + dt * acc

    def _moded_step(self, z: float, w: float, dt: float, piece: tuple[int, int, int], actuator: float) -> tuple[float, float]:
        """A substep in the contact mode consistent with its end, as :class:`_VerticalMotion` takes it."""
        start_contact = self._in_contact(z)
        z1, w1 = self._linear_step(z, w, dt, piece, start_contact, actuator)
        if self._in_contact(z1) != start_contact:
            z_alt, w_alt = self._linear_step(z, w, dt, piece, not start_contact, actuator)
            if self._in_contact(z_alt) != start_contact:
                return z_alt, w_alt
        return z1, w1

    def step(self, z0: float, w0: float, h: float, actuator: float = 0.0) -> tuple[float, float]:
        """(z_u, vz_u) after ``h`` [s] from (``z0``, ``w0``), under an ``actuator`` force [N] (its mean over the step)."""
        z, w, t = z0, w0, 0.0
        shortest = _CROSSING_RESOLUTION * h
        while t < h:
            piece = self._piece(z, w)
            dt = h - t
            if piece[2]:
                k, _, _ = self._linear_law(z, piece, self._in_contact(z), actuator)
                dt = min(dt, _STOP_COURANT * math.sqrt(self.m / k)) if k > 0.0 else dt
            while True:
                z1, w1 = self._moded_step(z, w, dt, piece, actuator)
                if dt <= shortest or self._piece(z1, w1) == piece:
                    break
                dt *= 0.5
            z, w = z1, w1
            t = h if dt >= h - t else t + dt
        return z, w


def vertical_motion(p: WheelUnitParams, u: WheelInputs) -> _VerticalMotion | _ElementMotion:
    """The unsprung mass's integrator over a step with the inputs ``u`` held: exact for linear elements
    within the travel, exact per piece of the tables otherwise, the stops linearised over short substeps."""
    return _VerticalMotion(p, u) if p.linear_suspension else _ElementMotion(p, u)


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
    if p.spin_locked:
        return 0.0, 1.0
    r = p.wheel_radius
    lever = p.traction_lever  # r, or r + h for §3's traction at the grouser tips
    gain = h / p.spin_inertia
    bound = gain * lever * patch.shear_capacity
    free = omega0 + gain * torque
    if bound == 0.0:
        return free, 1.0
    lo = free - bound
    hi = free + bound
    w = min(max(omega0 if guess is None else guess, lo), hi)
    for _ in range(60):
        F, dF = gross_and_derivative(p, patch, r * w, v_xw, v_yw)
        G = w - free + gain * lever * F
        slope = 1.0 + gain * lever * r * dF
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
    follow it. The transient slip model holds it (ramped, it parted further from its
    reference: docs/transient.md).
    """
    if h <= 0.0:
        return StepResult(x, substep, patch)
    if p.spin_locked:  # held still from the first step it is locked on: the spin does not follow the torque
        x = x._replace(omega=0.0)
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
    vertical = vertical_motion(p, u)
    actuator = _ActuatorMotion(p, u, x) if p.actuator_force_max > 0.0 else None
    sinks_with_slip = p.slip_sinkage != "none" and p.soil_model == "thesis"

    def attempt(dt: float):
        z_u, vz_u, omega = state
        gdt = _GAMMA * dt
        if actuator is None:
            z_g, _ = vertical.step(z_u, vz_u, gdt)
            z_1, vz_1 = vertical.step(z_u, vz_u, dt)
        else:
            z_g, _ = vertical.step(z_u, vz_u, gdt, actuator.mean(gdt))
            z_1, vz_1 = vertical.step(z_u, vz_u, dt, actuator.mean(dt))
        load_g = wheel_load(p, u.terrain_z, z_g)
        load_1 = wheel_load(p, u.terrain_z, z_1)
        # with slip sinkage the contact takes the slip at the substep's start (model §12)
        slip = slip_ratio(r * omega, velocity(elapsed[0])[0], p.v_eps) if sinks_with_slip else 0.0
        patch = cache[0]
        if not contact_is_current(p, patch, load_g, slip):
            patch = wheel_contact(p, load_g, slip)
        patch_g = patch
        if not contact_is_current(p, patch, load_1, slip):
            patch = wheel_contact(p, load_1, slip)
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
            if actuator is not None:
                actuator.advance(dt, vz_u, vz_1)
            state[:] = (z_1, vz_1, omega_1)
            elapsed[0] += dt

        return ratio, commit

    hint = _substeps(h, substep, p.max_substep, attempt)
    if actuator is None:
        return StepResult(WheelState(*state), hint, cache[0])
    return StepResult(WheelState(*state, 0.0, 0.0, 0.0, *actuator.state), hint, cache[0])


class _ActuatorMotion:
    """The actuator's force and energy over the substeps of a step with its command held (model §14):
    the force exactly (the lag's exponential), the energy by trapezoids per substep."""

    __slots__ = ("actuator", "command", "hub_vz", "force", "energy")

    def __init__(self, p: WheelUnitParams, u: WheelInputs, x: WheelState) -> None:
        self.actuator = p.actuator
        self.command = u.actuator_command
        self.hub_vz = u.hub_vz
        self.force = x.actuator_force
        self.energy = x.actuator_energy

    def mean(self, dt: float) -> float:
        """The mean force [N] over the next ``dt`` [s]."""
        return self.actuator.mean(self.force, self.command, dt)

    def advance(self, dt: float, vz_start: float, vz_end: float) -> None:
        """Over a substep ``dt`` [s] in which the unsprung mass' speed went from ``vz_start`` to ``vz_end`` [m/s]."""
        actuator = self.actuator
        force = actuator.after(self.force, self.command, dt)
        self.energy += 0.5 * dt * (actuator.power(self.force, self.hub_vz - vz_start) + actuator.power(force, self.hub_vz - vz_end))
        self.force = force

    @property
    def state(self) -> tuple[float, float]:
        return self.force, self.energy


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


# the transient model's state as _advance_transient keeps it in a list (WheelState's order), and its ROS2 vector
_Z, _VZ, _OMEGA, _SHEAR_X, _SHEAR_Y, _SIGMA = range(6)
_SPIN, _JX, _JY = range(3)


def _advance_transient(p: WheelUnitParams, x: WheelState, u: WheelInputs, h: float, substep: float, patch: Contact | None) -> StepResult:
    """:func:`advance` for the transient slip model: spin and shear displacements (model §11)
    by ROS2 with adaptive substeps (the same tolerances as the steady spin, the
    displacements to ``spin_tolerance`` of the contact length), the resistance
    direction and the unsprung mass exactly (inputs held)."""
    v_xw, v_yw = to_wheel_frame(u.hub_vx, u.hub_vy, u.steer)
    r, inertia, soil, v_eps = p.wheel_radius, p.spin_inertia, p.soil, p.v_eps
    rtol = p.spin_tolerance
    state = list(x[:6])  # z_u, vz_u, omega, shear_x, shear_y, sigma
    cache = [patch]
    vertical = vertical_motion(p, u)
    actuator = _ActuatorMotion(p, u, x) if p.actuator_force_max > 0.0 else None

    def attempt(dt: float):
        z_u, vz_u = state[_Z], state[_VZ]
        z_1, vz_1 = vertical.step(z_u, vz_u, dt, 0.0 if actuator is None else actuator.mean(dt))
        load_0 = wheel_load(p, u.terrain_z, z_u)
        patch = cache[0]
        if patch is None or patch.wheel_load != load_0:
            patch = cache[0] = contact(load_0, r, p.wheel_width, soil)
        load_1 = wheel_load(p, u.terrain_z, z_1)
        patch_1 = patch if patch.wheel_load == load_1 else contact(load_1, r, p.wheel_width, soil)
        stages = [(q, shear_damping(q, soil, inertia, r, p.shear_damping_ratio)) for q in (patch, patch_1)]

        def rates(y: list[float], stage: int) -> list[float]:
            q, damping = stages[stage]
            dj = shear_rates(r * y[_SPIN], v_xw, v_yw, y[_JX], y[_JY], q.contact_length, v_eps)
            _, fx, _ = traction_from_shear(q, y[_JX], y[_JY], soil, dj, damping)
            return [0.0 if p.spin_locked else (u.torque - r * fx) / inertia, dj[0], dj[1]]

        length = max(patch.contact_length, patch_1.contact_length, 1e-3)
        y_1, ratio = _ros2_step(rates, state[_OMEGA:_SIGMA], dt, (rtol * v_eps / r, rtol * length, rtol * length), rtol)

        def commit() -> None:
            sigma_1 = resistance_direction(state[_SIGMA], v_xw, 0.5 * (patch.contact_length + patch_1.contact_length), dt)
            if actuator is not None:
                actuator.advance(dt, vz_u, vz_1)
            state[:] = [z_1, vz_1, *y_1, sigma_1]
            cache[0] = patch_1

        return ratio, commit

    hint = _substeps(h, substep, p.max_substep, attempt)
    return StepResult(WheelState(*state, *(() if actuator is None else actuator.state)), hint, cache[0])
