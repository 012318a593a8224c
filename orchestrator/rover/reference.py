"""Monolithic reference solution: chassis and N wheel units as one stiff ODE.

The same physics modules the FMUs wrap, assembled into one state vector and
solved by ``scipy.integrate.solve_ivp`` with tight tolerances, piecewise
between the input switching instants. It is the yardstick of every
co-simulation result.

With traction control each wheel's cut integral is a state (the driver unit
samples the same law); with a drivetrain the motors and the battery are the
algebraic maps of model §13 (envelope, common torque scale) at each state, and
the state of charge and every energy the units integrate are states too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp
from scipy.sparse import lil_matrix

from chassis_fmu import dynamics as chassis
from driver_fmu.holds import drive_torque, hold_torque, integral_rate, speed_along, yaw_rate_command
from driver_fmu.path import Pursuit, pursue
from driver_fmu.steering import wheel_angles
from driver_fmu.traction import MAX_CUT
from drivetrain_fmu.battery import torque_scale
from drivetrain_fmu.motor import demand
from drivetrain_fmu.ports import BATTERY_ENERGIES
from suspension_fmu.active import ActiveLaw, BodyMotion, actuator_commands
from suspension_fmu.active import integral_rate as active_integral_rate
from suspension_fmu.laws import DampingLaw, damping_command
from terrain_fmu.ground import Ground, GroundPlane, ground
from terrain_fmu.surface import Terrain
from wheel_fmu import unit as wheel
from wheel_fmu.soil import Soil

from ..cosim.results import RunResult
from .inputs import DriveInputs
from .spec import Drivetrain, body_modes

N_CHASSIS = len(chassis.ChassisState._fields)

# Chassis outputs of model §5 beyond the states.
TERRAIN_MAX_STEP = 0.01  # [s]
_TIME_EPS = 1e-9  # [s] output instants this close to a switching instant are taken at it

CHASSIS_OUTPUTS = (*chassis.ChassisState._fields, "ax", "ay", "sideslip", "az")
SOLVED_MOTOR_ENERGIES = ("drive_energy", "generated_energy", "loss_energy")  # the motors' integrals the reference solves
MOTOR_OUTPUTS = ("torque", "motor_speed", "power", "loss_power")
BATTERY_OUTPUTS = ("bus_power", "brake_power", "current", "voltage", "energy_left")


@dataclass(frozen=True)
class _Motors:
    """The motors and the battery at one state: each motored wheel's torque and the bus."""

    torque: dict[int, float]  # wheel (1-based) -> wheel torque [N m]
    power: dict[int, float]  # electrical power [W]
    loss: dict[int, float]  # losses [W]
    terminal: float  # [W]
    brake: float  # [W]
    current: float  # [A]


class _Point(NamedTuple):
    """The rover at one state: chassis state, ground, per-wheel (params, state, inputs, outputs), force
    resultants, what the path follower asks for (None without a path), the driver's torque commands
    before any cut, and the motors and the battery (None without a drivetrain)."""

    cs: chassis.ChassisState
    ground: Ground | None
    units: list
    loads: object
    pursuit: Pursuit | None
    commands: list[float]
    motors: _Motors | None
    active: tuple[BodyMotion, list[float]] | None = None  # what an active law read and the actuators it commanded


