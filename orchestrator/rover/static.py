"""Static analysis: the wheel at its static load (the thesis' §5.1, Table 5.4), steady climbs and gradeability (model §7-8),
and with a drivetrain the motors' limits on them (model §13)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq, fsolve

from drivetrain_fmu.battery import Battery
from drivetrain_fmu.motor import Motor, demand
from wheel_fmu.soil import contact, traction
from wheel_fmu.steady import steady_point

from .vehicle import Rover


def static_table(wheel_counts: tuple[int, ...] = (4, 6, 8)) -> list[dict[str, float]]:
    """One row per configuration: W0 [N], sinkage [m], entry angle [rad], contact
    length [m], Rc, Rb [N] and T_min [N m] of wheel 1 of the default rover."""
    rows = []
    for n in wheel_counts:
        point = Rover.default(n).static_points()[0]
        rows.append({"n_wheels": n, **point._asdict()})
    return rows


def format_static_table(rows: list[dict[str, float]]) -> str:
    header = f"{'N':>3} {'W0 [N]':>9} {'sinkage [mm]':>13} {'entry [deg]':>12} {'l [mm]':>8} {'Rc [N]':>8} {'Rb [N]':>8} {'T_min [N m]':>12}"
    lines = [header]
    for r in rows:
        lines.append(
            f"{r['n_wheels']:>3} {r['wheel_load']:>9.1f} {r['sinkage'] * 1e3:>13.1f} {math.degrees(r['entry_angle']):>12.2f} "
            f"{r['contact_length'] * 1e3:>8.1f} {r['Rc']:>8.1f} {r['Rb']:>8.1f} {r['minimum_torque']:>12.1f}"
        )
    return "\n".join(lines)


# --- steady climbs and gradeability (model §7-8) -----------------------------

GRADE_LIMIT = math.radians(45.0)


class SteadyClimb(NamedTuple):
    """A straight climb of a constant grade at constant speed, every wheel at the same torque."""

    grade: float  # [rad]
    torque: float  # T_grade per wheel [N m]
    wheel_load: tuple[float, ...]  # [N], wheel 1 first
    slip: tuple[float, ...]  # steady slip ratio of each wheel; nan where the soil cannot carry T/r
    pitch: float  # chassis pitch relative to the ground plane [rad]

    @property
    def feasible(self) -> bool:
        return all(math.isfinite(s) for s in self.slip)


def _loads_on_grade(rover: Rover, grade: float) -> tuple[list[float], float]:
    """Wheel loads [N] and chassis pitch [rad] of the rover at rest-equivalent balance
    on ``grade``: heave, pitch (Eq. 2.42 with theta'' = 0, a_x = g sin grade) and each
    unsprung mass in equilibrium, with the suspension and soil springs of model §3."""
    ch = rover.chassis
    g_z = ch.gravity * math.cos(grade)
    a_x = ch.gravity * math.sin(grade)  # F_X / m of the steady climb
    positions = rover.positions()

    def loads(z: float, pitch: float) -> tuple[list[float], list[float]]:
        springs, weights = [], []
        for w, (x, _y) in zip(rover.wheels, positions):
            hub = z - x * pitch
            k_s, k_t = w.suspension_stiffness, w.radial_stiffness
            # unsprung balance W0 - k_t z_u - (W_s0 - k_s (hub - z_u)) - m_u g_z = 0
            z_u = (w.static_wheel_load - w.sprung_load - w.unsprung_mass * g_z + k_s * hub) / (k_t + k_s)
            springs.append(w.sprung_load - k_s * (hub - z_u))
            weights.append(max(w.static_wheel_load - k_t * z_u, 0.0))
        return springs, weights

    def residual(v: np.ndarray) -> list[float]:
        z, pitch = v
        springs, _ = loads(z, pitch)
        heave = sum(springs) - ch.sprung_mass * g_z
        moment = (-ch.sprung_mass * a_x * ch.pitch_arm * math.cos(pitch) + ch.sprung_mass * g_z * ch.pitch_arm * math.sin(pitch)
                  - sum(x * f for (x, _), f in zip(positions, springs)))
        return [heave, moment]

    solution = fsolve(residual, [0.0, 0.0], xtol=1e-13, full_output=True)
    z, pitch = solution[0]
    return loads(z, pitch)[1], float(pitch)


def steady_slip(params, wheel_load: float, gross_traction: float) -> float:
    """The slip ratio at which a wheel at ``wheel_load`` [N] develops ``gross_traction`` [N]
    straight ahead; nan if it cannot at any slip up to 1."""
    patch = contact(wheel_load, params.wheel_radius, params.wheel_width, params.soil)

    def excess(s: float) -> float:  # rim speed 1 m/s, the hub at 1 - s
        return traction(patch, 1.0, 1.0 - s, 0.0, params.soil, params.v_eps).Fx_gross - gross_traction

    if excess(1.0) < 0.0:
        return math.nan
    if excess(0.0) >= 0.0:
        return 0.0
    return brentq(excess, 0.0, 1.0, xtol=1e-14, rtol=1e-14)


def climb_torque(rover: Rover, grade: float, weights: Sequence[float] | None = None, *, driven: int | None = None) -> float:
    """The equal torque [N m] of ``driven`` wheels (default all) in a steady straight climb of
    ``grade`` [rad] (negative: downhill); ``weights``: the wheel loads, if known."""
    if not abs(grade) < GRADE_LIMIT:
        raise ValueError(f"grade must be within +-45 deg, got {math.degrees(grade):.6g} deg")
    ch = rover.chassis
    if weights is None:
        weights = _loads_on_grade(rover, grade)[0]
    resistance = 0.0
    for w, load in zip(rover.wheels, weights):
        patch = contact(load, w.wheel_radius, w.wheel_width, w.soil)
        resistance += patch.compaction_resistance + patch.bulldozing_resistance
    # N T / r - sum(R_c + R_b) = m g sin(grade): each wheel's gross traction is T / r
    return rover.wheels[0].wheel_radius * (ch.planar_mass * ch.gravity * math.sin(grade) + resistance) / (driven or rover.n_wheels)


def holding_torque(rover: Rover, grade: float, *, driven: int | None = None) -> float:
    """The equal torque [N m] of ``driven`` wheels (default all) that holds the rover at rest on
    ``grade`` [rad]: at rest the soil's resistances do not act, only the weight along the slope."""
    ch = rover.chassis
    return rover.wheels[0].wheel_radius * ch.planar_mass * ch.gravity * math.sin(grade) / (driven or rover.n_wheels)


