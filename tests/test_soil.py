import math

import pytest

from wheel_fmu import soil
from wheel_fmu.soil import Soil, contact, shear_bracket, slip_angle, slip_ratio, traction
from wheel_fmu.unit import static_operating_point, wheel_unit_defaults

SOIL = Soil()


@pytest.mark.parametrize("n, torque, sinkage_mm", [(4, 332.3, 40.4), (6, 238.4, 31.7), (8, 192.8, 27.0)])
def test_table_5_4(n, torque, sinkage_mm):
    point = static_operating_point(wheel_unit_defaults(n))
    assert round(point.minimum_torque, 1) == torque
    assert round(point.sinkage * 1e3, 1) == sinkage_mm


def test_static_load_and_entry_angle_closed_form():
    p = wheel_unit_defaults(6)
    point = static_operating_point(p)
    assert point.wheel_load == pytest.approx((4000 / 6 + 100) * 1.62)
    assert point.entry_angle == pytest.approx(math.acos(1 - point.sinkage / 0.5), rel=1e-12)
    assert point.contact_length == pytest.approx(0.5 * point.entry_angle)
    # Eq. 3.16 is the n = 1 closed form of R_c
    rc_316 = 0.85854 * (point.wheel_load**4 / ((1400 + 0.4 * 820000) * 1.0**2)) ** (1 / 3)
    assert point.Rc == pytest.approx(rc_316, rel=1e-4)


def test_bracket_matches_series_for_small_j():
    K = 0.018
    for j in (1e-12, 1e-9, 1e-6, 1e-4, 5e-4, 9e-4, 1e-3):
        x = j / K
        series = sum((-1) ** (k + 1) * x**k / math.factorial(k + 1) for k in range(1, 15))
        assert shear_bracket(j, K) == pytest.approx(series, rel=1e-13)


def test_bracket_is_continuous_across_the_series_switch_and_tends_to_one():
    K = 0.018
    j = 0.05 * K
    below = shear_bracket(math.nextafter(j, 0), K)
    above = shear_bracket(j, K)
    assert above == pytest.approx(below, rel=1e-14)
    assert shear_bracket(0.0, K) == 0.0
    assert shear_bracket(100 * K, K) == pytest.approx(1 - 1 / 100, rel=1e-12)


def test_bracket_per_length_derivative_against_finite_difference():
    K = 0.018
    for j in (1e-5, 5e-4, 1e-3, 0.01, 0.1):
        g, d = soil._shear_bracket_per_length_and_derivative(j, K)
        assert g == soil.shear_bracket_per_length(j, K)
        h = j * 1e-5
        fd = (soil.shear_bracket_per_length(j + h, K) - soil.shear_bracket_per_length(j - h, K)) / (2 * h)
        assert d == pytest.approx(fd, rel=1e-5)


def test_zero_sinkage_and_lifted_wheel_give_finite_zero_forces():
    assert soil.bulldozing_resistance(0.0, 0.4, 0.5, SOIL) == 0.0
    assert soil.compaction_resistance(0.0, 0.4, SOIL) == 0.0
    tiny = soil.bulldozing_resistance(1e-300, 0.4, 0.5, SOIL)
    assert math.isfinite(tiny) and 0.0 <= tiny < 1e-100
    patch = contact(0.0, 0.5, 0.4, SOIL)
    assert patch.sinkage == 0.0 and patch.compaction_resistance == 0.0 and patch.bulldozing_resistance == 0.0
    tr = traction(patch, 3.0, 1.0, 0.5, SOIL, 0.01)
    assert (tr.gross_traction, tr.Fx_gross, tr.Fy_gross) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "rim, v, s_sign",
    [(1.1, 1.0, +1), (0.9, 1.0, -1), (-1.1, -1.0, -1), (-0.9, -1.0, +1)],
)
def test_slip_ratio_signs_forward_and_reverse(rim, v, s_sign):
    # driving forward / braking forward / driving in reverse / braking in reverse
    s = slip_ratio(rim, v, 0.01)
    assert math.copysign(1, s) == s_sign
    assert abs(s) == pytest.approx(abs(rim - v) / max(abs(rim), abs(v)))


def test_slip_ratio_limits():
    assert slip_ratio(0.0, 0.0, 0.01) == 0.0
    assert slip_ratio(5.0, 0.0, 0.01) == 1.0  # spinning in place
    assert slip_ratio(0.0, 2.0, 0.01) == -1.0  # locked wheel sliding
    assert slip_ratio(-3.0, 2.0, 0.01) == -1.0  # clipped


@pytest.mark.parametrize("vx", [1.0, -1.0])
@pytest.mark.parametrize("vy", [0.2, -0.2])
def test_slip_angle_and_lateral_force_oppose_sliding(vx, vy):
    alpha = slip_angle(vx, vy, 0.01)
    assert math.copysign(1, alpha) == -math.copysign(1, vy)
    patch = contact(1242.0, 0.5, 0.4, SOIL)
    tr = traction(patch, vx / 0.5 * 0.5, vx, vy, SOIL, 0.01)
    assert tr.Fy_gross * vy < 0


