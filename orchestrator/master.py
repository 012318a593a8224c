"""The co-simulation master: one chassis and N wheel units stepped in lockstep.

Per communication step, at t_k = t0 + k h (never a running sum), the default
coupling follows the units' dependencies: the chassis' hub states (no direct
feedthrough) go to the wheel units, their forces (direct feedthrough from the
hub velocity and position) go back to the chassis, the signals are recorded,
then every unit steps from t_k to t_k + h with its inputs held. ``jacobi``
coupling instead exchanges the outputs every unit had before the exchange.

Everything is checked before the first step (:func:`prepare`): each FMU loads
and is a co-simulation FMU, every contract port exists with the right
causality and a compatible unit, every parameter named exists. The hot loop
calls fmpy's raw ctypes functions with preallocated arrays.
"""

from __future__ import annotations

import fnmatch
import hashlib
import math
import signal
import threading
import time as wallclock
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from chassis_fmu.ports import HUB_OUTPUTS

from .fmi import FmuCallError, FmuError, FmuFile, Instance, Variable, real_array, vr_array
from .inputs import DriveInputs
from .recording import CsvRecorder
from .results import RunResult
from .system import CHASSIS, REQUIRED_WHEEL_INPUTS, REQUIRED_WHEEL_OUTPUTS, PortMapping, SystemSpec, contract_ports, default_fmu_dir, unit_exponents

COUPLINGS = ("gauss-seidel", "jacobi")
EXTRAPOLATIONS = ("hold", "linear")
_DEFAULT_FMU = {CHASSIS: "Chassis.fmu", "wheel": "WheelSuspension.fmu"}