def steady_climb(rover: Rover, grade: float) -> SteadyClimb:
    """T_grade of model §8 on ``grade`` [rad]: the equal wheel torque of a steady straight
    climb, with each wheel's load and slip. Every wheel is driven. Wheels of another soil model,
    with slip sinkage or grousers climb on the unit's steady functions (:func:`steady_climb_on_pull`)."""
    if not 0.0 <= grade < GRADE_LIMIT:
        raise ValueError(f"grade must be within 0..45 deg, got {math.degrees(grade):.6g} deg")
    if any(w.soil_model != "thesis" or w.slip_sinkage != "none" or w.grouser_height > 0.0 for w in rover.wheels):
        return steady_climb_on_pull(rover, grade)
    weights, pitch = _loads_on_grade(rover, grade)
    torque = climb_torque(rover, grade, weights)
    slips = tuple(steady_slip(w, load, torque / w.wheel_radius) for w, load in zip(rover.wheels, weights))
    return SteadyClimb(grade, torque, tuple(weights), slips, pitch)


_SLIP_MAX = 1.0 - 1e-6  # a steady roll needs a hub that moves


def steady_climb_on_pull(rover: Rover, grade: float) -> SteadyClimb:
    """The steady straight climb of ``grade`` [rad] on the wheel unit's steady functions
    (:func:`wheel_fmu.steady.steady_point`, any soil model, slip sinkage, grousers): the equal
    torque at which the wheels' drawbar pulls carry the weight along the slope, each wheel at the
    slip where it develops that torque. Infeasible (torque and slips nan) where the torque of the
    first wheel to reach full slip cannot."""
    weights, pitch = _loads_on_grade(rover, grade)
    need = rover.chassis.planar_mass * rover.chassis.gravity * math.sin(grade)
    wheels = list(zip(rover.wheels, weights))

    def slip_at(w, load: float, torque: float) -> float:
        def excess(s: float) -> float:
            return steady_point(w, load, s).torque - torque

        if excess(0.0) >= 0.0:
            return 0.0
        return brentq(excess, 0.0, _SLIP_MAX, xtol=1e-12) if excess(_SLIP_MAX) >= 0.0 else math.nan

    def surplus(torque: float) -> float:
        return sum(steady_point(w, load, slip_at(w, load, torque)).drawbar_pull for w, load in wheels) - need

    most = min(steady_point(w, load, _SLIP_MAX).torque for w, load in wheels)
    if surplus(most) < 0.0:
        return SteadyClimb(grade, math.nan, tuple(weights), (math.nan,) * len(wheels), pitch)
    torque = 0.0 if surplus(0.0) >= 0.0 else brentq(surplus, 0.0, most, xtol=1e-9)
    return SteadyClimb(grade, torque, tuple(weights), tuple(slip_at(w, load, torque) for w, load in wheels), pitch)


