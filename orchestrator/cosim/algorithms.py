"""Coupling algorithms: how the units' values are exchanged at a communication
point and how the units are stepped over one communication step.

An algorithm compiles the bound system once into index arrays over two
preallocated buffers: ``y`` holds every output read (connected or recorded),
``u`` every connected input. Each FMU call then reads or writes a contiguous
slice of a buffer through a ctypes view, and a connection is one entry of an
index array (with its linear transformation), so the hot loop does a handful
of numpy operations per unit and no per-value Python work.

- :class:`GaussSeidel` exchanges in the order of the declared output
  dependencies and steps each unit before the units its direct-feedthrough
  outputs feed (:mod:`.ordering`), which can then follow its end-of-step
  outputs (the trapezoid predictor).
- :class:`Jacobi` exchanges the same way and steps every unit on inputs
  extrapolated from the communication points only, none looking ahead.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..fmi import Instance, vr_array
from . import predictors
from .bound import BoundConnection, BoundSignal, BoundSystem, BoundUnit
from .ordering import connected_inputs, exchange_rounds, feeds_through, gauss_seidel_order
from .system import ConfigurationError


def _is_identity(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all(a == 1.0) and np.all(b == 0.0))


def _vrs(unit: BoundUnit, names: list[str]) -> ctypes.Array:
    return vr_array([unit.variable(n).value_reference for n in names])


def _view(array: np.ndarray, start: int, stop: int) -> ctypes.Array:
    """A ctypes double array sharing ``array[start:stop]``'s memory."""
    return (ctypes.c_double * (stop - start)).from_buffer(array, start * array.itemsize)


# what an exchange plan's operation does (kept as small ints: the hot loop compares them per operation)
READ, WRITE, FILL = 0, 1, 2


class PlanOp(NamedTuple):
    """One operation of an exchange plan: READ ``vrs`` of instance ``target`` into ``view`` (a slice of y),
    WRITE ``view`` (a slice of u) to them, or FILL u from y (``target`` is then a :class:`_Fill`)."""

    kind: int
    target: object
    vrs: ctypes.Array | None
    view: ctypes.Array | None


@dataclass
class _Get:
    """Read ``names`` of ``unit`` into y[start:stop]."""

    unit: BoundUnit
    names: list[str]
    start: int
    stop: int
    view: ctypes.Array | None = None

    def __post_init__(self) -> None:
        self.vrs = _vrs(self.unit, self.names)


@dataclass
class _Set:
    """Set u[start:stop] (filled from y[sources] as a * y + b) on ``unit``'s inputs ``vrs``."""

    unit: BoundUnit
    vrs: ctypes.Array
    start: int
    stop: int
    sources: np.ndarray
    a: np.ndarray
    b: np.ndarray
    view: ctypes.Array | None = None


@dataclass
class _Fill:
    """u[start:stop] = a * y[sources] + b: the inputs of consecutive set operations of one round, in one go."""

    sources: np.ndarray
    start: int
    stop: int
    a: np.ndarray
    b: np.ndarray
    identity: bool = True
    target: np.ndarray | None = None


@dataclass
class _Stage:
    """One unit's part of the step phase."""

    unit: BoundUnit
    set_inputs: bool  # its predicted inputs differ from the exchanged ones
    vrs: ctypes.Array | None  # all its connected inputs
    start: int
    stop: int
    ahead: np.ndarray | None  # u positions of its trapezoid inputs
    ahead_sources: np.ndarray | None
    ahead_a: np.ndarray | None
    ahead_b: np.ndarray | None
    read_ahead: _Get | None  # its connected outputs after its step, into y_ahead
    view: ctypes.Array | None = None
    ahead_identity: bool = True
    ahead_at: slice | np.ndarray | None = None  # ``ahead`` as a slice where it is contiguous (cheaper than fancy indexing)
    ahead_values: np.ndarray | None = None  # scratch

    def __post_init__(self) -> None:
        if self.ahead is not None:
            self.ahead_identity = _is_identity(self.ahead_a, self.ahead_b)
            first = int(self.ahead[0])
            contiguous = np.array_equal(self.ahead, np.arange(first, first + len(self.ahead)))
            self.ahead_at = slice(first, first + len(self.ahead)) if contiguous else self.ahead
            self.ahead_values = np.zeros(len(self.ahead))