def test_gross_traction_within_coulomb_bound_and_split_consistent():
    patch = contact(1242.0, 0.5, 0.4, SOIL)
    for rim, vx, vy in [(1.5, 1.0, 0.0), (1.0, 1.0, 0.3), (3.0, 0.1, -2.0), (0.0, 1.0, 0.0)]:
        tr = traction(patch, rim, vx, vy, SOIL, 0.01)
        assert abs(tr.gross_traction) <= patch.shear_capacity
        assert math.hypot(tr.Fx_gross, tr.Fy_gross) == pytest.approx(tr.gross_traction, rel=1e-12)


def test_Fx_gross_derivative_against_finite_difference():
    patch = contact(1242.0, 0.5, 0.4, SOIL)
    for rim, vx, vy in [(1.2, 1.0, 0.0), (0.8, 1.0, 0.1), (-1.2, -1.0, 0.05), (-0.7, -1.0, 0.0), (0.3, 0.28, -0.02)]:
        F, dF = soil.Fx_gross_and_derivative(patch, rim, vx, vy, SOIL, 0.01)
        assert F == pytest.approx(traction(patch, rim, vx, vy, SOIL, 0.01).Fx_gross, rel=1e-12)
        h = 1e-7
        fd = (traction(patch, rim + h, vx, vy, SOIL, 0.01).Fx_gross - traction(patch, rim - h, vx, vy, SOIL, 0.01).Fx_gross) / (2 * h)
        assert dF == pytest.approx(fd, rel=1e-4)


def test_bearing_factor_moduli_option():
    derived = SOIL.with_moduli_from_bearing_factors()
    phi = math.radians(35)
    assert derived.K_c == pytest.approx((48.09 - math.tan(phi)) * math.cos(phi) ** 2)
    assert derived.K_gamma == pytest.approx((2 * 33.27 / math.tan(phi) + 1) * math.cos(phi) ** 2)


def _traction_values(patch, rim_speed, v_xw, v_yw):
    tr = traction(patch, rim_speed, v_xw, v_yw, SOIL, 0.01)
    return tr.Fx_gross, tr.Fy_gross, tr.slip_angle


def test_traction_and_its_partials_driving_braking_backwards_creeping_and_sliding():
    import random

    rng = random.Random(7)
    patch = contact(static_operating_point(wheel_unit_defaults(6)).wheel_load, 0.5, 0.4, SOIL)
    cases = [(2.9, 2.7, 0.05), (2.0, 2.7, -0.3), (-2.1, -2.0, 0.02), (0.013, 0.012, 3e-4), (0.004, 0.0, 0.006), (3.0, 0.02, 0.0)]
    for _ in range(400):
        v = rng.choice([rng.uniform(-3.0, 3.0), rng.uniform(-0.03, 0.03)])
        cases.append((rng.choice([v * rng.uniform(0.5, 1.6), rng.uniform(-4.0, 4.0)]), v, rng.choice([rng.uniform(-0.6, 0.6), rng.uniform(-0.02, 0.02)])))
    for rim, vx, vy in cases:
        tr, d = soil.traction_and_partials(patch, rim, vx, vy, SOIL, 0.01)
        assert tr == traction(patch, rim, vx, vy, SOIL, 0.01)  # the same traction as the one without its derivatives
        step = 1e-7 * max(abs(rim), abs(vx), 0.01)
        expected = []
        for axis in range(3):
            up, down = [rim, vx, vy], [rim, vx, vy]
            up[axis] += step
            down[axis] -= step
            expected.append([(a - b) / (2 * step) for a, b in zip(_traction_values(patch, *up), _traction_values(patch, *down))])
        got = [(d.dFx_drim, d.dFy_drim, 0.0), (d.dFx_dvx, d.dFy_dvx, d.dalpha_dvx), (d.dFx_dvy, d.dFy_dvy, d.dalpha_dvy)]
        rounding = [4e-16 * abs(value) / step for value in _traction_values(patch, rim, vx, vy)]  # of the central differences
        for axis in range(3):
            for k in range(3):
                assert abs(got[axis][k] - expected[axis][k]) <= 1e-6 * abs(expected[axis][k]) + rounding[k], (rim, vx, vy, axis, k)


@pytest.mark.parametrize("rim, vx", [(2.0, 0.0), (0.0, 0.5), (-2.0, 0.0), (0.005, -0.005), (0.01, 0.0), (0.0, 0.01)])
def test_at_a_kink_the_traction_partials_are_those_of_an_increase(rim, vx):
    # a wheel spinning on a standing hub (s = 1), a locked wheel (s = -1), |r w| = |v|, s = 1 where |r w| = v_eps (an increase clips)
    patch = contact(static_operating_point(wheel_unit_defaults(6)).wheel_load, 0.5, 0.4, SOIL)
    d = soil.traction_and_partials(patch, rim, vx, 0.0, SOIL, 0.01)[1]
    step = 1e-9
    base = _traction_values(patch, rim, vx, 0.0)
    by_rim = (_traction_values(patch, rim + step, vx, 0.0)[0] - base[0]) / step
    by_vx = (_traction_values(patch, rim, vx + step, 0.0)[0] - base[0]) / step
    assert d.dFx_drim == pytest.approx(by_rim, rel=1e-4, abs=1e-3)
    assert d.dFx_dvx == pytest.approx(by_vx, rel=1e-4, abs=1e-3)