def gradeability(rover: Rover, slip_limit: float = 1.0) -> float:
    """The steepest grade [rad] the rover climbs steadily with every wheel at slip <= ``slip_limit``."""
    if not 0.0 < slip_limit <= 1.0:
        raise ValueError(f"slip limit must be within (0, 1], got {slip_limit}")

    def climbs(grade: float) -> bool:
        point = steady_climb(rover, grade)
        return point.feasible and max(point.slip) <= slip_limit

    return _steepest(climbs, GRADE_LIMIT * (1.0 - 1e-9))


class MotorClimb(NamedTuple):
    """A steady climb at ``speed`` with a motor on every wheel: what the motors do, and whether they can (model §13)."""

    climb: SteadyClimb
    speed: float  # [m/s]
    motor_torque: float  # shaft torque, equal on every wheel [N m]
    motor_speed: tuple[float, ...]  # shaft speed of each wheel's motor [rad/s]
    bus_power: float  # every motor's electrical power and the hotel load [W]
    within: bool  # every motor inside its envelope and the bus within the battery's discharge limit


def motor_climb(rover: Rover, motor: Motor, battery: Battery, grade: float, speed: float) -> MotorClimb:
    """The steady climb of ``grade`` [rad] at ``speed`` [m/s] (every wheel at T_grade, each at its slip) through
    ``motor`` on every wheel, fed by ``battery`` at its initial charge."""
    climb = steady_climb(rover, grade)
    wheel_speeds = [speed / (w.wheel_radius * (1.0 - s)) if math.isfinite(s) and s < 1.0 else math.inf
                    for w, s in zip(rover.wheels, climb.slip)]
    tau = climb.torque / motor.gear_ratio
    shaft = tuple(motor.gear_ratio * omega for omega in wheel_speeds)
    inside = bool(climb.feasible and all(abs(tau) <= motor.torque_limit(w) * (1.0 + 1e-12) for w in shaft))
    bus = sum(demand(motor, climb.torque, omega).at(1.0) for omega in wheel_speeds) + battery.hotel_load if climb.feasible else math.inf
    return MotorClimb(climb, speed, tau, shaft, bus, bool(inside and bus <= battery.deliverable_power(battery.initial_soc)))


