"""Speed hold (SPEC §8): a PI controller from the chassis speed to a common motor torque.

The torque is Kp e + I with e = v_target - v_x [m/s], limited to
+-``torque_limit`` per motor. The integral I [N m] grows by Ki e dt only
while that does not push the torque further into the limit (conditional
integration), and is itself kept within the limit: anti-windup, so the
controller recovers at once when a stall or a slope lets go. Standard library only.
"""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT_TORQUE_LIMIT = 600.0  # [N m] per motor: about 1.8 T_min of the 4-wheel rover


@dataclass(frozen=True)
class SpeedHoldGains:
    """``gain`` Kp [N m s/m], ``integral_gain`` Ki [N m/m], ``torque_limit`` [N m] per motor."""

    gain: float
    integral_gain: float
    torque_limit: float = DEFAULT_TORQUE_LIMIT

    def __post_init__(self) -> None:
        if self.gain < 0.0 or self.integral_gain < 0.0 or not self.torque_limit > 0.0:
            raise ValueError(f"speed hold needs gains >= 0 and a positive torque limit, got {self}")


def speed_hold_gains(planar_mass: float, wheel_radius: float, driven_wheels: int, *, bandwidth: float = 0.5,
                     torque_limit: float = DEFAULT_TORQUE_LIMIT) -> SpeedHoldGains:
    """Gains placing both closed-loop poles of m dv/dt = N T / r at -``bandwidth`` [rad/s]
    (critically damped): Kp = 2 w m r / N, Ki = w^2 m r / N."""
    scale = planar_mass * wheel_radius / driven_wheels
    return SpeedHoldGains(2.0 * bandwidth * scale, bandwidth * bandwidth * scale, torque_limit)


def limited(torque: float, limit: float) -> float:
    return min(max(torque, -limit), limit)


def hold_torque(gains: SpeedHoldGains, integral: float, target: float, speed: float) -> float:
    """The motor torque [N m] commanded at speed error ``target - speed``."""
    return limited(gains.gain * (target - speed) + integral, gains.torque_limit)


def integral_rate(gains: SpeedHoldGains, integral: float, target: float, speed: float) -> float:
    """dI/dt [N m/s]: Ki e, or 0 while the torque is in its limit and e would push it further
    (conditional integration)."""
    error = target - speed
    unlimited = gains.gain * error + integral
    if abs(unlimited) >= gains.torque_limit and error * unlimited > 0.0:
        return 0.0
    return gains.integral_gain * error


def advance_integral(gains: SpeedHoldGains, integral: float, target: float, speed: float, h: float) -> float:
    """The integral after ``h`` [s] with the error held, kept within the limit."""
    return limited(integral + integral_rate(gains, integral, target, speed) * h, gains.torque_limit)


def drive_torque(schedule_torque: float, share: float, hold: float, limit: float) -> float:
    """A wheel's torque [N m]: its schedule's plus ``share`` of the hold torque, within the motor's
    limit; a wheel without a share (not driven, a failed motor) keeps its schedule's."""
    return limited(schedule_torque + share * hold, limit) if share != 0.0 else schedule_torque
