import math

import pytest

from chassis_fmu.dynamics import (
    ChassisState,
    advance,
    chassis_defaults,
    derivative,
    hub_kinematics,
    wheel_label,
    wheel_loads,
    wheel_positions,
)

P6 = chassis_defaults(6)


def test_inertias_eq_5_2_and_5_3():
    assert P6.I_xx == pytest.approx(6480.0)
    assert P6.I_yy == pytest.approx(12253.3, abs=0.05)
    assert P6.I_zz == P6.I_yy
    assert P6.planar_mass == 4600.0


def test_z_pattern_positions():
    assert wheel_positions(chassis_defaults(6)) == [(2.6, 1.8), (2.6, -1.8), (0.0, 1.8), (0.0, -1.8), (-2.6, 1.8), (-2.6, -1.8)]
    xs = [x for x, _ in wheel_positions(chassis_defaults(8))[::2]]
    assert xs == pytest.approx([2.6, 0.8667, -0.8667, -2.6], abs=1e-4)
    assert [wheel_label(i, 8) for i in (1, 2, 3, 6, 7, 8)] == ["front-left", "front-right", "mid-left 1", "mid-right 2", "rear-left", "rear-right"]
    with pytest.raises(ValueError, match="even integer >= 4"):
        chassis_defaults(5)


def _static_loads(p):
    pos = wheel_positions(p)
    w = p.sprung_mass * p.gravity / p.n_wheels
    return pos, wheel_loads(pos, [0.0] * p.n_wheels, [0.0] * p.n_wheels, [w] * p.n_wheels)


def test_static_equilibrium():
    _pos, loads = _static_loads(P6)
    assert all(abs(d) < 1e-12 for d in derivative(P6, ChassisState(), loads))


def test_hub_kinematics_signs():
    x = ChassisState(vx=2.0, yaw_rate=0.1, pitch=0.01, roll=0.02, vz=0.3, pitch_rate=0.1, roll_rate=-0.2)
    z, vz, vx, vy = hub_kinematics(x, 2.6, 1.8)
    assert z == pytest.approx(-2.6 * 0.01 + 1.8 * 0.02)  # nose down lowers the front, roll left-up raises the left
    assert vz == pytest.approx(0.3 - 2.6 * 0.1 - 1.8 * 0.2)
    assert vx == pytest.approx(2.0 - 1.8 * 0.1)  # the left side is inside a left turn
    assert vy == pytest.approx(2.6 * 0.1)


def test_constant_longitudinal_force_gives_uniform_acceleration():
    pos, base = _static_loads(P6)
    loads = base._replace(Fx=460.0)  # a = 0.1 m/s^2
    x = ChassisState(vx=1.0)
    for _ in range(100):
        x = advance(P6, x, loads, 0.01)
    assert x.vx == pytest.approx(1.1, rel=1e-12)
    assert x.X == pytest.approx(1.0 + 0.5 * 0.1, rel=1e-12)
    # the pitch settles toward the static balance of Eq. 2.42: nose up under acceleration
    assert x.pitch < 0


def test_constant_yaw_moment_closed_form():
    _pos, base = _static_loads(P6)
    loads = base._replace(yaw_moment=P6.I_zz * 0.2)
    x = ChassisState()
    for _ in range(50):
        x = advance(P6, x, loads, 0.02)
    assert x.yaw_rate == pytest.approx(0.2, rel=1e-12)
    assert x.yaw == pytest.approx(0.1, rel=1e-12)


def test_circular_motion_under_a_centripetal_force():
    # v = 2 m/s, r = 0.1 rad/s: radius 20 m, F_y = m v r
    _pos, base = _static_loads(P6)
    v, r = 2.0, 0.1
    loads = base._replace(Fy=P6.planar_mass * v * r)
    x = ChassisState(vx=v, yaw_rate=r)
    t_end = 2 * math.pi / r
    n = 2000
    for _ in range(n):
        x = advance(P6, x, loads, t_end / n)
    assert x.vx == pytest.approx(v, rel=1e-9)
    assert abs(x.vy) < 1e-9
    assert math.hypot(x.X, x.Y) < 1e-6  # back at the start after one revolution


def test_lateral_acceleration_rolls_the_left_side_up():
    _pos, base = _static_loads(P6)
    d = derivative(P6, ChassisState(), base._replace(Fy=460.0))
    assert d[-1] > 0  # roll acceleration