class ConfigurationError(ValueError):
    """A system that cannot run; one line per problem, each naming the unit and the port."""

    def __init__(self, problems: Sequence[str]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class SignalError(RuntimeError):
    """An exchanged signal that is not finite, or beyond any physical bound (a diverging run)."""

    def __init__(self, unit: str, variable: str, value: float, time: float, bound: float | None = None, detail: str = "") -> None:
        self.unit, self.variable, self.value, self.time = unit, variable, value, time
        what = "not a finite number" if not math.isfinite(value) else f"beyond the physical bound {bound:g}: the run diverges"
        because = f" (the unit reported: {detail})" if detail else ""
        super().__init__(f"{unit}: {variable} = {value:.6g} at t = {time:.6g} s: {what}{because}")


# Limits no rover state reaches; past them the run has diverged.
HUB_POSITION_BOUND = 100.0  # [m]
HUB_SPEED_BOUND = 1000.0  # [m/s]
FORCE_BOUND = 1e8  # [N]


def _check_signals(unit: BoundUnit, values: list[float], t: float, bounds: list[float]) -> None:
    """Raise :class:`SignalError` for the first value of ``values`` (the unit's first
    outputs) that is not finite or exceeds its bound."""
    total = sum(values)
    if math.isfinite(total) and max(map(abs, values), default=0.0) <= min(bounds, default=math.inf):
        return
    for port, value, bound in zip(unit.outputs, values, bounds):
        if not math.isfinite(value) or abs(value) > bound:
            raise SignalError(unit.name, port.contract, value, t, bound, unit.instance.last_message())


class CoSimulationError(RuntimeError):
    """A run that stopped early; ``result`` holds everything up to the last good step."""

    def __init__(self, message: str, result: RunResult, cause: BaseException | None = None) -> None:
        super().__init__(message)
        self.result = result
        self.cause = cause


@dataclass(frozen=True)
class ParameterChange:
    """Set a tunable parameter of a unit at ``time`` [s] (contract or FMU name)."""

    time: float
    unit: str
    name: str
    value: float


@dataclass
class BoundPort:
    contract: str
    variable: Variable
    scale: float
    offset: float


@dataclass
class BoundUnit:
    """A unit's FMU with its contract ports resolved."""

    name: str
    fmu: FmuFile
    inputs: list[BoundPort]
    outputs: list[BoundPort]
    parameters: list[tuple[Variable, float]]
    skipped_parameters: list[str] = field(default_factory=list)
    instance: Instance | None = None

    def __post_init__(self) -> None:
        self.in_vrs = vr_array([p.variable.value_reference for p in self.inputs])
        self.in_values = real_array([0.0] * len(self.inputs))
        self.out_vrs = vr_array([p.variable.value_reference for p in self.outputs])
        self.out_values = real_array([0.0] * len(self.outputs))
        self.in_identity = all(p.scale == 1.0 and p.offset == 0.0 for p in self.inputs)
        self._coupling_vrs = None
        self._coupling_values = None
        self.out_identity = all(p.scale == 1.0 and p.offset == 0.0 for p in self.outputs)

    def write(self, values: list[float]) -> None:
        """Set the inputs from contract values, in the order of ``inputs``."""
        if self.in_identity:
            self.in_values[:] = values
        else:
            self.in_values[:] = [p.scale * v + p.offset for p, v in zip(self.inputs, values)]
        self.instance.set_real(self.in_vrs, self.in_values)

    def read(self) -> list[float]:
        """The outputs as contract values, in the order of ``outputs``."""
        self.instance.get_real(self.out_vrs, self.out_values)
        if self.out_identity:
            return self.out_values[:]
        return [(v - p.offset) / p.scale for p, v in zip(self.outputs, self.out_values[:])]

    def read_coupling(self) -> list[float]:
        """The first ``n_coupling`` outputs only: what the other units need every step."""
        if self._coupling_vrs is None:
            return self.read()
        self.instance.get_real(self._coupling_vrs, self._coupling_values)
        if self.out_identity:
            return self._coupling_values[:]
        return [(v - p.offset) / p.scale for p, v in zip(self.outputs, self._coupling_values[:])]

    def set_coupling_count(self, count: int) -> None:
        if count < len(self.outputs):
            self._coupling_vrs = vr_array([p.variable.value_reference for p in self.outputs[:count]])
            self._coupling_values = real_array([0.0] * count)


def _resolve(unit: str, fmu: FmuFile, contract: str, mapping: PortMapping, causality: str, unit_symbol: str, problems: list[str]) -> BoundPort | None:
    var = fmu.variables.get(mapping.variable)
    via = f" (mapped to {mapping.variable!r})" if mapping.variable != contract else ""
    if var is None:
        problems.append(f"{unit} ({fmu.path.name}): no variable {mapping.variable!r} for the {causality} port {contract!r}{via}")
        return None
    if var.causality != causality:
        problems.append(f"{unit} ({fmu.path.name}): {mapping.variable!r}{via} is an {var.causality}, expected an {causality} for port {contract!r}")
        return None
    if not var.is_real:
        problems.append(f"{unit} ({fmu.path.name}): {mapping.variable!r}{via} is of type {var.type}, expected a real for port {contract!r}")
        return None
    scale, offset = mapping.scale, mapping.offset
    if var.base_exponents is not None:
        expected = unit_exponents(unit_symbol)
        if tuple(sorted(var.base_exponents)) != tuple(sorted(expected)):
            problems.append(
                f"{unit} ({fmu.path.name}): {mapping.variable!r}{via} has unit {var.unit!r}, incompatible with {unit_symbol!r} of port {contract!r}"
            )
            return None
        if mapping.is_identity and (var.factor != 1.0 or var.offset != 0.0):
            # the FMU declares a non-SI unit (deg, kN, ...): SI = factor * value + offset
            scale, offset = 1.0 / var.factor, -var.offset / var.factor
    return BoundPort(contract, var, scale, offset)


def _bind(system: SystemSpec, name: str, fmu: FmuFile, problems: list[str], record_diagnostics: bool) -> BoundUnit | None:
    spec = system.unit(name)
    contract = contract_ports(name)
    before = len(problems)
    inputs: list[BoundPort] = []
    outputs: list[BoundPort] = []
    if name == CHASSIS:
        n = system.n_wheels
        required_in = [f"wheel{i}.{f}" for i in range(1, n + 1) for f in ("Fx", "Fy", "Fz")]
        required_out = [f"wheel{i}.{h}" for i in range(1, n + 1) for h in HUB_OUTPUTS]
        optional_in: list[str] = []
        optional_out = [p.name for p in contract.values() if p.causality == "output" and not p.name.startswith("wheel")]
    else:
        required_in = list(REQUIRED_WHEEL_INPUTS)
        required_out = list(REQUIRED_WHEEL_OUTPUTS)
        optional_in = ["terrain_z"]
        optional_out = [p.name for p in contract.values() if p.causality == "output" and p.name not in required_out]
    for causality, required, optional, bound_list in (
        ("input", required_in, optional_in, inputs),
        ("output", required_out, optional_out if record_diagnostics or name == CHASSIS else [], outputs),
    ):
        for port_name in required + optional:
            mapping = spec.mapping(port_name)
            if port_name in optional and mapping.variable not in fmu.variables:
                continue  # optional ports the unit lacks are skipped
            bound = _resolve(name, fmu, port_name, mapping, causality, contract[port_name].unit, problems)
            if bound:
                bound_list.append(bound)
    for key in spec.port_map:
        if key not in contract:
            problems.append(f"{name}: port map names {key!r}, which is not a port of the {name.rstrip('0123456789')} contract")

    parameters: list[tuple[Variable, float]] = []
    skipped: list[str] = []
    for contract_name, value in system.contract_parameters(name).items():
        mapping = spec.mapping(contract_name)
        var = fmu.variables.get(mapping.variable)
        if var is None or var.causality != "parameter":
            skipped.append(contract_name)  # a third-party unit may not have every contract parameter
            continue
        parameters.append((var, mapping.scale * value + mapping.offset))
    for var_name, value in spec.parameters.items():
        var = fmu.variables.get(var_name)
        if var is None:
            problems.append(f"{name} ({fmu.path.name}): no parameter {var_name!r}")
        elif var.causality != "parameter":
            problems.append(f"{name} ({fmu.path.name}): {var_name!r} is an {var.causality}, not a parameter")
        elif not isinstance(value, (int, float)) or not math.isfinite(value):
            problems.append(f"{name}: parameter {var_name!r} must be a finite number, got {value!r}")
        else:
            parameters.append((var, float(value)))
    if len(problems) > before:
        return None
    return BoundUnit(name, fmu, inputs, outputs, parameters, skipped)


def _fmu_path(system: SystemSpec, name: str) -> Path:
    spec = system.unit(name)
    if spec.fmu is not None:
        return Path(spec.fmu)
    folder = system.fmu_dir or default_fmu_dir()
    return folder / _DEFAULT_FMU[CHASSIS if name == CHASSIS else "wheel"]


def prepare(system: SystemSpec, *, record_diagnostics: bool = True) -> list[BoundUnit]:
    """Open every FMU and bind its ports; raise :class:`ConfigurationError` listing every problem."""
    problems: list[str] = []
    files: dict[Path, FmuFile] = {}
    units: list[BoundUnit] = []
    try:
        for name in system.unit_names():
            path = _fmu_path(system, name).resolve()
            if path not in files:
                try:
                    files[path] = FmuFile(path)
                except FmuError as exc:
                    problems.append(f"{name}: {exc}")
                    files[path] = None  # type: ignore[assignment]
                    continue
            fmu = files[path]
            if fmu is None:
                problems.append(f"{name}: {path}: cannot be used (see above)")
                continue
            bound = _bind(system, name, fmu, problems, record_diagnostics)
            if bound:
                units.append(bound)
        n_param = system.unit(CHASSIS).mapping("n_wheels").variable
        chassis_fmu = files.get(_fmu_path(system, CHASSIS).resolve())
        if chassis_fmu is not None and n_param not in chassis_fmu.variables:
            problems.append(
                f"{CHASSIS} ({chassis_fmu.path.name}): no parameter {n_param!r}: the chassis unit cannot be told it has {system.n_wheels} wheels"
            )
    except BaseException:
        for f in files.values():
            if f is not None:
                f.close()
        raise
    if problems:
        for f in files.values():
            if f is not None:
                f.close()
        raise ConfigurationError(problems)
    return units


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def run_cosimulation(
    system: SystemSpec,
    inputs: DriveInputs,
    *,
    stop_time: float,
    step_size: float = 0.005,
    start_time: float = 0.0,
    output_interval: float | None = None,
    coupling: str = "gauss-seidel",
    extrapolation: str = "linear",
    events: Sequence[ParameterChange] = (),
    record: Sequence[str] | None = None,
    csv_path: str | Path | None = None,
    progress: bool = False,
    on_step: Callable[[float], None] | None = None,
    keep_in_memory: bool = True,
) -> RunResult:
    """Co-simulate ``system`` under ``inputs`` from ``start_time`` to ``stop_time`` [s].

    ``output_interval`` (a multiple of ``step_size``; default every step) sets
    how often signals are recorded; ``record`` restricts them to names
    matching any of the given patterns (``chassis.*``, ``wheel*.slip``).
    With ``csv_path`` the rows are written as the run goes; with
    ``keep_in_memory=False`` too they are only written there (the returned
    result then holds no samples), so memory stays flat on long runs. On a
    failure the units are terminated and :class:`CoSimulationError` carries
    the results up to the last good step.
    """
    if not keep_in_memory and csv_path is None:
        raise ValueError("keep_in_memory=False needs a csv_path: the samples must go somewhere")
    if not (math.isfinite(step_size) and step_size > 0.0):
        raise ValueError(f"step_size must be a positive number of seconds, got {step_size!r}")
    if not (math.isfinite(stop_time) and stop_time > start_time):
        raise ValueError(f"stop_time ({stop_time!r}) must be after start_time ({start_time!r})")
    if extrapolation not in EXTRAPOLATIONS:
        raise ValueError(f"extrapolation must be one of {', '.join(EXTRAPOLATIONS)}, got {extrapolation!r}")
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling must be one of {', '.join(COUPLINGS)}, got {coupling!r}")
    if inputs.n_wheels != system.n_wheels:
        raise ValueError(f"inputs for {inputs.n_wheels} wheels given to a {system.n_wheels}-wheel system")
    n_steps = int(round((stop_time - start_time) / step_size))
    if abs(n_steps * step_size - (stop_time - start_time)) > 1e-9 * max(1.0, stop_time):
        raise ValueError(f"the run length {stop_time - start_time} s is not a whole number of steps of {step_size} s")
    every = 1 if output_interval is None else int(round(output_interval / step_size))
    if every < 1 or abs(every * step_size - (output_interval or step_size)) > 1e-9:
        raise ValueError(f"output_interval ({output_interval}) must be a positive multiple of step_size ({step_size})")

    units = prepare(system)
    by_name = {u.name: u for u in units}
    chassis = by_name[CHASSIS]
    wheels = [by_name[f"wheel{i}"] for i in range(1, system.n_wheels + 1)]
    for ev in events:
        if ev.unit not in by_name:
            raise ValueError(f"event at {ev.time} s names unit {ev.unit!r}; units are {', '.join(by_name)}")

    n = system.n_wheels
    hub_count = 4 * n
    chassis_extra = chassis.outputs[hub_count:]
    extra_vrs = vr_array([p.variable.value_reference for p in chassis_extra])
    extra_values = real_array([0.0] * len(chassis_extra))
    names = [f"chassis.{p.contract}" for p in chassis_extra]
    for i, w in enumerate(wheels, start=1):
        names += [f"wheel{i}.{p.contract}" for p in w.outputs]
        names += [f"wheel{i}.torque", f"wheel{i}.steer"]
    keep = list(range(len(names))) if record is None else [j for j, nm in enumerate(names) if any(fnmatch.fnmatchcase(nm, pat) for pat in record)]
    kept_names = [names[j] for j in keep]
    recorder = CsvRecorder(csv_path, kept_names) if csv_path is not None else None
    rows: list[list[float]] = []
    times: list[float] = []
    wheel_has_terrain = [len(w.inputs) > len(REQUIRED_WHEEL_INPUTS) for w in wheels]
    force_bounds = [FORCE_BOUND] * 3
    hub_bounds = [HUB_POSITION_BOUND, HUB_SPEED_BOUND, HUB_SPEED_BOUND, HUB_SPEED_BOUND] * n
    for w in wheels:
        w.set_coupling_count(len(REQUIRED_WHEEL_OUTPUTS))
    chassis.set_coupling_count(hub_count)
    pending = sorted(events, key=lambda e: e.time)
    t_wall = wallclock.perf_counter()
    metadata: dict = {
        "coupling": coupling,
        "step_size": step_size,
        "stop_time": stop_time,
        "start_time": start_time,
        "fmus": {u.name: {"path": str(u.fmu.path), "sha256": None} for u in units},
        "skipped_parameters": {u.name: u.skipped_parameters for u in units if u.skipped_parameters},
    }
    for u in units:
        metadata["fmus"][u.name]["sha256"] = _sha256(u.fmu.path)

    def result() -> RunResult:
        data = np.array(rows, dtype=float).reshape(len(rows), len(kept_names))
        return RunResult(np.array(times), {nm: data[:, j].copy() for j, nm in enumerate(kept_names)}, metadata)

    def exchange(t: float, record_now: bool) -> None:
        torques, steers, terrain = inputs.at(t)
        if coupling == "jacobi":
            hub = chassis.read_coupling()
            outs = [w.read() if record_now else w.read_coupling() for w in wheels]
        else:
            hub = chassis.read_coupling()
            outs = None
        forces: list[float] = []
        row: list[float] = []
        for i, w in enumerate(wheels):
            b = 4 * i
            values = [hub[b], hub[b + 1], hub[b + 2], hub[b + 3], steers[i], torques[i]]
            if wheel_has_terrain[i]:
                values.append(terrain[i])
            if outs is None:
                w.write(values)
                out = w.read() if record_now else w.read_coupling()
            else:
                out = outs[i]
                w.write(values)
            _check_signals(w, out[:3], t, force_bounds)
            forces += out[:3]
            if record_now:
                row += out
                row += (torques[i], steers[i])
        _check_signals(chassis, hub, t, hub_bounds)
        chassis.write(forces)
        coupling_values[:] = [*[list(w.in_values[:]) for w in wheels], forces]
        defect[:] = [a - b for a, b in zip(forces, predicted)] if predicted else []
        if record_now:
            chassis.instance.get_real(extra_vrs, extra_values)
            full = (extra_values[:] if chassis.out_identity else [(v - p.offset) / p.scale for p, v in zip(chassis_extra, extra_values[:])]) + row
            if not math.isfinite(sum(full)):
                bad, value = next((nm, v) for nm, v in zip(names, full) if not math.isfinite(v))
                raise SignalError(bad.split(".")[0], bad.split(".", 1)[1], value, t)
            kept = full if record is None else [full[j] for j in keep]
            if keep_in_memory:
                times.append(t)
                rows.append(kept)
            if recorder is not None:
                recorder.write(t, kept)

    coupling_values: list = []  # per wheel its exact inputs at t_k, then the chassis forces F_k
    previous: list = []  # the same at t_(k-1)
    defect: list[float] = []  # F_k - F~_k: what holding mid-step hub inputs costs the end-of-step forces

    def step_all(t: float) -> None:
        """Step every unit from t to t + h.

        With ``hold`` each unit holds the inputs of the exchange at t. With
        ``linear``, the wheels hold u_k + (u_k - u_(k-1))/2 of their hub
        inputs, a second-order estimate of the step's mean. Under Gauss-Seidel
        the wheels then step first, and the chassis holds the trapezoid mean of
        their forces at t and at t + h; the end-of-step forces F~_(k+1), read
        under the mid-step inputs, are corrected by the defect F_k - F~_k of the
        step before (dropped where the driver inputs changed). This follows the
        wheels' fast spin-up within a step (the start at zero slip) and stays
        second order. Under Jacobi the chassis holds the extrapolated mean of
        the forces.
        """
        if extrapolation == "hold":
            for u in step_units:
                u.instance.do_step(t, step_size)
            return
        forces_now = coupling_values[-1]
        if previous:
            for i, w in enumerate(wheels):
                now, before = coupling_values[i], previous[i]
                w.in_values[:] = [a + 0.5 * (a - b) for a, b in zip(now[:4], before[:4])] + now[4:]
                w.instance.set_real(w.in_vrs, w.in_values)
        if coupling == "gauss-seidel":
            ahead: list[float] = []
            for w in wheels:
                w.instance.do_step(t, step_size)
                ahead += w.read_coupling()[:3]
            smooth = bool(previous) and all(c[4:] == p[4:] for c, p in zip(coupling_values[:-1], previous[:-1]))
            if defect and smooth:
                held = [0.5 * (a + b + d) for a, b, d in zip(forces_now, ahead, defect)]
            else:
                held = [0.5 * (a + b) for a, b in zip(forces_now, ahead)]
            predicted[:] = ahead
            chassis.write(held)
            chassis.instance.do_step(t, step_size)
        else:
            if previous:
                chassis.write([a + 0.5 * (a - b) for a, b in zip(forces_now, previous[-1])])
            for u in step_units:
                u.instance.do_step(t, step_size)
        previous[:] = [list(v) for v in coupling_values]

    predicted: list[float] = []  # F~_(k+1) of the last Gauss-Seidel step

    def apply_events(t: float) -> None:
        while pending and pending[0].time <= t + 1e-9 * step_size:
            ev = pending.pop(0)
            unit = by_name[ev.unit]
            mapping = system.unit(ev.unit).mapping(ev.name)
            var = unit.fmu.variables.get(mapping.variable) or unit.fmu.variables.get(ev.name)
            if var is None or var.causality != "parameter":
                raise ValueError(f"event at {ev.time} s: {ev.unit} has no parameter {ev.name!r}")
            if var.variability != "tunable":
                raise ValueError(f"event at {ev.time} s: {ev.unit} parameter {ev.name!r} is {var.variability}, not tunable")
            unit.instance.set_real(vr_array([var.value_reference]), real_array([mapping.scale * ev.value + mapping.offset]))

    # Ctrl-C sets a flag checked between steps: raised asynchronously, the
    # KeyboardInterrupt could land inside a Python unit's code, where
    # pythonfmu turns it into a fatal error of that unit.
    interrupted: list[bool] = []
    previous_handler = None
    if threading.current_thread() is threading.main_thread():
        previous_handler = signal.signal(signal.SIGINT, lambda *_: interrupted.append(True))
    bar = None
    try:
        for u in units:
            u.instance = u.fmu.instantiate(u.name)
            u.instance.setup(start_time, stop_time)
            reals = [(v.value_reference, val) for v, val in u.parameters if v.is_real]
            ints = [(v.value_reference, int(round(val))) for v, val in u.parameters if v.is_integer]
            if reals:
                u.instance.set_real(vr_array([r for r, _ in reals]), real_array([x for _, x in reals]))
            if ints:
                u.instance.set_integer([r for r, _ in ints], [x for _, x in ints])
        for u in units:
            u.instance.enter_initialization()
        exchange(start_time, record_now=False)
        for u in units:
            u.instance.exit_initialization()
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n_steps, unit="step", delay=1.0, mininterval=0.5, leave=False)
        step_units = [chassis, *wheels]
        for k in range(n_steps + 1):
            if interrupted:
                raise KeyboardInterrupt
            t = start_time + k * step_size
            apply_events(t)
            exchange(t, record_now=(k % every == 0) or k == n_steps)
            if k == n_steps:
                break
            step_all(t)
            if on_step is not None:
                on_step(t)
            if bar is not None and k % 200 == 0:
                bar.update(200 if k else 0)
    except (FmuCallError, SignalError, KeyboardInterrupt, ValueError, RuntimeError) as exc:
        metadata["wall_time_s"] = wallclock.perf_counter() - t_wall
        partial = result()
        interrupted = isinstance(exc, KeyboardInterrupt) or "KeyboardInterrupt" in str(exc)
        what = "interrupted" if interrupted else str(exc)
        raise CoSimulationError(what, partial, exc) from exc
    finally:
        if previous_handler is not None:
            signal.signal(signal.SIGINT, previous_handler)
        if bar is not None:
            bar.close()
        if recorder is not None:
            recorder.close()
        for u in units:
            if u.instance is not None:
                try:
                    u.instance.terminate_and_free()
                except Exception:
                    pass
        for f in {id(u.fmu): u.fmu for u in units}.values():
            f.close()
    wall = wallclock.perf_counter() - t_wall
    metadata.update(wall_time_s=wall, steps=n_steps, real_time_factor=(stop_time - start_time) / wall if wall > 0 else math.inf)
    return result()