class CouplingAlgorithm:
    """Exchange and step of a bound system; subclasses give the orders."""

    name = ""

    def __init__(self, bound: BoundSystem, policy: str = "linear") -> None:
        if policy not in predictors.POLICIES:
            raise ValueError(f"predictor policy must be one of {', '.join(predictors.POLICIES)}, got {policy!r}")
        self.bound = bound
        self.policy = policy
        self.step_units = self.step_order(bound)
        rank = {u.name: i for i, u in enumerate(self.step_units)}
        problems = []
        self.predictors = {}
        for c in bound.connections:
            own = c.connection.predictor
            if own is not None and own not in predictors.PREDICTORS:
                problems.append(f"connection {c.label}: unknown predictor {own!r} (known: {', '.join(predictors.PREDICTORS)})")
                continue
            chosen = predictors.choose(policy, discrete=c.discrete, source_steps_first=self.can_look_ahead(c, rank), own=own)
            if chosen.looks_ahead and not self.can_look_ahead(c, rank):
                problems.append(f"connection {c.label}: the trapezoid predictor needs {c.source.name} to step before {c.target.name} ({self.name})")
            self.predictors[id(c)] = chosen
        if problems:
            raise ConfigurationError(problems)
        self._layout(bound)
        self.has_previous = False
        self.h_prev = 0.0  # the step before, for extrapolating over a step of another length
        self.recorded_now = False
        self._discrete_prev = b""  # the discrete inputs of the last step, as bytes (the cheapest exact comparison)

    # --- orders, per algorithm -------------------------------------------
    def step_order(self, bound: BoundSystem) -> list[BoundUnit]:
        raise NotImplementedError

    def can_look_ahead(self, c: BoundConnection, rank: dict[str, int]) -> bool:
        return False

    # --- compiling ---------------------------------------------------------
    def _layout(self, bound: BoundSystem) -> None:
        """Positions in the buffers, the exchange's get and set operations, the signals and the step phase."""
        read_round, write_round = exchange_rounds(bound.units, bound.connections)
        by_target = {(c.target.name, c.target_variable.name): c for c in bound.connections}
        self._layout_outputs(bound, read_round, write_round, by_target)
        self._layout_inputs(bound, write_round, by_target)
        self._layout_predictions(bound)
        self._layout_signals(bound)
        self._layout_stages(by_target)

    def _layout_outputs(self, bound: BoundSystem, read_round: dict, write_round: dict, by_target: dict) -> None:
        """Outputs into y, per unit: the connected ones by exchange round, then those read only for recording."""
        inputs_of = connected_inputs(bound.connections)
        recorded: dict[str, list] = {}
        for s in bound.signals:
            if s.variable.is_real:  # the others are read apart (_layout_signals)
                recorded.setdefault(s.unit.name, []).append(s)
        self.y_pos: dict[tuple[str, str], int] = {}
        self._gets: list[tuple[int, _Get]] = []  # (round, op): connected outputs
        self._early: dict[int, _Get] = {}  # id of a unit's last connected get -> the same get with the recorded outputs ready then
        self._record_gets: list[_Get] = []  # per unit: every output it reads only for recording
        self._late: list[_Get] = []  # per unit: recorded outputs not ready at its last connected get
        self.connected_names: list[tuple[str, str]] = []
        n_y = 0
        for unit in bound.units:
            groups: dict[int, list[str]] = {}
            for key in sorted((k for k in read_round if k[0] == unit.name), key=lambda k: (read_round[k], unit.variable(k[1]).value_reference)):
                groups.setdefault(read_round[key], []).append(key[1])
            last_get = None
            for r, names in sorted(groups.items()):
                start = n_y
                for name in names:
                    self.y_pos[(unit.name, name)] = n_y
                    self.connected_names.append((unit.name, name))
                    n_y += 1
                last_get = _Get(unit, names, start, n_y)
                self._gets.append((r, last_get))
            last_round = max(groups) if groups else -1
            extra = [s.variable.name for s in recorded.get(unit.name, [])
                     if (unit.name, s.variable.name) not in self.y_pos and (unit.name, s.variable.name) not in by_target]
            extra = list(dict.fromkeys(extra))

            def ready(name: str, unit=unit, last_round=last_round) -> bool:
                # readable with the unit's last connected get: every connected input it depends on is set by then
                var = unit.variable(name)
                return var.causality == "output" and all(
                    write_round[(unit.name, i)] < last_round for i in inputs_of.get(unit.name, ()) if feeds_through(var, i))

            early = [n for n in extra if last_get is not None and ready(n)]
            late = [n for n in extra if n not in early]
            start = n_y
            for name in early + late:
                self.y_pos[(unit.name, name)] = n_y
                n_y += 1
            if early:
                self._early[id(last_get)] = _Get(unit, [*last_get.names, *early], last_get.start, start + len(early))
            if extra:
                self._record_gets.append(_Get(unit, early + late, start, n_y))
            if late:
                self._late.append(_Get(unit, late, start + len(early), n_y))
        self.y = np.zeros(n_y)
        self.y_ahead = np.zeros(n_y)
        self.connected_positions = np.array([self.y_pos[k] for k in self.connected_names], dtype=np.intp)
        self.connected_keys = frozenset(self.connected_names)

    def _layout_inputs(self, bound: BoundSystem, write_round: dict, by_target: dict) -> None:
        """Connected inputs into u, per unit by exchange round, each set operation with its sources in y."""
        self.u_pos: dict[tuple[str, str], int] = {}
        self._sets: list[tuple[int, _Set]] = []
        n_u = 0
        for unit in bound.units:
            groups: dict[int, list[str]] = {}
            for key in sorted((k for k in write_round if k[0] == unit.name), key=lambda k: (write_round[k], unit.variable(k[1]).value_reference)):
                groups.setdefault(write_round[key], []).append(key[1])
            for r, names in sorted(groups.items()):
                start = n_u
                for name in names:
                    self.u_pos[(unit.name, name)] = n_u
                    n_u += 1
                conns = [by_target[(unit.name, n)] for n in names]
                a = np.array([c.a for c in conns])
                b = np.array([c.b for c in conns])
                sources = np.array([self.y_pos[(c.source.name, c.source_variable.name)] for c in conns], dtype=np.intp)
                self._sets.append((r, _Set(unit, _vrs(unit, names), start, n_u, sources, a, b)))
        self.u = np.zeros(n_u)
        self.u_prev = np.zeros(n_u)
        self.p = np.zeros(n_u)
        self._tmp = np.zeros(n_u)
        self.ahead_prev = np.zeros(n_u)

    def _layout_predictions(self, bound: BoundSystem) -> None:
        """Each input's extrapolation gain, and which inputs are discrete or sampled (held exactly) or continuous (judged)."""
        n_u = len(self.u)
        self.gains = np.zeros(n_u)
        self._judged_extra = np.zeros(n_u)  # judged gain - gain: the extrapolation a target does itself
        discrete, sampled = [], []
        for c in bound.connections:
            k = self.u_pos[(c.target.name, c.target_variable.name)]
            predictor = self.predictors[id(c)]
            self.gains[k] = predictor.gain
            self._judged_extra[k] = predictor.judged - predictor.gain
            if c.discrete:
                discrete.append(k)
            elif predictor.sampled:
                sampled.append(k)
        self.extrapolates = bool(np.any(self.gains != 0.0))
        self._judged_apart = bool(np.any(self._judged_extra != 0.0))
        self.p_judged = np.zeros(n_u) if self._judged_apart else self.p
        self.discrete_positions = np.array(sorted(discrete), dtype=np.intp)
        by_position = sorted(self.u_pos, key=self.u_pos.get)
        held_exactly = {*discrete, *sampled}
        self.continuous_positions = np.array([k for k in range(n_u) if k not in held_exactly], dtype=np.intp)
        self.continuous_names = [by_position[k] for k in self.continuous_positions]
        self._defect = np.zeros(len(self.continuous_positions))

    def _layout_signals(self, bound: BoundSystem) -> None:
        """Where each recorded value sits in y followed by u (a recorded input is what its connection sets), and its conversion."""
        n_y = len(self.y)
        self.signal_names = [s.name for s in bound.signals]
        self._yu = np.zeros(n_y + len(self.u))
        real = [s for s in bound.signals if s.variable.is_real]
        self._sig_index = np.array([n_y + self.u_pos[key] if s.is_input and key in self.u_pos else self.y_pos[key]
                                    for s in real for key in [(s.unit.name, s.variable.name)]], dtype=np.intp)
        self._sig_a = np.array([s.a for s in real])
        self._sig_b = np.array([s.b for s in real])
        self._sig_identity = _is_identity(self._sig_a, self._sig_b)
        self.row = np.zeros(len(bound.signals))
        # integer, enumeration and Boolean outputs, read when recorded: per unit and type their places in the row
        self._discrete_reads: list[tuple[str, str, list[int], np.ndarray, np.ndarray, np.ndarray]] = []
        groups: dict[tuple[str, str], list[tuple[int, BoundSignal]]] = {}
        for k, s in enumerate(bound.signals):
            if not s.variable.is_real:
                groups.setdefault((s.unit.name, s.variable.type), []).append((k, s))
        for (unit, type_), members in groups.items():
            self._discrete_reads.append((unit, type_, [s.variable.value_reference for _, s in members],
                                         np.array([k for k, _ in members], dtype=np.intp), np.array([s.a for _, s in members]),
                                         np.array([s.b for _, s in members])))
        self._real_places = np.array([k for k, s in enumerate(bound.signals) if s.variable.is_real], dtype=np.intp)
        self._real_row = np.zeros(len(real))

    def _layout_stages(self, by_target: dict) -> None:
        """The step phase, in stepping order: each unit's predicted inputs, trapezoid inputs and read-ahead."""
        looked_at = {c.source.name for c in self.bound.connections if self.predictors[id(c)].looks_ahead}
        self._stages: list[_Stage] = []
        for unit in self.step_units:
            keys = sorted((k for k in self.u_pos if k[0] == unit.name), key=self.u_pos.get)
            start, stop = (self.u_pos[keys[0]], self.u_pos[keys[-1]] + 1) if keys else (0, 0)
            ahead = [by_target[k] for k in keys if self.predictors[id(by_target[k])].looks_ahead]
            read_ahead = None
            if unit.name in looked_at:
                gets = [op for _, op in self._gets if op.unit is unit]
                read_ahead = _Get(unit, [n for op in gets for n in op.names], gets[0].start, gets[-1].stop)
            self._stages.append(_Stage(
                unit, bool(keys) and (bool(np.any(self.gains[start:stop] != 0.0)) or bool(ahead)),
                _vrs(unit, [k[1] for k in keys]) if keys else None, start, stop,
                np.array([self.u_pos[(unit.name, c.target_variable.name)] for c in ahead], dtype=np.intp) if ahead else None,
                np.array([self.y_pos[(c.source.name, c.source_variable.name)] for c in ahead], dtype=np.intp) if ahead else None,
                np.array([c.a for c in ahead]) if ahead else None,
                np.array([c.b for c in ahead]) if ahead else None,
                read_ahead,
            ))

    def attach(self, instances: dict[str, Instance]) -> None:
        """Bind the compiled operations to the units' instances."""
        self.instances = instances
        for op in [op for _, op in self._gets] + list(self._early.values()) + self._record_gets + self._late:
            op.view = _view(self.y, op.start, op.stop)
        for _, op in self._sets:
            op.view = _view(self.u, op.start, op.stop)
        for stage in self._stages:
            if stage.vrs is not None:
                stage.view = _view(self.p, stage.start, stage.stop)
            if stage.read_ahead is not None:
                stage.read_ahead.view = _view(self.y_ahead, stage.read_ahead.start, stage.read_ahead.stop)
        coupling: list[PlanOp] = []
        recording: list[PlanOp] = []
        self._fills: list[_Fill] = []
        for r in sorted({r for r, _ in self._gets} | {r for r, _ in self._sets}):
            for op in (op for rr, op in self._gets if rr == r):
                coupling.append(PlanOp(READ, instances[op.unit.name], op.vrs, op.view))
                early = self._early.get(id(op), op)
                recording.append(PlanOp(READ, instances[op.unit.name], early.vrs, early.view))
            sets = sorted((op for rr, op in self._sets if rr == r), key=lambda op: op.start)
            for fill in self._fill(sets):
                coupling.append(PlanOp(FILL, fill, None, None))
                recording.append(coupling[-1])
            for op in sets:
                coupling.append(PlanOp(WRITE, instances[op.unit.name], op.vrs, op.view))
                recording.append(coupling[-1])
        recording += [PlanOp(READ, instances[op.unit.name], op.vrs, op.view) for op in self._late]
        self._coupling_plan = coupling
        self._recording_plan = recording
        self._lazy_reads = [(instances[op.unit.name], op.vrs, op.view) for op in self._record_gets]
        self._held = [(instances[c.source.name], [c.source_variable.value_reference], c.source_variable.type,
                       instances[c.target.name], [c.target_variable.value_reference], c.target_variable.type)
                      for c in self.bound.held_connections]
        self._stage_instances = [instances[s.unit.name] for s in self._stages]

    def _fill(self, sets: list[_Set]) -> list[_Fill]:
        """Set operations with consecutive input ranges joined into fills; each op's a and b become views of its fill's."""
        fills: list[_Fill] = []
        group: list[_Set] = []
        for op in [*sets, None]:
            if group and (op is None or op.start != group[-1].stop):
                fill = _Fill(np.concatenate([g.sources for g in group]), group[0].start, group[-1].stop,
                             np.concatenate([g.a for g in group]), np.concatenate([g.b for g in group]))
                fill.identity = _is_identity(fill.a, fill.b)
                fill.target = self.u[fill.start:fill.stop]
                for g in group:
                    g.a, g.b = fill.a[g.start - fill.start:g.stop - fill.start], fill.b[g.start - fill.start:g.stop - fill.start]
                fills.append(fill)
                group = []
            if op is not None:
                group.append(op)
        self._fills += fills
        return fills

    # --- the hot loop ------------------------------------------------------
    def exchange(self, recording: bool) -> None:
        """Read outputs and set inputs at the current communication point."""
        y = self.y
        for kind, target, vrs, view in (self._recording_plan if recording else self._coupling_plan):
            if kind == READ:
                target.get_real(vrs, view)
            elif kind == WRITE:
                target.set_real(vrs, view)
            else:
                y.take(target.sources, out=target.target)
                if not target.identity:
                    target.target *= target.a
                    target.target += target.b
        # integer and Boolean connections after the reals, in their order: held over the coming step
        for source, source_vrs, source_type, target, target_vrs, target_type in self._held:
            target.set_discrete(target_vrs, target_type, source.get_discrete(source_vrs, source_type))
        self.recorded_now = recording

    def step(self, t: float, h: float) -> None:
        """Step every unit from ``t`` to ``t + h`` on its predicted inputs."""
        u, p = self.u, self.p
        if self.extrapolates and self.has_previous:
            tmp = self._tmp
            np.subtract(u, self.u_prev, out=tmp)
            tmp *= self.gains
            if h != self.h_prev:  # the slope of the step before, over this step's length
                tmp *= h / self.h_prev
            np.add(u, tmp, out=p)
        else:
            np.copyto(p, u)
        discrete = u.take(self.discrete_positions).tobytes()
        smooth = self.has_previous and discrete == self._discrete_prev
        self._discrete_prev = discrete
        for stage, inst in zip(self._stages, self._stage_instances):
            if stage.ahead is not None:
                at = stage.ahead_at
                ahead = self.y_ahead.take(stage.ahead_sources, out=stage.ahead_values)
                if not stage.ahead_identity:
                    ahead *= stage.ahead_a
                    ahead += stage.ahead_b
                now = u[at]
                held = now + ahead
                if smooth:
                    held += now - self.ahead_prev[at]
                held *= 0.5
                p[at] = held
                self.ahead_prev[at] = ahead
            if stage.set_inputs:
                inst.set_real(stage.vrs, stage.view)
            inst.do_step(t, h)
            if stage.read_ahead is not None:
                inst.get_real(stage.read_ahead.vrs, stage.read_ahead.view)
        if self._judged_apart:
            np.copyto(self.p_judged, p)
            if self.has_previous:
                extra = np.subtract(u, self.u_prev, out=self._tmp)
                extra *= self._judged_extra
                if h != self.h_prev:
                    extra *= h / self.h_prev
                self.p_judged += extra
        np.copyto(self.u_prev, u)
        self.has_previous = True
        self.h_prev = h

    # --- values, for the execution, the step control and the guards ---------
    def buffered_value(self, unit: str, variable: str) -> float | None:
        """The value of a connected input, or of an output read at the last exchange, as the buffers hold it (None: not held)."""
        key = (unit, variable)
        if key in self.u_pos:
            return float(self.u[self.u_pos[key]])
        if key in self.y_pos and (self.recorded_now or key in self.connected_keys):
            return float(self.y[self.y_pos[key]])
        return None

    def continuous_inputs(self) -> np.ndarray:
        """The continuous inputs' values now, in the order of :attr:`continuous_names` (a new array)."""
        return self.u.take(self.continuous_positions)

    def connected_outputs(self, out: np.ndarray) -> np.ndarray:
        """The connected outputs read at the last exchange, in the order of :attr:`connected_names`, into ``out``."""
        return self.y.take(self.connected_positions, out=out)

    def discrete_inputs_changed(self) -> bool:
        """Whether the last exchange changed an input fed by a discrete source (a switch the next step starts on)."""
        return self.u.take(self.discrete_positions).tobytes() != self._discrete_prev

    def coupling_defect(self) -> np.ndarray:
        """|held - (u(t) + u(t + h)) / 2| of every continuous input over the step just taken and exchanged.

        What an input held over [t, t + h] against the trapezoid mean of the
        values exchanged at both ends: the local error of its predictor (for
        linear extrapolation half the second difference, for the trapezoid half
        the source's end-of-step defect, for a held continuous input half the
        change; an input its target extrapolates itself is judged by that
        extrapolation). Inputs fed by discrete sources or sampled by their target
        (predictor ``sample``) are exact and left out; the
        order is :attr:`continuous_names`'. A view, overwritten by the next call.
        """
        at = self.continuous_positions
        mean = self.u.take(at) + self.u_prev.take(at)
        mean *= 0.5
        np.subtract(self.p_judged.take(at), mean, out=self._defect)
        return np.abs(self._defect, out=self._defect)

    def signals(self) -> np.ndarray:
        """The recorded signals at the current communication point (read now if the exchange did not)."""
        if not self.recorded_now:
            for inst, vrs, view in self._lazy_reads:
                inst.get_real(vrs, view)
            self.recorded_now = True
        if not self._discrete_reads:
            row = np.concatenate((self.y, self.u), out=self._yu).take(self._sig_index, out=self.row)
            if not self._sig_identity:
                row *= self._sig_a
                row += self._sig_b
            return row
        real = np.concatenate((self.y, self.u), out=self._yu).take(self._sig_index, out=self._real_row)
        if not self._sig_identity:
            real *= self._sig_a
            real += self._sig_b
        self.row[self._real_places] = real
        for unit, type_, vrs, places, a, b in self._discrete_reads:
            self.row[places] = a * np.array(self.instances[unit].get_discrete(vrs, type_)) + b
        return self.row

    # --- overrides and state ----------------------------------------------
    def override(self, unit: str, variable: str, value: float | None) -> bool:
        """Hold a connected input at ``value`` (None: back to its connection); False if it is not connected."""
        key = (unit, variable)
        if key not in self.u_pos:
            return False
        k = self.u_pos[key]
        for _, op in self._sets:
            if op.start <= k < op.stop:
                c = next(c for c in self.bound.connections if (c.target.name, c.target_variable.name) == key)
                op.a[k - op.start], op.b[k - op.start] = (c.a, c.b) if value is None else (0.0, float(value))
        for fill in self._fills:
            fill.identity = _is_identity(fill.a, fill.b)
        for stage in self._stages:
            if stage.ahead is not None and k in stage.ahead:
                j = int(np.flatnonzero(stage.ahead == k)[0])
                c = next(c for c in self.bound.connections if (c.target.name, c.target_variable.name) == key)
                stage.ahead_a[j], stage.ahead_b[j] = (c.a, c.b) if value is None else (0.0, float(value))
                stage.ahead_identity = _is_identity(stage.ahead_a, stage.ahead_b)
        return True

    def state(self) -> dict:
        return {
            "y": self.y.copy(), "y_ahead": self.y_ahead.copy(), "u": self.u.copy(), "u_prev": self.u_prev.copy(),
            "ahead_prev": self.ahead_prev.copy(), "has_previous": self.has_previous, "discrete_prev": self._discrete_prev,
            "h_prev": self.h_prev,
        }

    def restore(self, state: dict) -> None:
        for name in ("y", "y_ahead", "u", "u_prev", "ahead_prev"):
            np.copyto(getattr(self, name), state[name])
        self.has_previous = state["has_previous"]
        self._discrete_prev = state["discrete_prev"]
        self.h_prev = state["h_prev"]
        self.recorded_now = False


class GaussSeidel(CouplingAlgorithm):
    name = "gauss-seidel"

    def step_order(self, bound: BoundSystem) -> list[BoundUnit]:
        return gauss_seidel_order(bound.units, bound.connections)

    def can_look_ahead(self, c: BoundConnection, rank: dict[str, int]) -> bool:
        return not c.discrete and rank[c.source.name] < rank[c.target.name]


class Jacobi(CouplingAlgorithm):
    """Every unit steps on inputs predicted from the communication points only
    (the units could step concurrently); the exchange itself is consistent."""

    name = "jacobi"

    def step_order(self, bound: BoundSystem) -> list[BoundUnit]:
        return list(bound.units)


ALGORITHMS = {cls.name: cls for cls in (GaussSeidel, Jacobi)}