class _Model:
    """The rover's equations at one state: the same functions the FMUs call."""

    def __init__(self, rover, inputs: DriveInputs, terrain: Terrain | None, suspension: DampingLaw | None = None,
                 seats: Sequence[tuple[float, float, float]] = (), drivetrain: Drivetrain | None = None,
                 motor_failures: Mapping[int, tuple[float, bool]] | None = None, active: ActiveLaw | None = None) -> None:
        self.rover = rover
        self.suspension = suspension
        self.active = active
        self.body = body_modes(rover) if active is not None else None
        self.seats = tuple(seats)
        self.inputs = inputs
        self.positions = rover.positions()
        self.terrain = terrain
        self.plane = GroundPlane(self.positions) if terrain is not None else None
        self.hold = inputs.speed_hold
        self.yaw_hold = inputs.yaw_hold
        self.path = inputs.path
        self._near = 0.0  # where the path follower last found the rover: only a search window's centre
        sizes = [wheel.state_size(w) for w in rover.wheels]
        self.offsets = [N_CHASSIS + sum(sizes[:i]) for i in range(len(sizes) + 1)]  # wheel i's states from offsets[i]
        # the holds' integrals follow the wheels' states
        self.speed_index = self.offsets[-1] if self.hold is not None else None
        self.yaw_index = self.offsets[-1] + (self.hold is not None) if self.yaw_hold is not None else None
        end = self.offsets[-1] + (self.hold is not None) + (self.yaw_hold is not None)
        self.traction = inputs.traction
        self.cut_index = end if self.traction is not None else None  # one cut integral per wheel
        end += rover.n_wheels if self.traction is not None else 0
        self.drivetrain = drivetrain
        failures = dict(motor_failures or {})
        self.failed_at = {i: time for i, (time, _) in failures.items()}
        self.locked_at = {i: time for i, (time, locked) in failures.items() if locked}
        self._locked = {i: replace(self.rover.wheels[i - 1], spin_locked=True) for i in self.locked_at}
        # the state of charge, then each motor's energies, then the battery's
        self.soc_index = end if drivetrain is not None else None
        end += 0 if drivetrain is None else 1 + len(SOLVED_MOTOR_ENERGIES) * len(drivetrain.motored) + len(BATTERY_ENERGIES)
        # the levelling's integrals of the (pitch, roll) error
        self.level_index = end if active is not None and active.levelling else None
        end += 2 if self.level_index is not None else 0
        self.n_states = end
        self.outside = asdict(rover.wheels[0].soil)  # the soil map's soil outside its regions
        self._soils: dict[tuple, wheel.WheelUnitParams] = {}

    def _on_soil(self, params: wheel.WheelUnitParams, soil: dict[str, float]) -> wheel.WheelUnitParams:
        key = (id(params), *sorted(soil.items()))
        if key not in self._soils:
            self._soils[key] = replace(params, soil=Soil(**soil))
        return self._soils[key]

    def ground(self, cs: chassis.ChassisState) -> Ground | None:
        if self.terrain is None:
            return None
        return ground(self.terrain, self.plane, cs.X, cs.Y, cs.yaw, self.rover.wheels[0].wheel_radius, self.rover.chassis.gravity)

    def rewind(self) -> None:
        """Search the path from its start again (before sampling a solution from its first instant)."""
        self._near = 0.0

    def pursuit(self, cs: chassis.ChassisState) -> Pursuit | None:
        follow = self.path
        if follow is None:
            return None
        result = pursue(follow.path, follow.steering, self.positions, follow.lookahead, follow.max_steer, (cs.X, cs.Y, cs.yaw), cs.vx, self._near)
        self._near = result.progress
        return result

    def yaw_rate_target(self, t: float, cs: chassis.ChassisState, pursuit: Pursuit | None) -> float:
        """The yaw-rate hold's target: a skid-steered path's, or the schedule's raised by the heading
        error to its integral from the start heading (0)."""
        hold = self.yaw_hold
        if hold.target is None:
            return pursuit.yaw_rate
        return yaw_rate_command(hold.target(t), hold.target.integral(t), cs.yaw, hold.heading_gain)

    def held_speed(self, cs: chassis.ChassisState, steers: list[float]) -> float:
        """The speed the speed hold holds [m/s]: v_x, or along wheel 1's heading."""
        return speed_along(cs.vx, cs.vy, steers[0]) if self.hold.along_wheels else cs.vx

    def torques(self, t: float, torques: list[float], y: np.ndarray, cs: chassis.ChassisState, pursuit: Pursuit | None,
                steers: list[float]) -> list[float]:
        """The schedules' ``torques`` at ``t`` with the speed hold's share and the yaw-rate hold's side added."""
        speed, yaw = self.hold, self.yaw_hold
        if speed is None and yaw is None:
            return torques
        u = 0.0 if speed is None else hold_torque(speed.gains, float(y[self.speed_index]), speed.target(t), self.held_speed(cs, steers))
        w = 0.0 if yaw is None else hold_torque(yaw.gains, float(y[self.yaw_index]), self.yaw_rate_target(t, cs, pursuit), cs.yaw_rate)
        limit = (speed or yaw).gains.torque_limit
        shares = [0.0] * len(torques) if speed is None else [share(t) for share in speed.share]
        sides = [0.0] * len(torques) if yaw is None else [side(t) for side in yaw.side]
        return [drive_torque(T, share, u, limit, side, w) for T, share, side in zip(torques, shares, sides)]

    def steers(self, steers: list[float], pursuit: Pursuit | None) -> list[float]:
        """The schedules' steering angles, or the path follower's."""
        return steers if pursuit is None else wheel_angles(self.path.steering, pursuit.command, self.positions)

    def evaluate(self, y: np.ndarray, t: float) -> _Point:
        """The rover at state ``y`` and time ``t``."""
        cs = chassis.ChassisState(*y[:N_CHASSIS].tolist())
        scheduled, steers, terrain_z = self.inputs.at(t)
        pursuit = self.pursuit(cs)
        steers = self.steers(steers, pursuit)
        torques = self.torques(t, scheduled, y, cs, pursuit, steers)
        g = self.ground(cs)
        flat = y.tolist()
        corners = []
        for i, (params, (xi, yi)) in enumerate(zip(self.rover.wheels, self.positions)):
            if t >= self.locked_at.get(i + 1, math.inf):
                params = self._locked[i + 1]
            if g is not None and self.terrain.soil_regions:
                params = self._on_soil(params, self.terrain.soil_at(*g.points[i], self.outside))
            ws = wheel.unpacked_state(params, flat[self.offsets[i]: self.offsets[i + 1]])
            corners.append((params, ws, chassis.hub_kinematics(cs, xi, yi)))
        active = self.actuators(cs, g, corners, y)
        units = []
        for i, (params, ws, hub) in enumerate(corners):
            tz, g_z = (terrain_z[i], None) if g is None else (g.terrain_z[i], g.gravity[2])
            damping = None if self.suspension is None else damping_command(self.suspension, params.suspension_damping, hub[1], ws.vz_unsprung)
            u = wheel.WheelInputs(*hub, steers[i], torques[i], tz, g_z, damping, 0.0 if active is None else active[1][i])
            units.append((params, ws, u, wheel.outputs(params, ws, u)))
        motors = None
        if self.traction is not None or self.drivetrain is not None:  # a wheel's outputs do not depend on its torque
            cut = self.cut_commands(y, torques, units)
            motors = None if self.drivetrain is None else self.motors(t, y, cut, units)
            wheel_torques = cut if motors is None else [motors.torque.get(i, cut[i - 1]) for i in range(1, len(units) + 1)]
            units = [(params, ws, u._replace(torque=wheel_torques[i]), out) for i, (params, ws, u, out) in enumerate(units)]
        loads = chassis.wheel_loads(self.positions, [o.Fx for *_, o in units], [o.Fy for *_, o in units], [o.Fz for *_, o in units])
        return _Point(cs, g, units, loads, pursuit, torques, motors, active)

    def actuators(self, cs: chassis.ChassisState, g: Ground | None, corners, y: np.ndarray) -> tuple[BodyMotion, list[float]] | None:
        """What the active law reads of the rover and the force it commands of each actuator (None without one)."""
        if self.active is None:
            return None
        grades = (0.0, 0.0) if g is None else (g.grade_pitch, g.grade_roll)
        motion = BodyMotion(cs.vz, cs.pitch, cs.roll, cs.pitch_rate, cs.roll_rate, *grades, tuple(hub[1] for _, _, hub in corners),
                            tuple(ws.vz_unsprung for _, ws, _ in corners), tuple(ws.z_unsprung - hub[0] for _, ws, hub in corners))
        integral = (0.0, 0.0) if self.level_index is None else (float(y[self.level_index]), float(y[self.level_index + 1]))
        return motion, actuator_commands(self.active, self.body, motion, integral)

    def cut_commands(self, y: np.ndarray, commands: Sequence[float], units) -> list[float]:
        """The torque each wheel's motor is asked for: the driver's ``commands``, less the traction control's cut."""
        tc = self.traction
        if tc is None:
            return list(commands)
        return [tc.torque(c, float(y[self.cut_index + i]), out.slip, ws.omega) for i, (c, (_, ws, _u, out)) in enumerate(zip(commands, units))]

    def motors(self, t: float, y: np.ndarray, commands: Sequence[float], units) -> _Motors:
        """The motors' torques and powers and the bus at the wheels' ``commands`` (model §13)."""
        dt = self.drivetrain
        working = [i for i in dt.motored if t < self.failed_at.get(i, math.inf)]
        omega = {i: units[i - 1][1].omega for i in dt.motored}
        soc = float(y[self.soc_index])
        needs = [demand(dt.motor, commands[i - 1], omega[i]) for i in working]
        scale = torque_scale(needs, dt.battery.hotel_load, dt.battery.deliverable_power(soc))
        torque, power, loss = {}, {}, {}
        for i in dt.motored:
            run = dt.motor.operate(commands[i - 1], omega[i], scale) if i in working else None
            torque[i], power[i], loss[i] = (0.0, 0.0, 0.0) if run is None else (run.wheel_torque, run.power, run.loss)
        terminal, brake = dt.battery.terminal_power(sum(power.values()))
        return _Motors(torque, power, loss, terminal, brake, dt.battery.current(terminal, soc))

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        cs, g, units, loads, pursuit, commands, motors, active = self.evaluate(y, t)
        grades = (0.0, 0.0) if g is None else (g.grade_pitch, g.grade_roll)
        dy = list(chassis.derivative(self.rover.chassis, cs, loads, *grades))
        for params, ws, u, out in units:
            dy.extend(wheel.derivative(params, ws, u, out))
        hold = self.hold
        if hold is not None:
            dy.append(integral_rate(hold.gains, float(y[self.speed_index]), hold.target(t), self.held_speed(cs, [u.steer for _, _, u, _ in units])))
        if self.yaw_hold is not None:
            target = self.yaw_rate_target(t, cs, pursuit)
            dy.append(integral_rate(self.yaw_hold.gains, float(y[self.yaw_index]), target, cs.yaw_rate))
        if self.traction is not None:
            for i, (command, (_, ws, _u, out)) in enumerate(zip(commands, units)):
                cut, rate = float(y[self.cut_index + i]), self.traction.integral_rate(command, out.slip, ws.omega)
                dy.append(0.0 if (cut <= 0.0 and rate < 0.0) or (cut >= MAX_CUT and rate > 0.0) else rate)
        if self.drivetrain is not None:
            dy.extend(self._drivetrain_rates(motors, units))
        if self.level_index is not None:
            dy.extend(active_integral_rate(self.active, *active))
        return np.array(dy)

    def _drivetrain_rates(self, motors: _Motors, units) -> list[float]:
        """dSoC/dt, then each motor's energies' rates, then the battery's."""
        dt = self.drivetrain
        rates = [-motors.current / dt.battery.capacity]
        for i in dt.motored:
            mechanical = motors.torque[i] * units[i - 1][1].omega
            rates += [max(mechanical, 0.0), max(-mechanical, 0.0), motors.loss[i]]
        resistive = dt.battery.internal_resistance * motors.current ** 2
        energies = {"battery_energy": motors.terminal + resistive, "bus_energy": motors.terminal, "hotel_energy": dt.battery.hotel_load,
                    "brake_energy": motors.brake, "resistive_loss_energy": resistive}
        return rates + [energies[name] for name in BATTERY_ENERGIES]


