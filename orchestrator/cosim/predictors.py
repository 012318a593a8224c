"""Input predictors: what an input holds over a communication step [t, t + h].

A predictor is chosen per connection. Those that look back use the values
exchanged at t and at the step before; the trapezoid looks ahead, at the
source's output after the source has stepped (available under Gauss-Seidel
when the source steps before the target):

- ``hold``: u(t), exact for sources that change only at communication
  points (FMI variability ``discrete``), first order otherwise;
- ``linear``: u(t) + (u(t) - u(t - h)) / 2, the extrapolated mean over the
  step, second order;
- ``trapezoid``: (u(t) + u~(t + h) + d) / 2, the mean of the exchanged value
  and the source's end-of-step output u~ (computed under the source's own
  predicted inputs), corrected by the defect d = u(t) - u~(t) of the step
  before; the correction is dropped on a step where a discrete signal of the
  system changed. Second order, and it follows a fast source within the step.
- ``self``: u(t), for a target unit that predicts the input over the step
  itself from the values at the communication points (as FMI's input
  derivatives would let it); judged as linear extrapolation, which is what
  such a unit does.
- ``sample``: u(t), for a target that only samples the input at the
  communication points — a stateless unit whose outputs the system predicts
  where they are used, or a controller acting on the value it samples:
  holding is what it is meant to see, so the step control does not judge it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Predictor:
    name: str
    gain: float  # held = u + gain * (u - u_prev) for the predictors that look back
    looks_ahead: bool = False
    judged_gain: float | None = None  # what the target itself extrapolates with, for the coupling defect (None: gain)
    sampled: bool = False  # the target only samples it: held exactly, never judged

    @property
    def judged(self) -> float:
        return self.gain if self.judged_gain is None else self.judged_gain


HOLD = Predictor("hold", 0.0)
LINEAR = Predictor("linear", 0.5)
TRAPEZOID = Predictor("trapezoid", 0.0, looks_ahead=True)
SELF = Predictor("self", 0.0, judged_gain=LINEAR.gain)
SAMPLE = Predictor("sample", 0.0, sampled=True)
PREDICTORS = {p.name: p for p in (HOLD, LINEAR, TRAPEZOID, SELF, SAMPLE)}

# Policies name the predictor of every connection that does not name its own.
POLICIES = ("hold", "linear")


def choose(policy: str, *, discrete: bool, source_steps_first: bool, own: str | None = None) -> Predictor:
    """The predictor of one connection.

    ``own`` is the connection's own choice; otherwise discrete sources hold,
    and under ``linear`` a continuous source that steps first is followed by
    the trapezoid, any other by linear extrapolation.
    """
    if own is not None:
        return PREDICTORS[own]
    if discrete or policy == "hold":
        return HOLD
    return TRAPEZOID if source_steps_first else LINEAR
