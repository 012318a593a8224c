"""Step policies: who owns a run's time grid, behind one ``done()`` / ``step()`` loop.

:class:`FixedSteps` takes steps of one length. :class:`AdaptiveSteps`
configures error-controlled steps; a :class:`StepController` runs them over
one execution, deciding how long the next step is and whether the last one
stands:

- **Error estimate**: after each step the coupling defect of every continuous
  input, |held - (u(t) + u(t + h)) / 2| (:meth:`~.algorithms.CouplingAlgorithm.coupling_defect`),
  over ``tolerance`` times the input's scale: the largest magnitude it has had
  in the run, but at least 1 % of the largest that any input of the same unit
  has had (and ``scale_floor``), so that a lateral force setting in from zero
  is measured against the system's forces; an input whose variable declares
  a ``nominal`` is measured against that instead (FMI: the magnitude an
  absolute tolerance is taken from), so that a unit can say that a
  centimetre of terrain matters however high the terrain lies. The error is
  the largest ratio.
  The defect is the local error of the input's predictor, of second order in h.
- **PI control** (Gustafsson): h_next = h * safety * err^(-0.7/2) * err_prev^(0.4/2),
  the change limited to 0.2x - 2x per step.
- **Rejection**: a step whose error exceeds 1 is rolled back (every unit's
  FMU state and the master's, :meth:`~.execution.Execution.save_state`) and
  retried shorter, unless ``reject`` is off, a unit cannot save its state
  (its FMU's canGetAndSetFMUstate is false) or it was the shortest step. The
  state is not saved for a step no longer than the last accepted one whose
  error was below 0.25 (saving costs more than such a step's rare rejection);
  one that exceeds the tolerance all the same is kept, counted in
  ``kept_over_tolerance``, and the next step shrinks.
- **Grid**: every step is a whole number of quanta of ``min_step``; the time
  counts quanta (never a running sum), so steps land exactly on the stop time
  and on the **breakpoints**: each unit's ``next_event`` output (its schedule's
  next switch), the manipulators' next action (``next_time(t)``) and the
  caller's own (checkpoints). After a breakpoint, or wherever a discrete input
  changed, the controller restarts from the first step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .manipulators import TIME_TOLERANCE
from .observers import on_grid

_ORDER = 2  # the defect's order in h: the exponents of the PI controller are over it
_GROW = 2.0
_SHRINK = 0.2
_GROUP_SHARE = 0.01  # of the magnitudes of inputs of the same unit, the least an input's scale is
_SAFE_ERROR = 0.25  # a step no longer than the last, whose error was below this, is taken without saving the state


@dataclass(frozen=True)
class AdaptiveSteps:
    """Settings of error-controlled communication steps (see the module's text); times in s."""

    tolerance: float = 1e-3
    min_step: float = 1e-4
    max_step: float = 0.1
    reject: bool = True
    safety: float = 0.9
    scale_floor: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("tolerance", "min_step", "max_step", "safety", "scale_floor"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if self.max_step < self.min_step:
            raise ValueError(f"max_step ({self.max_step!r}) must not be below min_step ({self.min_step!r})")


@dataclass
class StepStatistics:
    """What the controller did: accepted and rejected steps, the shortest and longest accepted [s]."""

    steps: int = 0
    rejected: int = 0
    min_step: float = math.inf
    max_step: float = 0.0
    unsaved: int = 0  # steps over the tolerance kept because they had been judged safe (no state saved)

    def as_metadata(self) -> dict:
        return {"steps": self.steps, "rejected_steps": self.rejected, "kept_over_tolerance": self.unsaved,
                "min_step_used": self.min_step if self.steps else None, "max_step_used": self.max_step if self.steps else None}


class FixedSteps:
    """Steps of ``step_size`` [s] over one initialized execution until it has taken ``n_steps``. Use::

        while not policy.done():
            policy.step()
    """

    def __init__(self, execution, step_size: float, n_steps: int) -> None:
        self.execution = execution
        self.step_size = step_size
        self.n_steps = n_steps

    def done(self) -> bool:
        return self.execution.steps >= self.n_steps

    def step(self) -> None:
        """One step; the observers see it."""
        self.execution.step(self.step_size)

    def at_multiple(self, steps: int) -> bool:
        """Whether the time now is a whole number of ``steps`` steps from the start."""
        return self.execution.steps % steps == 0

    def metadata(self) -> dict:
        taken = self.execution.steps
        return {"steps": taken, "rejected_steps": 0, "min_step_used": self.step_size if taken else None,
                "max_step_used": self.step_size if taken else None}

    def state(self) -> None:
        return None  # the execution's step count is all it needs

    def restore(self, state: None) -> None:
        pass


class StepController:
    """Adaptive steps over one initialized execution, from its current time to ``stop_time``.

    ``first_step`` is the step tried first and after every restart; ``breaks(t)``
    gives the caller's own next breakpoint after ``t`` (None: none). Use::

        while not controller.done():
            controller.step()   # one accepted step (rejected ones are retried inside)
    """

    def __init__(self, execution, control: AdaptiveSteps, stop_time: float, first_step: float, breaks=None) -> None:
        self.execution = execution
        self.control = control
        self.quantum = q = control.min_step
        self.origin = execution.start_time
        self.k_stop = round((stop_time - self.origin) / q)
        if abs(self.origin + self.k_stop * q - stop_time) > 1e-9 * max(1.0, abs(stop_time)):
            raise ValueError(f"the run length {stop_time - self.origin} s is not a whole number of min_step ({q} s)")
        self.m_max = max(1, int(math.floor(control.max_step / q + 1e-9)))
        self.m_first = min(max(1, round(first_step / q)), self.m_max)
        self.m = self.m_first
        self.err_prev = 1.0
        alg = execution.algorithm
        variables = [execution.bound.unit(unit).variable(variable) for unit, variable in alg.continuous_names]
        units = [v.unit or "" for v in variables]
        kinds = sorted(set(units))
        nominal = [v.nominal for v in variables]
        self._declared = np.array([n is not None for n in nominal], dtype=bool)
        self._nominal = np.array([n if n is not None else 0.0 for n in nominal])
        self._group = np.array([kinds.index(u) for u in units], dtype=np.intp)
        self._group_scale = np.full(len(kinds), control.scale_floor)
        self._own_scale = np.full(len(units), control.scale_floor)
        self.scale = np.full(len(units), control.scale_floor)
        self._ratio = np.zeros(len(units))
        self._event_units = [u for u in execution.bound.units if u.next_event is not None]
        self.breaks = breaks
        # rolling back needs every unit's FMU state
        self.reject = control.reject and all(u.fmu.model_description.coSimulation.canGetAndSetFMUstate for u in execution.bound.units)
        self.stats = StepStatistics()
        self._last_m, self._last_error = 0, math.inf  # the last accepted step, for _safe
        self._update_scale()

    # --- the loop ------------------------------------------------------------
    def done(self) -> bool:
        return self._k_now() >= self.k_stop

    def step(self) -> None:
        """Take one accepted step (and any rejected tries before it); the observers see it."""
        ex = self.execution
        while True:
            m, lands = self._plan()
            h = m * self.quantum
            saved = ex.save_state() if self.reject and m > 1 and not self._safe(m) else None
            try:
                ex.step(h, quantum=self.quantum, observe=False)
                err = self.error()
                # a switch at the step's end shows in the inputs' end values through direct
                # feedthrough: the defect is then no error of this step, which stands
                switched = lands or ex.algorithm.discrete_inputs_changed()
                if not switched and not err <= 1.0 and saved is None and m > 1:
                    self.stats.unsaved += 1  # judged safe, it was not: kept, and the next step shrinks
                if saved is not None and not switched and not err <= 1.0:  # NaN: rejected too
                    ex.restore_state(saved)
                    self.stats.rejected += 1
                    shrink = _SHRINK if not math.isfinite(err) else max(_SHRINK, self.control.safety * err ** (-1.0 / _ORDER))
                    self.m = max(1, min(m - 1, int(m * shrink)))
                    continue
            finally:
                if saved is not None:
                    ex.free_state(saved)
            self._accept(m, h, err, restart=switched)
            ex.notify()
            return

    def error(self) -> float:
        """The last step's error: its largest coupling defect over tolerance times scale (<= 1: within tolerance)."""
        defect = self.execution.algorithm.coupling_defect()
        if not len(defect):
            return 0.0
        np.divide(defect, self.scale, out=self._ratio)
        return float(self._ratio.max()) / self.control.tolerance

    def at_multiple(self, quanta: int) -> bool:
        """Whether the time now is a whole number of ``quanta`` quanta (of ``min_step``) from the start."""
        return on_grid(self.execution.time, self.origin, quanta * self.quantum)

    def metadata(self) -> dict:
        return {**self.stats.as_metadata(), "rejection": self.reject}

    # --- inside ---------------------------------------------------------------
    def _safe(self, m: int) -> bool:
        """Whether a step of ``m`` quanta is so unlikely to be rejected that saving the state for it
        is not worth its cost: no longer than the last accepted one, whose error was below a quarter."""
        return self._last_error < _SAFE_ERROR and m <= self._last_m

    def _k_now(self) -> int:
        return round((self.execution.time - self.origin) / self.quantum)

    def _plan(self) -> tuple[int, bool]:
        """(quanta of the next step, whether it ends on a breakpoint)."""
        k_now = self._k_now()
        k_break = min(self.k_stop, self._next_break(k_now))
        remaining = k_break - k_now
        if remaining <= self.m:
            return remaining, True
        if remaining < 2 * self.m:  # two even steps rather than a long one and a sliver
            return (remaining + 1) // 2, False
        return self.m, False

    def _next_break(self, k_now: int) -> int:
        t = self.execution.time
        times = [self.execution.value(u.name, u.next_event.name) for u in self._event_units]
        times += [m.next_time(t) for m in self.execution.manipulators]
        if self.breaks is not None:
            times.append(self.breaks(t))
        k_best = self.k_stop
        for when in times:
            if when is None or not math.isfinite(when) or when <= t + TIME_TOLERANCE:
                continue
            # the first communication point at or after it, as a fixed step would meet it
            k = math.ceil((when - self.origin) / self.quantum - 1e-9)
            if k_now < k < k_best:
                k_best = k
        return k_best

    def _accept(self, m: int, h: float, err: float, restart: bool) -> None:
        self._last_m, self._last_error = m, (err if math.isfinite(err) and not restart else math.inf)
        s = self.stats
        s.steps += 1
        s.min_step = min(s.min_step, h)
        s.max_step = max(s.max_step, h)
        self._update_scale()
        if restart:
            self.m, self.err_prev = self.m_first, 1.0
            return
        if not math.isfinite(err):  # kept only because it was the shortest step
            factor = _SHRINK
        elif err > 0.0:
            c = self.control
            factor = c.safety * err ** (-0.7 / _ORDER) * self.err_prev ** (0.4 / _ORDER)
            self.err_prev = max(err, 1e-4)
        else:
            factor = _GROW
        factor = min(_GROW, max(_SHRINK, factor))
        # grow from the step planned, not from a step cut short to land
        self.m = min(self.m_max, max(1, round(max(m, self.m) * factor)))

    def _update_scale(self) -> None:
        magnitude = np.abs(self.execution.algorithm.continuous_inputs())
        np.maximum(self._own_scale, magnitude, out=self._own_scale)
        np.maximum.at(self._group_scale, self._group, magnitude)
        self._settle_scale()

    def _settle_scale(self) -> None:
        np.maximum(self._own_scale, _GROUP_SHARE * self._group_scale.take(self._group), out=self.scale)
        np.copyto(self.scale, self._nominal, where=self._declared)

    # --- checkpoints ------------------------------------------------------------
    def state(self) -> dict:
        s = self.stats
        return {"m": self.m, "err_prev": self.err_prev, "own_scale": self._own_scale.copy(), "group_scale": self._group_scale.copy(),
                "last": (self._last_m, self._last_error), "stats": (s.steps, s.rejected, s.min_step, s.max_step, s.unsaved)}

    def restore(self, state: dict) -> None:
        self.m, self.err_prev = state["m"], state["err_prev"]
        self._last_m, self._last_error = state["last"]
        np.copyto(self._own_scale, state["own_scale"])
        np.copyto(self._group_scale, state["group_scale"])
        self._settle_scale()
        self.stats = StepStatistics(*state["stats"])