def _sparsity(model: _Model) -> lil_matrix:
    n = model.n_states
    holds = [i for i in (model.speed_index, model.yaw_index) if i is not None]
    pattern = lil_matrix((n, n), dtype=int)
    pattern[:N_CHASSIS, :] = 1
    for i in range(model.rover.n_wheels):
        rows = slice(model.offsets[i], model.offsets[i + 1])
        pattern[rows, :N_CHASSIS] = 1
        pattern[rows, rows] = 1
        for h in holds:
            pattern[rows, h] = 1
    for h in holds:
        pattern[h, :] = 1
    coupled = []  # states every wheel's torque reads: its cut, the state of charge (the torque scale)
    if model.cut_index is not None:
        for i in range(model.rover.n_wheels):
            pattern[model.cut_index + i, :] = 1
            pattern[model.offsets[i]: model.offsets[i + 1], model.cut_index + i] = 1
    if model.level_index is not None:  # the integrals read the chassis and every wheel; every actuator reads them
        pattern[model.level_index: model.level_index + 2, :] = 1
        coupled += [model.level_index, model.level_index + 1]
    if model.soc_index is not None:
        coupled.append(model.soc_index)
        pattern[model.soc_index:, :] = 1  # the charge and the energies: quadratures of everything
    for c in coupled:
        pattern[N_CHASSIS: model.offsets[-1], c] = 1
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
    max_step: float | None = None,
    terrain: Terrain | None = None,
    suspension: DampingLaw | None = None,
    seats: Sequence[tuple[float, float, float]] = (),
    drivetrain: Drivetrain | None = None,
    motor_failures: Mapping[int, tuple[float, bool]] | None = None,
    active_suspension: ActiveLaw | None = None,
) -> RunResult:
    """Solve the rover's equations from static equilibrium at ``initial_speed`` [m/s].

    Every wheel starts rolling without slip (r omega = v0) unless
    ``initial_omega`` [rad/s] is given. ``terrain``: the ground (model §7;
    None: level). A speed hold in ``inputs`` is solved as the continuous PI
    controller the driver unit samples; a ``suspension`` law commands the
    dampers continuously (the controller unit samples it). ``seats`` (x, y, z) [m]: the crew seats
    whose accelerations are recorded. A ``drivetrain`` puts its motors on its motored wheels and
    its battery behind them; ``motor_failures`` (wheel -> (time [s], locked)): from then on that
    motor gives nothing and draws nothing (its torque schedules in ``inputs`` are cut there), and
    a locked one holds its wheel still. An ``active_suspension`` law commands the actuators
    continuously (its levelling integrals as states). With traction control in ``inputs`` the default method is BDF
    (Radau's Newton iteration diverged at the kinks of the cut integrals' bounds). ``max_step`` [s] bounds the solver's
    step: by default none on level ground, :data:`TERRAIN_MAX_STEP` on a
    terrain, whose kinks and lift-offs a large step would leap over into
    divergence. Signals are sampled every
    ``output_interval`` [s] and carry the names the co-simulation records.
    """
    if inputs.n_wheels != rover.n_wheels:
        raise ValueError(f"inputs for {inputs.n_wheels} wheels given to a {rover.n_wheels}-wheel rover")
    model = _Model(rover, inputs, terrain, suspension, seats, drivetrain, motor_failures, active_suspension)
    y0 = np.zeros(model.n_states)
    y0[chassis.ChassisState._fields.index("vx")] = initial_speed
    for i, params in enumerate(rover.wheels):
        omega = initial_omega[i] if initial_omega is not None else initial_speed / params.wheel_radius
        y0[model.offsets[i]: model.offsets[i + 1]] = wheel.packed_state(params, wheel.initial_state(params, omega))
    if inputs.speed_hold is not None:
        y0[model.speed_index] = inputs.speed_hold.torque0
    if drivetrain is not None:
        y0[model.soc_index] = drivetrain.battery.initial_soc

    n_out = int(round(stop_time / output_interval))
    t_out = np.array([k * output_interval for k in range(n_out + 1)])
    locks = [t for t in model.locked_at.values() if 0.0 < t < stop_time]
    edges = [0.0, *sorted({*inputs.breakpoints(0.0, stop_time), *locks}), stop_time]
    states = np.empty((len(t_out), len(y0)))
    states[0] = y0
    if max_step is None:
        max_step = math.inf if terrain is None else TERRAIN_MAX_STEP
    if inputs.traction is not None and method == "Radau":
        method = "BDF"  # the cut integrals' bounds make the right-hand side kink, where Radau's Newton iteration diverges
    options = dict(method=method, rtol=rtol, atol=atol, max_step=max_step)
    if method in ("Radau", "BDF"):
        options["jac_sparsity"] = _sparsity(model)
    y = y0
    spin = wheel.WheelState._fields.index("omega")
    for t_a, t_b in zip(edges, edges[1:]):
        for i, t_lock in model.locked_at.items():  # the wheel stops where it locks
            if t_a >= t_lock - _TIME_EPS:
                y = y.copy()
                y[model.offsets[i - 1] + spin] = 0.0
        # Inputs of the segment [t_a, t_b): a schedule switching at t_b must
        # not leak into the segment's last evaluations.
        t_last = math.nextafter(t_b, t_a)
        inside = np.flatnonzero((t_out > t_a + _TIME_EPS) & (t_out < t_b - _TIME_EPS))
        t_eval = np.append(t_out[inside], t_b)
        # scipy's finite-difference Jacobian probes huge steps across the slip
        # ratio's kinks and warns of overflows it then discards.
        with np.errstate(over="ignore", invalid="ignore"):
            sol = solve_ivp(lambda t, yy, lo=t_a, hi=t_last: model.rhs(min(max(t, lo), hi), yy), (t_a, t_b), y, t_eval=t_eval, **options)
        if not sol.success:
            raise RuntimeError(f"reference solver failed in [{t_a}, {t_b}] s: {sol.message}")
        states[inside] = sol.y[:, :-1].T
        y = sol.y[:, -1]
        states[np.abs(t_out - t_b) <= _TIME_EPS] = y
    if drivetrain is not None and states[:, model.soc_index].min() < 0.0:
        raise RuntimeError("the battery empties before the end: the reference does not end a run there (shorten it)")
    return _signals(model, t_out, states)


