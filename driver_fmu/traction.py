"""Traction control: each driven wheel's torque cut while its slip runs past a target.

The wheel gets T = (1 - f) T_cmd, its command less the fraction f in [0, 2] of it,

    f = f_I + gain phi_P max(e, 0),         e = s sign(T_cmd) - s_target,
    df_I/dt = rate (phi_I max(e, 0) + min(e, 0)),   f_I held in [0, 2],
    phi_P = min(1, |omega| / FULL_GAIN_SPIN),   phi_I = min(1, |omega| / FULL_RATE_SPIN),

s the wheel's slip ratio (Eq. 3.6) and omega its spin rate. The slip counts in the torque's
direction: a wheel spinning up under drive and one skidding under a braking command are both
cut; a wheel whose slip the torque does not drive lets its cut recover at ``rate`` times the
target. A cut past 1 turns the torque against the command, up to the command's size: it
spins an over-spinning wheel down, which a wheel in the air (no ground to slow it) would not
otherwise do before it lands.

The integral finds the torque the ground bears at the target; the proportional part answers at
once when the ground gives way (a wheel unloading over a crater rim or a rock loses half its
load in a twentieth of a second, faster than the integral follows). The proportional part fades
below FULL_GAIN_SPIN because the slip answers a torque change with a gain near (1 - s)/(J omega),
which grows without bound as the wheel slows: at full gain a slow wheel's loop through the
master's exchange of torque and slip would be unstable (the integral's loop gain, the command
over the soil's r dH/ds, stays bounded). The integral's cutting fades below FULL_RATE_SPIN
because near rest the slip ratio is the quotient of two small speeds (regularised by v_eps),
which says nothing of a wheel digging in: a rover held or starting on a grade is not let go.
At the defaults a slip 0.025 past the target cuts half the command at once, 0.05 past it the
whole command; with the wheel's J = 9.5 kg m2 and a 5 ms exchange step the proportional loop's
gain stays below 1.3 at full command, and a 5 ms record shows no chatter on the crater field.

The target is the user's trade: in the thesis' soil a wheel needs s = 0.18 to roll steadily on
level ground and more on a grade (``rover-cosim static --grade``), so a target near that caps
the grade the rover climbs.
"""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT_SLIP_TARGET = 0.2
DEFAULT_RATE = 200.0  # [1/s per unit slip]
DEFAULT_GAIN = 20.0  # [per unit slip]
FULL_GAIN_SPIN = 4.0  # [rad/s]
FULL_RATE_SPIN = 0.5  # [rad/s]
MAX_CUT = 2.0  # the torque turned against the command up to the command's size


@dataclass(frozen=True)
class TractionControl:
    """Limit every driven wheel's slip to ``slip_target`` by cutting its torque (module text)."""

    slip_target: float = DEFAULT_SLIP_TARGET
    rate: float = DEFAULT_RATE
    gain: float = DEFAULT_GAIN

    def __post_init__(self) -> None:
        if not 0.0 < self.slip_target < 1.0:
            raise ValueError(f"slip_target: expected a slip ratio in (0, 1), got {self.slip_target}")
        if not self.rate > 0.0:
            raise ValueError(f"rate: expected a positive rate [1/s per unit slip], got {self.rate}")
        if not self.gain >= 0.0:
            raise ValueError(f"gain: expected a gain >= 0 [per unit slip], got {self.gain}")

    def excess(self, command: float, slip: float) -> float:
        """The slip past the target in the direction of the torque ``command``."""
        along = slip if command > 0.0 else (-slip if command < 0.0 else 0.0)
        return along - self.slip_target

    def integral_rate(self, command: float, slip: float, omega: float) -> float:
        """df_I/dt [1/s] at the torque ``command`` [N m], the ``slip`` and the spin ``omega`` [rad/s], inside the bounds."""
        excess = self.excess(command, slip)
        return self.rate * (excess * _fade(omega, FULL_RATE_SPIN) if excess > 0.0 else excess)

    def advance(self, integral: float, command: float, slip: float, omega: float, step: float) -> float:
        """The cut's integral f_I after ``step`` [s] with the torque ``command`` [N m], the ``slip`` and the spin
        ``omega`` [rad/s] held over it."""
        integral += step * self.integral_rate(command, slip, omega)
        return 0.0 if integral < 0.0 else (MAX_CUT if integral > MAX_CUT else integral)

    def torque(self, command: float, integral: float, slip: float, omega: float) -> float:
        """The torque the wheel gets [N m] from its ``command`` [N m], the cut's ``integral``, its ``slip`` and spin ``omega`` [rad/s]."""
        excess = self.excess(command, slip)
        cut = integral + self.gain * _fade(omega, FULL_GAIN_SPIN) * excess if excess > 0.0 else integral
        return command if cut == 0.0 else (1.0 - min(cut, MAX_CUT)) * command


def _fade(omega: float, full: float) -> float:
    spin = abs(omega)
    return 1.0 if spin >= full else spin / full