def envelope_torques(rover: Rover, motor: Motor, grade: float, speed: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Each wheel's torque [N m] and slip with its motor at the envelope while the rover moves at ``speed`` [m/s] on
    ``grade`` [rad] (the thesis' soil model): T_i = G tau_lim(G omega_i), omega_i = v / (r (1 - s_i)), s_i the slip
    at which wheel i develops T_i / r. Wheels at high slip turn faster and get less torque where power limits."""
    weights = _loads_on_grade(rover, grade)[0]
    torques, slips = [], []
    for w, load in zip(rover.wheels, weights):
        def shortfall(torque: float, w=w, load=load) -> float:
            s = steady_slip(w, load, torque / w.wheel_radius)
            if not (math.isfinite(s) and s < 1.0):
                return 1.0  # beyond what the soil carries: more than the envelope can be
            return torque - motor.gear_ratio * motor.torque_limit(motor.gear_ratio * speed / (w.wheel_radius * (1.0 - s)))

        full = motor.gear_ratio * motor.max_torque
        torque = full if shortfall(full) <= 0.0 else (0.0 if shortfall(0.0) >= 0.0 else brentq(shortfall, 0.0, full, xtol=1e-10))
        torques.append(torque)
        slips.append(steady_slip(w, load, torque / w.wheel_radius))
    return tuple(torques), tuple(slips)


def top_speed(rover: Rover, motor: Motor, grade: float) -> float:
    """The envelope's speed on ``grade`` [rad] [m/s]: the steady climb with every motor at its envelope (the fastest the
    motors allow, where a speed hold asking for more settles); 0 where even full torque does not climb."""
    weights = _loads_on_grade(rover, grade)[0]
    ch = rover.chassis
    resistance = 0.0
    for w, load in zip(rover.wheels, weights):
        patch = contact(load, w.wheel_radius, w.wheel_width, w.soil)
        resistance += patch.compaction_resistance + patch.bulldozing_resistance
    need = ch.planar_mass * ch.gravity * math.sin(grade) + resistance

    def surplus(speed: float) -> float:
        torques = envelope_torques(rover, motor, grade, speed)[0]
        return sum(t / w.wheel_radius for t, w in zip(torques, rover.wheels)) - need

    fastest = rover.wheels[0].wheel_radius * motor.max_speed / motor.gear_ratio  # no slip, the motor at omega_max
    if surplus(0.0) < 0.0:
        return 0.0
    return fastest if surplus(fastest) >= 0.0 else brentq(surplus, 0.0, fastest, xtol=1e-10)


def motor_gradeability(rover: Rover, motor: Motor, battery: Battery, speed: float, slip_limit: float = 1.0) -> float:
    """The steepest grade [rad] the rover climbs steadily at ``speed`` [m/s] with the motors inside their envelope,
    the bus within the battery's discharge limit and every wheel at slip <= ``slip_limit``."""

    def climbs(grade: float) -> bool:
        point = motor_climb(rover, motor, battery, grade, speed)
        return (top_speed(rover, motor, grade) >= speed and point.bus_power <= battery.deliverable_power(battery.initial_soc)
                and point.climb.feasible and max(point.climb.slip) <= slip_limit)

    return _steepest(climbs, gradeability(rover, slip_limit))


def _steepest(climbs: Callable[[float], bool], high: float) -> float:
    """The steepest grade in [0, ``high``] [rad] where ``climbs`` holds (to 1e-7 rad; it holds below where it holds)."""
    low = 0.0
    if not climbs(low):
        return 0.0
    if climbs(high):
        return high
    while high - low > 1e-7:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if climbs(mid) else (low, mid)
    return low


def grade_table(wheel_counts: Sequence[int], grades_deg: Sequence[float], slip_limit: float = 1.0, *,
                drivetrain: tuple[Motor, Battery] | None = None, speed: float | None = None) -> list[dict]:
    """Per configuration: its gradeability and, per grade, T_grade, loads and slips (JSON-able; slips None where infeasible).
    With a ``drivetrain`` (a motor on every wheel, the battery), also the fastest steady climb of each grade
    (``top_speed_kmh``) and at ``speed`` [m/s] the motor-limited gradeability and each grade's motor torque and speeds."""
    rows = []
    for n in wheel_counts:
        rover = Rover.default(n)
        climbs = []
        for deg in grades_deg:
            p = steady_climb(rover, math.radians(deg))
            climbs.append({"grade_deg": deg, "T_grade": p.torque, "wheel_load": list(p.wheel_load),
                           "slip": [s if math.isfinite(s) else None for s in p.slip], "feasible": p.feasible})
            if drivetrain is not None:
                climbs[-1]["top_speed_kmh"] = 3.6 * top_speed(rover, drivetrain[0], math.radians(deg))
                if speed is not None:
                    m = motor_climb(rover, *drivetrain, math.radians(deg), speed)
                    climbs[-1].update(motor_torque=m.motor_torque, motor_speed=list(m.motor_speed) if m.climb.feasible else None,
                                      bus_power=m.bus_power if m.within else None, within_motor_limits=m.within)
        row = {"n_wheels": n, "slip_limit": slip_limit, "gradeability_deg": math.degrees(gradeability(rover, slip_limit)), "grades": climbs}
        if drivetrain is not None and speed is not None:
            row.update(speed_kmh=3.6 * speed, gradeability_motor_deg=math.degrees(motor_gradeability(rover, *drivetrain, speed, slip_limit)))
        rows.append(row)
    return rows


def format_grade_table(rows: list[dict]) -> str:
    top = f" {'top [km/h]':>9}" if rows and rows[0]["grades"] and "top_speed_kmh" in rows[0]["grades"][0] else ""
    lines = [f"{'N':>3} {'grade [deg]':>11} {'T_grade [N m]':>14} {'W front..rear [N]':>28} {'slip front..rear':>24}{top}"]
    for row in rows:
        n = row["n_wheels"]
        for c in row["grades"]:
            loads = c["wheel_load"]
            slips = c["slip"]
            load_text = f"{loads[0]:.0f} .. {loads[n - 1]:.0f}"
            slip_text = "cannot climb" if not c["feasible"] else f"{slips[0]:.3f} .. {slips[n - 1]:.3f}"
            top = f" {c['top_speed_kmh']:>9.2f}" if "top_speed_kmh" in c else ""
            lines.append(f"{n:>3} {c['grade_deg']:>11.1f} {c['T_grade']:>14.1f} {load_text:>28} {slip_text:>24}{top}")
        lines.append(f"{n:>3} gradeability at slip <= {row['slip_limit']:g}: {row['gradeability_deg']:.2f} deg")
        if "gradeability_motor_deg" in row:
            lines.append(f"{n:>3} gradeability with the motors at {row['speed_kmh']:g} km/h: {row['gradeability_motor_deg']:.2f} deg")
    return "\n".join(lines)