def _signals(model: _Model, t_out: np.ndarray, states: np.ndarray) -> RunResult:
    rover = model.rover
    names = [f"chassis.{v}" for v in CHASSIS_OUTPUTS]
    names += [f"chassis.seat{k}.{a}" for k in range(1, len(model.seats) + 1) for a in ("ax", "ay", "az")]
    elements = any(wheel.has_suspension_elements(p) for p in rover.wheels)  # as the co-simulation records them
    kept = [j for j, v in enumerate(wheel.OUTPUT_NAMES) if elements or v not in wheel.ELEMENT_OUTPUTS]
    for i in range(1, rover.n_wheels + 1):
        names += [f"wheel{i}.{wheel.OUTPUT_NAMES[j]}" for j in kept]
        names += [f"wheel{i}.{v}" for v in ("torque", "steer")] + ([f"wheel{i}.damping"] if model.suspension is not None else [])
        if model.terrain is not None:
            names += [f"wheel{i}.terrain_z", f"wheel{i}.rim_height"]
    if model.terrain is not None:
        names += ["terrain.grade_pitch", "terrain.grade_roll", "terrain.ground_z"]
    if model.path is not None:
        names += ["driver.cross_track_error", "driver.heading_error", "driver.path_progress"]
    if model.yaw_hold is not None:
        names += ["driver.yaw_rate_target"]
    dt = model.drivetrain
    if dt is not None:
        names += [f"motor{i}.{v}" for i in dt.motored for v in (*MOTOR_OUTPUTS, *SOLVED_MOTOR_ENERGIES)]
        names += ["battery.soc", *(f"battery.{v}" for v in (*BATTERY_OUTPUTS, *BATTERY_ENERGIES))]
    table = np.empty((len(t_out), len(names)))
    model.rewind()
    for k, (t, y) in enumerate(zip(t_out, states)):
        cs, g, units, loads, pursuit, _, motors, _ = model.evaluate(y, float(t))
        grades = (0.0, 0.0) if g is None else (g.grade_pitch, g.grade_roll)
        body = chassis.body_acceleration(rover.chassis, cs, loads, *grades)
        row = [*cs, body.ax, body.ay, chassis.sideslip(cs), body.az]
        for seat in model.seats:
            row += chassis.point_acceleration(body, cs, seat)
        for i, (_params, _ws, u, out) in enumerate(units):
            row += [out[j] for j in kept] + [u.torque, u.steer] + ([u.damping] if model.suspension is not None else [])
            if g is not None:
                row += [g.terrain_z[i], g.rim_height[i]]
        if g is not None:
            row += [g.grade_pitch, g.grade_roll, g.ground_z]
        if pursuit is not None:
            row += [pursuit.cross_track, pursuit.heading_error, pursuit.progress]
        if model.yaw_hold is not None:
            row += [model.yaw_rate_target(float(t), cs, pursuit)]
        if dt is not None:
            row += _drivetrain_row(model, y, units, motors)
        table[k] = row
    return RunResult(t_out, {name: table[:, j].copy() for j, name in enumerate(names)}, {"solver": "reference"})


