"""Property-based tests of the physics over wide ranges (hypothesis)."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from chassis_fmu.dynamics import ChassisState, chassis_defaults, derivative, wheel_loads, wheel_positions
from wheel_fmu.soil import Soil
from wheel_fmu.unit import WheelInputs, WheelState, advance, outputs, wheel_unit_defaults

finite = st.floats(allow_nan=False, allow_infinity=False)
soils = st.builds(
    Soil,
    n=st.floats(0.5, 1.5),
    k_c=st.floats(0.0, 1e5),
    k_phi=st.floats(1e4, 5e6),
    cohesion=st.floats(0.0, 5000.0),
    friction_angle=st.floats(math.radians(10), math.radians(50)),
    unit_weight=st.floats(500.0, 20000.0),
    shear_modulus=st.floats(0.002, 0.1),
    K_c=st.floats(1.0, 100.0),
    K_gamma=st.floats(1.0, 200.0),
)
speeds = st.floats(-20.0, 20.0)
spins = st.floats(-100.0, 100.0)
deflections = st.floats(-0.2, 0.05)  # tyre deflection z_u - terrain: loads from 0 to ~12 kN


def _unit(soil, n=6):
    return wheel_unit_defaults(n, soil=soil)


@settings(max_examples=300, deadline=None)
@given(soil=soils, z_u=deflections, vx=speeds, vy=speeds, omega=spins, steer=st.floats(-1.5, 1.5), torque=st.floats(-2000, 2000),
       hub_z=st.floats(-0.3, 0.3), hub_vz=st.floats(-2.0, 2.0))
def test_outputs_are_finite_and_bounded(soil, z_u, vx, vy, omega, steer, torque, hub_z, hub_vz):
    p = _unit(soil)
    out = outputs(p, WheelState(z_u, 0.0, omega), WheelInputs(hub_z, hub_vz, vx, vy, steer, torque, 0.0))
    assert all(math.isfinite(v) for v in out)
    capacity = p.wheel_width * out.contact_length * soil.cohesion + out.wheel_load * math.tan(soil.friction_angle)
    slack = 1e-9 * (1.0 + capacity + out.Rc + out.Rb)
    assert out.traction <= capacity + slack  # the Coulomb bound A c + W tan(phi)
    assert abs(out.Fx_wheel) <= capacity + out.Rc + out.Rb + slack
    assert abs(out.Fy_wheel) <= capacity + out.Rb + slack
    assert math.hypot(out.Fx, out.Fy) <= math.hypot(capacity + out.Rc + out.Rb, capacity + out.Rb) + slack
    assert -1.0 <= out.slip <= 1.0 and abs(out.slip_angle) <= math.pi / 2


@settings(max_examples=300, deadline=None)
@given(soil=soils, z_u=deflections, vx=speeds, vy=speeds, omega=spins, steer=st.floats(-1.5, 1.5))
def test_the_soil_never_delivers_power(soil, z_u, vx, vy, omega, steer):
    # with zero torque the contact only dissipates: the power of the soil's forces on the hub
    # (wheel frame) plus that of its torque -r F_x,gross on the spin is never positive
    p = _unit(soil)
    u = WheelInputs(0.0, 0.0, vx, vy, steer, 0.0, 0.0)
    out = outputs(p, WheelState(z_u, 0.0, omega), u)
    c, s = math.cos(steer), math.sin(steer)
    v_xw, v_yw = vx * c + vy * s, -vx * s + vy * c
    power = out.Fx_wheel * v_xw + out.Fy_wheel * v_yw - p.wheel_radius * out.Fx_gross * omega
    scale = (abs(out.Fx_wheel) + abs(out.Fy_wheel) + abs(out.Fx_gross)) * (abs(vx) + abs(vy) + abs(omega) + 1.0)
    assert power <= 1e-9 * scale


@settings(max_examples=150, deadline=None)
@given(soil=soils, vx=speeds, omega=spins, h=st.sampled_from([1e-4, 1e-3, 5e-3, 2e-2]))
def test_free_spin_energy_does_not_grow_against_a_still_hub(soil, vx, omega, h):
    # hub at rest, no torque: the soil can only brake the spin
    p = _unit(soil)
    x = WheelState(0.0, 0.0, omega)
    result = advance(p, x, WheelInputs(), h)
    for _ in range(5):
        result = advance(p, result.state, WheelInputs(), h, result.substep, result.patch)
        assert math.isfinite(result.state.omega)
    assert abs(result.state.omega) <= abs(omega) * (1 + 1e-9) + 1e-12


@settings(max_examples=150, deadline=None)
@given(soil=soils, vx=speeds, vy=st.floats(-2, 2), omega=spins, torque=st.floats(-3000, 3000), h=st.sampled_from([1e-4, 5e-3, 2e-2]),
       hub_z=st.floats(-0.1, 0.1))
def test_the_step_stays_finite(soil, vx, vy, omega, torque, h, hub_z):
    p = _unit(soil)
    u = WheelInputs(hub_z, 0.0, vx, vy, 0.1, torque, 0.0)
    result = advance(p, WheelState(0.0, 0.0, omega), u, h)
    for _ in range(3):
        result = advance(p, result.state, u, h, result.substep, result.patch)
    assert all(math.isfinite(v) for v in result.state)


@settings(max_examples=200, deadline=None)
@given(n=st.sampled_from([4, 6, 8, 10, 12]), state=st.lists(st.floats(-5, 5), min_size=12, max_size=12),
       forces=st.lists(st.floats(-1e5, 1e5), min_size=36, max_size=36))
def test_chassis_derivative_is_finite(n, state, forces):
    p = chassis_defaults(n)
    positions = wheel_positions(p)
    loads = wheel_loads(positions, forces[0:n], forces[12:12 + n], forces[24:24 + n])
    assert all(math.isfinite(v) for v in derivative(p, ChassisState(*state), loads))
