import math

import pytest

from wheel_fmu import unit
from wheel_fmu.unit import WheelInputs, WheelState, advance, derivative, outputs, wheel_unit_defaults

P6 = wheel_unit_defaults(6)


def test_configuration_defaults_match_table_5_3():
    for n, k_s, c_s in [(4, 56849, 7540), (6, 37899, 5027), (8, 28424, 3770)]:
        p = wheel_unit_defaults(n)
        assert round(p.suspension_stiffness) == k_s
        assert round(p.suspension_damping) == c_s
    assert P6.spin_inertia == pytest.approx(7.5)
    assert P6.radial_stiffness == pytest.approx(58.7e3, rel=1e-3)
    assert P6.sprung_load == pytest.approx(4000 / 6 * 1.62)


def test_static_equilibrium_is_an_equilibrium():
    x = WheelState(0.0, 0.0, 0.0)
    out = outputs(P6, x, WheelInputs())
    assert out.Fz == pytest.approx(P6.sprung_load)
    assert out.wheel_load == pytest.approx(P6.static_wheel_load)
    assert derivative(P6, x, WheelInputs()) == (0.0, pytest.approx(0.0, abs=1e-12), 0.0)


def test_rest_with_zero_torque_stays_at_rest():
    x = WheelState()
    u = WheelInputs()
    out = outputs(P6, x, u)
    assert (out.Fx, out.Fy, out.slip, out.slip_angle) == (0.0, 0.0, 0.0, 0.0)
    for _ in range(100):
        x = advance(P6, x, u, 0.01).state
    assert x == WheelState(pytest.approx(0.0, abs=1e-15), pytest.approx(0.0, abs=1e-15), 0.0)


@pytest.mark.parametrize("steer", [0.0, math.radians(5), math.radians(-30), 1.2])
def test_forces_rotate_by_the_steering_angle(steer):
    u = WheelInputs(hub_vx=2.0, hub_vy=0.1, steer=steer)
    out = outputs(P6, WheelState(omega=4.4), u)
    c, s = math.cos(steer), math.sin(steer)
    assert out.Fx == pytest.approx(out.Fx_wheel * c - out.Fy_wheel * s, abs=1e-9)
    assert out.Fy == pytest.approx(out.Fx_wheel * s + out.Fy_wheel * c, abs=1e-9)
    assert math.hypot(out.Fx, out.Fy) == pytest.approx(math.hypot(out.Fx_wheel, out.Fy_wheel))


def test_steered_wheel_rolling_along_its_plane_has_no_slip_angle():
    steer = math.radians(20)
    u = WheelInputs(hub_vx=math.cos(steer), hub_vy=math.sin(steer), steer=steer)
    out = outputs(P6, WheelState(omega=2.0), u)
    assert out.slip_angle == pytest.approx(0.0, abs=1e-12)
    assert out.slip == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("vx", [1.0, -1.0])
@pytest.mark.parametrize("vy", [0.3, -0.3])
def test_net_lateral_force_opposes_lateral_sliding(vx, vy):
    out = outputs(P6, WheelState(omega=vx / 0.5), WheelInputs(hub_vx=vx, hub_vy=vy))
    assert out.Fy * vy < 0
    assert out.Fy_wheel * vy < 0


def test_resistances_oppose_travel_in_both_directions():
    fwd = outputs(P6, WheelState(omega=2.0), WheelInputs(hub_vx=1.0))
    rev = outputs(P6, WheelState(omega=-2.0), WheelInputs(hub_vx=-1.0))
    assert fwd.Fx < 0 < rev.Fx
    assert fwd.Fx == pytest.approx(-rev.Fx)
    assert fwd.drawbar_pull == pytest.approx(-(fwd.Rc + fwd.Rb))


def test_lifted_wheel_has_no_soil_forces():
    out = outputs(P6, WheelState(z_unsprung=1.0, omega=3.0), WheelInputs(hub_z=1.0, hub_vx=1.0))
    assert out.wheel_load == 0.0
    assert (out.Fx, out.Fy, out.sinkage, out.Rc, out.Rb) == (0.0, 0.0, 0.0, 0.0, 0.0)


def test_spin_reaches_the_steady_slip_where_torque_balances_traction():
    torque = 1.3 * unit.static_operating_point(P6).minimum_torque
    v = 1 / 3.6
    u = WheelInputs(hub_vx=v, torque=torque)
    x = WheelState(omega=v / 0.5)
    for _ in range(200):
        x = advance(P6, x, u, 0.01).state
    out = outputs(P6, x, u)
    assert P6.wheel_radius * out.Fx_gross == pytest.approx(torque, rel=1e-9)
    assert 0 < out.slip < 1