def _drivetrain_row(model: _Model, y: np.ndarray, units, motors: _Motors) -> list[float]:
    """The motors' and the battery's signals at one sample, in the order :func:`_signals` names them."""
    dt = model.drivetrain
    row: list[float] = []
    energies = iter(y[model.soc_index + 1:].tolist())
    for i in dt.motored:
        row += [motors.torque[i], dt.motor.gear_ratio * units[i - 1][1].omega, motors.power[i], motors.loss[i]]
        row += [next(energies) for _ in SOLVED_MOTOR_ENERGIES]
    soc = float(y[model.soc_index])
    voltage = dt.battery.open_circuit_voltage(soc) - dt.battery.internal_resistance * motors.current
    row += [soc, motors.terminal, motors.brake, motors.current, voltage, dt.battery.energy_left(soc)]
    return row + list(energies)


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
        return list(wheel.derivative(params, wheel.unpacked_state(params, y.tolist()), inputs))

    t_eval = np.asarray(times, dtype=float)
    sol = solve_ivp(rhs, (0.0, float(t_eval[-1])), wheel.packed_state(params, initial_state), method="Radau", t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"wheel reference failed: {sol.message}")
    rows = [wheel.outputs(params, wheel.unpacked_state(params, y), inputs) for y in sol.y.T.tolist()]
    return RunResult(t_eval, {name: np.array([r[j] for r in rows]) for j, name in enumerate(wheel.OUTPUT_NAMES)})
