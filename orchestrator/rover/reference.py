"""Monolithic reference solution: chassis and N wheel units as one stiff ODE.

The same physics modules the FMUs wrap, assembled into one state vector and
solved by ``scipy.integrate.solve_ivp`` with tight tolerances, piecewise
between the input switching instants. It is the yardstick of every
co-simulation result.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.sparse import lil_matrix

from chassis_fmu import dynamics as chassis
from wheel_fmu import unit as wheel

from ..cosim.results import RunResult
from .inputs import DriveInputs

N_CHASSIS = len(chassis.ChassisState._fields)
N_WHEEL = len(wheel.WheelState._fields)

# Chassis outputs of SPEC §5 beyond the states.
_TIME_EPS = 1e-9  # [s] output instants this close to a switching instant are taken at it

CHASSIS_OUTPUTS = (*chassis.ChassisState._fields, "ax", "ay", "sideslip")


def _evaluate(rover, positions, y: np.ndarray, t: float, inputs: DriveInputs):
    """Wheel inputs and outputs and the chassis force resultants at state ``y``."""
    cs = chassis.ChassisState(*y[:N_CHASSIS].tolist())
    torques, steers, terrain = inputs.at(t)
    flat = y[N_CHASSIS:].tolist()
    units = []
    for i, (params, (xi, yi)) in enumerate(zip(rover.wheels, positions)):
        ws = wheel.WheelState(*flat[N_WHEEL * i: N_WHEEL * (i + 1)])
        u = wheel.WheelInputs(*chassis.hub_kinematics(cs, xi, yi), steers[i], torques[i], terrain[i])
        units.append((params, ws, u, wheel.outputs(params, ws, u)))
    loads = chassis.wheel_loads(positions, [o.Fx for *_, o in units], [o.Fy for *_, o in units], [o.Fz for *_, o in units])
    return cs, units, loads


def _sparsity(n_wheels: int) -> lil_matrix:
    n = N_CHASSIS + N_WHEEL * n_wheels
    pattern = lil_matrix((n, n), dtype=int)
    pattern[:N_CHASSIS, :] = 1
    for i in range(n_wheels):
        rows = slice(N_CHASSIS + N_WHEEL * i, N_CHASSIS + N_WHEEL * (i + 1))
        pattern[rows, :N_CHASSIS] = 1
        pattern[rows, rows] = 1
    return pattern


def simulate_reference(
    rover,
    inputs: DriveInputs,
    *,
    initial_speed: float,
    stop_time: float,
    output_interval: float = 0.01,
    initial_omega: Sequence[float] | None = None,
    method: str = "Radau",
    rtol: float = 1e-8,
    atol: float = 1e-9,
    max_step: float = math.inf,
) -> RunResult:
    """Solve the rover's equations from static equilibrium at ``initial_speed`` [m/s].

    Every wheel starts rolling without slip (r omega = v0) unless
    ``initial_omega`` [rad/s] is given. Signals are sampled every
    ``output_interval`` [s] and carry the names the co-simulation records.
    """
    if inputs.n_wheels != rover.n_wheels:
        raise ValueError(f"inputs for {inputs.n_wheels} wheels given to a {rover.n_wheels}-wheel rover")
    positions = rover.positions()
    n = rover.n_wheels
    y0 = np.zeros(N_CHASSIS + N_WHEEL * n)
    y0[chassis.ChassisState._fields.index("vx")] = initial_speed
    for i, params in enumerate(rover.wheels):
        omega = initial_omega[i] if initial_omega is not None else initial_speed / params.wheel_radius
        y0[N_CHASSIS + N_WHEEL * i + 2] = omega

    def rhs_at(t: float, y: np.ndarray, t_inputs: float) -> np.ndarray:
        cs, units, loads = _evaluate(rover, positions, y, t_inputs, inputs)
        dy = list(chassis.derivative(rover.chassis, cs, loads))
        for params, ws, u, out in units:
            dy.extend(wheel.derivative(params, ws, u, out))
        return np.array(dy)

    n_out = int(round(stop_time / output_interval))
    t_out = np.array([k * output_interval for k in range(n_out + 1)])
    edges = [0.0, *inputs.breakpoints(0.0, stop_time), stop_time]
    states = np.empty((len(t_out), len(y0)))
    states[0] = y0
    options = dict(method=method, rtol=rtol, atol=atol, max_step=max_step)
    if method in ("Radau", "BDF"):
        options["jac_sparsity"] = _sparsity(n)
    y = y0
    for t_a, t_b in zip(edges, edges[1:]):
        # Inputs of the segment [t_a, t_b): a schedule switching at t_b must
        # not leak into the segment's last evaluations.
        t_last = math.nextafter(t_b, t_a)
        inside = np.flatnonzero((t_out > t_a + _TIME_EPS) & (t_out < t_b - _TIME_EPS))
        t_eval = np.append(t_out[inside], t_b)
        # scipy's finite-difference Jacobian probes huge steps across the slip
        # ratio's kinks and warns of overflows it then discards.
        with np.errstate(over="ignore", invalid="ignore"):
            sol = solve_ivp(lambda t, yy, lo=t_a, hi=t_last: rhs_at(t, yy, min(max(t, lo), hi)), (t_a, t_b), y, t_eval=t_eval, **options)
        if not sol.success:
            raise RuntimeError(f"reference solver failed in [{t_a}, {t_b}] s: {sol.message}")
        states[inside] = sol.y[:, :-1].T
        y = sol.y[:, -1]
        states[np.abs(t_out - t_b) <= _TIME_EPS] = y
    return _signals(rover, positions, t_out, states, inputs)


def _signals(rover, positions, t_out: np.ndarray, states: np.ndarray, inputs: DriveInputs) -> RunResult:
    names = [f"chassis.{v}" for v in CHASSIS_OUTPUTS]
    for i in range(1, rover.n_wheels + 1):
        names += [f"wheel{i}.{v}" for v in wheel.OUTPUT_NAMES]
        names += [f"wheel{i}.{v}" for v in ("torque", "steer")]
    table = np.empty((len(t_out), len(names)))
    for k, (t, y) in enumerate(zip(t_out, states)):
        cs, units, loads = _evaluate(rover, positions, y, float(t), inputs)
        ax, ay = chassis.accelerations(rover.chassis, loads)
        row = [*cs, ax, ay, chassis.sideslip(cs)]
        for _params, _ws, u, out in units:
            row += [*out, u.torque, u.steer]
        table[k] = row
    return RunResult(t_out, {name: table[:, j].copy() for j, name in enumerate(names)}, {"solver": "reference"})


def simulate_wheel_reference(
    params: wheel.WheelUnitParams,
    inputs: wheel.WheelInputs,
    *,
    initial_state: wheel.WheelState,
    times: Sequence[float],
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> RunResult:
    """One wheel unit under constant inputs (a prescribed hub motion), solved monolithically."""
    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return list(wheel.derivative(params, wheel.WheelState(*y.tolist()), inputs))

    t_eval = np.asarray(times, dtype=float)
    sol = solve_ivp(rhs, (0.0, float(t_eval[-1])), list(initial_state), method="Radau", t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"wheel reference failed: {sol.message}")
    rows = [wheel.outputs(params, wheel.WheelState(*y), inputs) for y in sol.y.T.tolist()]
    return RunResult(t_eval, {name: np.array([r[j] for r in rows]) for j, name in enumerate(wheel.OUTPUT_NAMES)})