@pytest.mark.parametrize("h", [1e-4, 1e-3, 1e-2, 0.02, 0.1])
def test_spin_update_is_stable_at_standstill_for_any_step(h):
    # at v = 0 the spin time constant is ~J v_eps / (r^2 dF/ds): far below 0.1 ms
    u = WheelInputs(torque=50.0)
    x = WheelState()
    for _ in range(50):
        x = advance(P6, x, u, h).state
        assert math.isfinite(x.omega) and abs(x.omega) < 1.0


def test_vertical_step_matches_the_closed_form_oscillator():
    # hub held 5 mm up: the unsprung mass relaxes to k_s dz / (k_s + k_t) like a damped oscillator
    p = P6
    u = WheelInputs(hub_z=0.005)
    k = p.suspension_stiffness + p.radial_stiffness
    m, c = p.unsprung_mass, p.suspension_damping
    z_eq = p.suspension_stiffness * 0.005 / k
    a = -c / (2 * m)
    wd = math.sqrt(k / m - a * a)
    x = WheelState()
    t = 0.0
    for h in (0.001, 0.02, 0.007, 0.05):
        x = advance(p, x, u, h).state
        t += h
        expected = z_eq - z_eq * math.exp(a * t) * (math.cos(wd * t) - a / wd * math.sin(wd * t))
        assert x.z_unsprung == pytest.approx(expected, rel=1e-10)


def test_substeps_converge_to_the_same_steady_state():
    p = wheel_unit_defaults(6, max_substep=0.001)
    u = WheelInputs(hub_vx=1.0, torque=200.0)
    a = b = WheelState(omega=2.0)
    for _ in range(100):
        a = advance(p, a, u, 0.02).state
        b = advance(P6, b, u, 0.02).state
    assert a.omega == pytest.approx(b.omega, rel=1e-9)


def test_the_spin_follows_a_hub_velocity_ramp_within_a_step():
    """A decelerating hub: a 50 ms step holding the mean velocity lets the stiff spin settle
    on the mean, the ramp makes it end where fine steps on the true velocity end."""
    v0, decel, h = 2.5, 0.5, 0.05
    torque = unit.static_operating_point(P6).minimum_torque
    x0 = WheelState(0.0, 0.0, v0 / P6.wheel_radius)
    for _ in range(200):  # settle into steady rolling at v0 first
        x0 = advance(P6, x0, WheelInputs(hub_vx=v0, torque=torque), 0.005).state
    fine = x0
    n = 500
    for k in range(n):  # fine steps, each holding the true velocity at its middle
        fine = advance(P6, fine, WheelInputs(hub_vx=v0 - decel * (k + 0.5) * h / n, torque=torque), h / n).state
    mean = WheelInputs(hub_vx=v0 - decel * h / 2, torque=torque)
    held = advance(P6, x0, mean, h).state
    ramped = advance(P6, x0, mean, h, hub_acceleration=(-decel, 0.0)).state
    rim = P6.wheel_radius
    error_held = abs(held.omega - fine.omega) * rim
    error_ramped = abs(ramped.omega - fine.omega) * rim
    assert error_held > 5e-4  # [m/s] of rim speed: the spin ended near the mean velocity
    assert error_ramped < error_held / 20  # 38x closer, measured


@pytest.mark.parametrize("transient", [False, True])
def test_a_locked_wheel_is_held_still_and_skids(transient):
    from dataclasses import replace

    from wheel_fmu.types import initial_state
    from wheel_fmu.unit import hub_sensitivity

    p = replace(P6, transient_slip=transient, spin_locked=True)
    x = x0 = initial_state(p, 2.0)  # turning when it locks
    u = WheelInputs(hub_vx=1.0, torque=300.0)  # whatever the torque
    for _ in range(50):
        x = advance(p, x, u, 0.01).state
        assert x.omega == 0.0
    out = outputs(p, x, u)
    assert out.slip == -1.0 and out.Fx_gross < 0.0  # skidding: the ground brakes it
    assert derivative(p, x, u, out)[2] == 0.0
    free = replace(p, spin_locked=False)
    assert derivative(free, x, u)[2] > 0.0
    if not transient:  # the forces' law: a held spin does not relax toward the hub speed
        locked_law, free_law = hub_sensitivity(p, x0, u, 0.01), hub_sensitivity(free, x0, u, 0.01)
        assert locked_law.dFx_dvx != free_law.dFx_dvx
