"""The wheel forces' linear law over a step (docs/engine.md): the wheel's sensitivity to the hub
velocity, the chassis applying it implicitly, and the stalled and parked steady-model rover it
keeps from oscillating, on real runs of the FMUs."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from chassis_fmu.dynamics import ChassisState, advance, chassis_defaults, hub_damping, hub_kinematics, wheel_loads, wheel_positions, with_law
from orchestrator.apps.runner import run_scenario
from orchestrator.apps.scenario import load_scenario
from orchestrator.cosim.results import RunResult
from orchestrator.rover.run import run_cosimulation
from wheel_fmu.unit import WheelInputs, WheelState, hub_sensitivity, outputs, wheel_unit_defaults

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
P6 = wheel_unit_defaults(6)
C6 = chassis_defaults(6)
T_MIN = 238.35797438463788  # N m, the 6-wheel rover's T_min (Table 5.4)


def _forces(x: WheelState, u: WheelInputs) -> np.ndarray:
    out = outputs(P6, x, u)
    return np.array([out.Fx, out.Fy])


@pytest.mark.parametrize("vx, vy, steer, omega", [(2.7, 0.05, 0.1, 5.6), (0.012, 0.0003, 0.0, 0.029), (-1.0, 0.02, -0.2, -2.1)])
def test_over_no_time_the_sensitivity_is_the_forces_derivative_at_a_fixed_spin(vx, vy, steer, omega):
    x = WheelState(0.0, 0.0, omega)
    u = WheelInputs(hub_vx=vx, hub_vy=vy, steer=steer, torque=T_MIN)
    d = hub_sensitivity(P6, x, u, 0.0)
    step = 1e-6 * max(abs(vx), P6.v_eps)
    by_vx = (_forces(x, u._replace(hub_vx=vx + step)) - _forces(x, u._replace(hub_vx=vx - step))) / (2 * step)
    by_vy = (_forces(x, u._replace(hub_vy=vy + step)) - _forces(x, u._replace(hub_vy=vy - step))) / (2 * step)
    expected = [by_vx[0], by_vy[0], by_vx[1], by_vy[1]]
    scale = max(abs(v) for v in expected)
    assert all(abs(a - b) <= 1e-4 * scale for a, b in zip(d, expected)), (d, expected)


@pytest.mark.parametrize("vx", [2.7, 0.5, 0.012])
def test_over_a_long_step_the_sensitivity_is_that_of_the_spin_equilibrium(vx):
    # the spin settles where T = r F_x,gross; over a step far longer than its time constant the force
    # follows the hub velocity along that equilibrium
    def equilibrium_force(v: float) -> float:
        u = WheelInputs(hub_vx=v, torque=T_MIN)

        def residual(omega: float) -> float:
            return T_MIN - P6.wheel_radius * outputs(P6, WheelState(0.0, 0.0, omega), u).Fx_gross

        omega = brentq(residual, v / P6.wheel_radius, 10.0 * (v + P6.v_eps) / P6.wheel_radius, xtol=1e-15, rtol=1e-15)
        return outputs(P6, WheelState(0.0, 0.0, omega), u).Fx, omega

    _, omega = equilibrium_force(vx)
    d = hub_sensitivity(P6, WheelState(0.0, 0.0, omega), WheelInputs(hub_vx=vx, torque=T_MIN), 1e3)
    step = 1e-5 * vx
    expected = (equilibrium_force(vx + step)[0] - equilibrium_force(vx - step)[0]) / (2 * step)
    instantaneous = hub_sensitivity(P6, WheelState(0.0, 0.0, omega), WheelInputs(hub_vx=vx, torque=T_MIN), 0.0).dFx_dvx
    assert abs(d.dFx_dvx - expected) <= 2e-3 * abs(instantaneous)
    assert abs(instantaneous) > 1.2 * abs(expected)  # the spin's relaxation matters


def test_a_lifted_wheel_has_no_sensitivity():
    u = WheelInputs(hub_vx=2.0, terrain_z=-1.0)
    assert hub_sensitivity(P6, WheelState(0.0, 0.0, 4.0), u, 0.005) == (0.0, 0.0, 0.0, 0.0)


def _law(rng: np.random.Generator, n: int, damping: float):
    intercepts = [tuple(rng.normal(0.0, 300.0, 2)) for _ in range(n)]
    sensitivity = [tuple(-damping * (1.0 + 0.3 * rng.random(4)) * np.array([1.0, 0.1, 0.1, 1.0])) for _ in range(n)]
    return intercepts, sensitivity


def test_the_law_sums_to_the_wheel_forces_at_the_hub_velocities():
    rng = np.random.default_rng(3)
    positions = wheel_positions(C6)
    intercepts, sensitivity = _law(rng, 6, 2e3)
    x = ChassisState(vx=2.1, vy=-0.07, yaw_rate=0.05)
    fx, fy = [], []
    for (wx, wy), (f0x, f0y), (dxx, dxy, dyx, dyy) in zip(positions, intercepts, sensitivity):
        _, _, hvx, hvy = hub_kinematics(x, wx, wy)
        fx.append(f0x + dxx * hvx + dxy * hvy)
        fy.append(f0y + dyx * hvx + dyy * hvy)
    expected = wheel_loads(positions, fx, fy, [0.0] * 6)
    got = with_law(wheel_loads(positions, [0.0] * 6, [0.0] * 6, [0.0] * 6), hub_damping(positions, intercepts, sensitivity), x)
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-9)
    assert hub_damping(positions, [(0.0, 0.0)] * 6, [(0.0,) * 4] * 6) is None


@pytest.mark.parametrize("damping, h", [(50.0, 0.005), (5e5, 0.005), (5e5, 0.05)])
def test_pure_damping_decays_exactly_however_stiff(damping, h):
    # every wheel pushes back -d v_x: v_x(t) = v0 exp(-N d t / m); Lawson's step takes it exactly,
    # the explicit one (used while h N d / m <= 1/2) to Runge-Kutta's accuracy; the position is
    # Runge-Kutta's quadrature of the stage velocities, exact only where the decay is resolved
    positions = wheel_positions(C6)
    law = hub_damping(positions, [(0.0, 0.0)] * 6, [(-damping, 0.0, 0.0, 0.0)] * 6)
    x = ChassisState(vx=0.5)
    none = wheel_loads(positions, [0.0] * 6, [0.0] * 6, [0.0] * 6)
    rate = 6 * damping / C6.planar_mass
    end = advance(C6, x, none, h, law=law)
    exact = 0.5 * math.exp(-rate * h)
    assert end.vx == pytest.approx(exact, rel=1e-9 if rate * h > 0.5 else 1e-8)
    if rate * h < 0.5:
        assert end.X == pytest.approx(0.5 * (1.0 - math.exp(-rate * h)) / rate, rel=1e-6)


def test_a_law_without_damping_is_the_forces_held():
    positions = wheel_positions(C6)
    rng = np.random.default_rng(5)
    intercepts = [tuple(rng.normal(0.0, 300.0, 2)) for _ in range(6)]
    x = ChassisState(vx=2.0, yaw_rate=0.03)
    held = wheel_loads(positions, [f[0] for f in intercepts], [f[1] for f in intercepts], [0.0] * 6)
    none = wheel_loads(positions, [0.0] * 6, [0.0] * 6, [0.0] * 6)
    by_law = advance(C6, x, none, 0.01, law=hub_damping(positions, intercepts, [(0.0,) * 4] * 6))
    assert by_law == pytest.approx(advance(C6, x, held, 0.01), rel=1e-13, abs=1e-15)


# --- real runs of the FMUs ----------------------------------------------------------------


def _slow_stall(step_control: str):
    """The single-motor-loss rover of thesis §5.5 started at 0.2 km/h: it stalls within a second."""
    scenario = load_scenario(SCENARIOS / "stall.toml", step_control=step_control)
    return dataclasses.replace(scenario, initial_speed=0.2 / 3.6, duration=3.0, output_interval=0.005)


@pytest.mark.parametrize("step_control", ["fixed", "adaptive"])
def test_a_stalled_steady_rover_creeps_at_its_equilibrium_without_oscillating(fmu_dir, tmp_path, step_control):
    # five motors at T_min against six wheels' resistances: sum F_x = R (5 - 6 tanh(v / v_eps)) = 0
    outcome = run_scenario(_slow_stall(step_control), tmp_path, fmu_dir=fmu_dir, progress=False, figures="none", log=lambda *a: None)
    assert outcome.status == "ok", outcome.reason
    r = RunResult.from_file(tmp_path / "results.csv")
    late = r.time >= 2.0
    assert r["chassis.vx"][late] == pytest.approx(P6.v_eps * math.atanh(5.0 / 6.0), rel=2e-3)
    yaw_rate = r["chassis.yaw_rate"][late]
    assert np.abs(np.diff(yaw_rate, 2)).max() < 1e-4  # no step-to-step swing (it was +-0.005 rad/s)
    assert np.abs(np.diff(r["wheel1.Fx"][late], 2)).max() < 20.0  # N (it was +-900 N)


def test_without_the_law_the_stalled_steady_rover_oscillates(fmu_dir):
    scenario = _slow_stall("fixed")
    spec = dataclasses.replace(scenario.system(fmu_dir), force_law=False)
    r = run_cosimulation(spec, scenario.inputs(spec.rover), stop_time=2.0, step_size=0.005)
    late = r.time >= 1.5
    assert np.abs(np.diff(r["chassis.yaw_rate"][late], 2)).max() > 1e-3  # the period-2 limit cycle of held forces


def test_the_stalled_steady_rover_creeps_as_its_reference_does(fmu_dir, tmp_path):
    scenario = _slow_stall("fixed")
    for out, reference in ((tmp_path / "cosim", False), (tmp_path / "reference", True)):
        outcome = run_scenario(scenario, out, fmu_dir=fmu_dir, reference=reference, progress=False, figures="none", log=lambda *a: None)
        assert outcome.status == "ok", outcome.reason
    cosim, ref = (RunResult.from_file(tmp_path / d / "results.csv") for d in ("cosim", "reference"))
    late = cosim.time >= 1.0
    assert np.abs(cosim["chassis.vx"][late] - np.interp(cosim.time[late], ref.time, ref["chassis.vx"])).max() < 1e-5  # m/s


@pytest.mark.parametrize("new_steer", [0.05, 0.12])
def test_the_wheel_fmu_gives_the_units_law_after_a_masters_sets(fmu_dir, new_steer):
    # what a master reads every step: the suspension force and the law, after setting the inputs for the
    # next step; the FMU reads them without the traction and reuses the law's forces while only inputs
    # the forces ignore are set (new_steer = 0.05: unchanged). They must be what the unit's functions give.
    from tests.fmu_driver import Driven
    from wheel_fmu.unit import advance, outputs_and_sensitivity

    names = ("hub_z", "hub_vz", "hub_vx", "hub_vy", "steer", "torque")
    first = dict(zip(names, (0.002, 0.01, 2.0, 0.03, 0.05, T_MIN)))
    then = dict(zip(names, (0.0025, -0.02, 2.01, 0.028, new_steer, 1.1 * T_MIN)))
    law = ("law.Fx0", "law.Fy0", "law.dFx_dvx", "law.dFx_dvy", "law.dFy_dvx", "law.dFy_dvy")
    unit = Driven(fmu_dir / "WheelSuspension.fmu", parameters={"omega0": 4.1})
    unit.set(**first)
    unit.step(0.005)
    unit.get("Fz", *law)
    unit.set(**then)
    fz, *got = unit.get("Fz", *law)
    unit.close()
    x = advance(P6, WheelState(0.0, 0.0, 4.1), WheelInputs(**first), 0.005).state  # the first step holds the hub velocity
    _, d = outputs_and_sensitivity(P6, x, WheelInputs(**first), 0.005)
    at_taken = outputs(P6, x, WheelInputs(**then)._replace(hub_vx=first["hub_vx"], hub_vy=first["hub_vy"]))
    v = (first["hub_vx"], first["hub_vy"])
    expected = (at_taken.Fx - d.dFx_dvx * v[0] - d.dFx_dvy * v[1], at_taken.Fy - d.dFy_dvx * v[0] - d.dFy_dvy * v[1], *d)
    assert fz == outputs(P6, x, WheelInputs(**then)).Fz
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-9)
