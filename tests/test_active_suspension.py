"""Active suspension (model §14): the actuator, the laws, and real runs.

The actuator's lag, limit and power in closed form; the laws' modal forces and signs; the wheel
unit's actuator state (its force's lag and its energy against the closed form); and the co-simulated
rover on the 10° cross slope: levelling holds the cabin within 0.5° of level against gravity (passive:
the slope's 10°), inside the travel, with the actuators' energy reported, and agrees with the
monolithic reference; active skyhook against the semi-active skyhook on rough_ride (slow)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from orchestrator.apps.cli import main
from orchestrator.cosim.results import RunResult
from orchestrator.rover.key_figures import cabin_tilt
from suspension_fmu.active import ActiveLaw, BodyModes, BodyMotion, actuator_commands, integral_rate
from wheel_fmu.suspension import Actuator
from wheel_fmu.unit import WheelInputs, advance, derivative, initial_state, outputs, packed_state, state_fields, wheel_unit_defaults

from .runs import relative_error

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
SIX = BodyModes((2.6, 2.6, 0.0, 0.0, -2.6, -2.6), (1.8, -1.8, 1.8, -1.8, 1.8, -1.8), (37899.0,) * 6, (5027.0,) * 6, 4000.0, 6480.0, 12253.3)


def _still(**changes) -> BodyMotion:
    values = dict(heave_rate=0.0, pitch=0.0, roll=0.0, pitch_rate=0.0, roll_rate=0.0, grade_pitch=0.0, grade_roll=0.0,
                  hub_vz=(0.0,) * 6, vz_unsprung=(0.0,) * 6, compression=(0.0,) * 6)
    values.update(changes)
    return BodyMotion(**values)


# --- the actuator and the laws -----------------------------------------------------


def test_the_actuator_lags_its_command_within_its_limit_and_draws_power():
    a = Actuator(force_max=5000.0, lag=0.02, efficiency=0.5, idle_power=20.0)
    assert a.target(9000.0) == 5000.0 and a.target(-9000.0) == -5000.0
    assert a.after(0.0, 1000.0, 0.02) == pytest.approx(1000.0 * (1.0 - math.exp(-1.0)))
    assert a.mean(0.0, 1000.0, 0.02) == pytest.approx(1000.0 * (1.0 - (1.0 - math.exp(-1.0))))  # 1 - tau/h (1 - e^-h/tau)
    assert a.power(1000.0, 0.1) == pytest.approx(100.0 / 0.5 + 20.0)  # doing work
    assert a.power(1000.0, -0.1) == 20.0  # worked on: nothing recovered
    with pytest.raises(ValueError, match="efficiency"):
        Actuator(5000.0, 0.02, 1.5, 0.0)


def test_the_hub_forces_make_the_modal_force_and_moments_asked():
    u = SIX.distribute(600.0, -3000.0, 1200.0)
    x, y = SIX.x, SIX.y
    assert sum(u) == pytest.approx(600.0)
    assert -sum(xi * ui for xi, ui in zip(x, u)) == pytest.approx(-3000.0)
    assert sum(yi * ui for yi, ui in zip(y, u)) == pytest.approx(1200.0)


def test_the_active_skyhook_pushes_against_the_bodys_motion():
    law = ActiveLaw("active_skyhook", damper_relief=0.0)
    rising = actuator_commands(law, SIX, _still(heave_rate=0.1), (0.0, 0.0))
    k_heave = 6 * 37899.0
    assert sum(rising) == pytest.approx(-2.0 * math.sqrt(k_heave * 4000.0) * 0.1)  # critically damped heave
    assert all(u < 0.0 for u in rising)
    rolling_left_up = actuator_commands(law, SIX, _still(roll_rate=0.1), (0.0, 0.0))
    assert all((u < 0.0) == (y > 0.0) for u, y in zip(rolling_left_up, SIX.y))  # the rising side is pulled down
    relieved = actuator_commands(replace(law, damper_relief=0.8), SIX, _still(hub_vz=(0.1,) * 6), (0.0, 0.0))
    assert relieved[0] == pytest.approx(0.8 * 5027.0 * 0.1)  # takes over 80 % of the damper's pull


def test_the_levelling_drives_the_attitude_against_gravity_and_holds_near_the_travel():
    law = ActiveLaw("levelling", bump_travel=0.4, rebound_travel=0.4, force_max=20000.0)
    on_slope = _still(grade_roll=math.radians(10.0))  # uphill to the left, the body level on the ground
    assert integral_rate(law, on_slope, [0.0] * 6) == pytest.approx((0.0, math.radians(10.0)))
    u = actuator_commands(law, SIX, on_slope, (0.0, 0.1))
    assert all((ui < 0.0) == (y > 0.0) for ui, y in zip(u, SIX.y))  # the uphill side pulled down
    assert integral_rate(law, replace(on_slope, compression=(0.37, 0.0, 0.0, 0.0, 0.0, 0.0)), [0.0] * 6) == (0.0, 0.0)
    assert integral_rate(law, on_slope, [20000.0] + [0.0] * 5) == (0.0, 0.0)
    levelled = replace(on_slope, roll=-math.radians(10.0))
    assert integral_rate(law, levelled, [0.0] * 6)[1] == pytest.approx(0.0, abs=1e-15)


def test_the_cabin_tilt_is_the_angle_to_the_local_vertical():
    ten = math.radians(10.0)
    assert cabin_tilt(np.array([0.0]), np.array([0.0]), np.array([0.0]), np.array([ten]))[0] == pytest.approx(ten)
    assert cabin_tilt(np.array([0.0]), np.array([-ten]), np.array([0.0]), np.array([ten]))[0] == pytest.approx(0.0, abs=1e-12)
    assert cabin_tilt(np.array([-ten]), np.array([0.0]), np.array([ten]), np.array([0.0]))[0] == pytest.approx(0.0, abs=1e-12)


# --- the wheel unit ----------------------------------------------------------------


def test_the_wheel_units_actuator_force_lags_and_its_energy_is_the_power_integral():
    p = replace(wheel_unit_defaults(6), actuator_force_max=3000.0, actuator_lag=0.05, actuator_efficiency=0.8, actuator_idle_power=10.0)
    assert state_fields(p)[-2:] == ("actuator_force", "actuator_energy")
    x = initial_state(p, 0.0)
    u = WheelInputs(actuator_command=5000.0)  # beyond the limit: 3 kN
    for _ in range(40):
        x = advance(p, x, u, 0.005).state
    assert x.actuator_force == pytest.approx(3000.0 * (1.0 - math.exp(-0.2 / 0.05)), rel=1e-9)
    out = outputs(p, x, u)
    assert out.actuator_force == x.actuator_force
    assert out.Fz == pytest.approx(p.sprung_load + p.suspension_stiffness * (x.z_unsprung - u.hub_z)
                                   + p.suspension_damping * x.vz_unsprung + x.actuator_force)
    # the energy: the idle power, and the work done pushing the wheel down (max(u v_ext, 0) / eta), by trapezoids
    assert x.actuator_energy >= 10.0 * 0.2
    rates = derivative(p, x, u)
    assert len(rates) == len(packed_state(p, x)) and rates[-1] == pytest.approx(out.actuator_power)
    without = wheel_unit_defaults(6)
    y = advance(without, initial_state(without, 0.0), u, 0.005).state
    assert (y.actuator_force, y.actuator_energy) == (0.0, 0.0)  # no actuator: the command does nothing


# --- real runs ---------------------------------------------------------------------


def _slope(tmp: Path, name: str, law: str, duration: float = 10.0) -> Path:
    text = (SCENARIOS / "cross_slope_levelling.toml").read_text()
    text = text.replace('law = "levelling"', f'law = "{law}"').replace("duration = 60.0", f"duration = {duration}")
    text = text.replace("start = 30.0", "start = 100.0")  # the cross slope alone
    path = tmp / f"{name}.toml"
    path.write_text(text.replace('name = "cross_slope_levelling"', f'name = "{name}"'))
    return path


@pytest.fixture(scope="module")
def slope_runs(tmp_path_factory, fmu_dir):
    tmp = tmp_path_factory.mktemp("levelling")
    runs = {}
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
        for name, law, extra in (("levelling", "levelling", ()), ("passive", "passive", ()), ("reference", "levelling", ("--reference",))):
            out = tmp / name
            assert main(["run", str(_slope(tmp, name, law)), "--out", str(out), "--no-report", "--quiet", *extra]) == 0
            runs[name] = (RunResult.from_csv(out / "results.csv"), json.loads((out / "summary.json").read_text())["key_figures"])
    return runs


@pytest.mark.slow
def test_levelling_holds_the_cabin_level_on_the_cross_slope_inside_the_travel(slope_runs):
    result, figures = slope_runs["levelling"]
    passive = slope_runs["passive"][1]
    assert figures["cabin_tilt_max_deg"] < 0.5
    assert passive["cabin_tilt_max_deg"] == pytest.approx(10.0, abs=0.5)  # the slope's roll
    travel = 0.6
    assert max(figures[f"bump_used_wheel{i}"] for i in range(1, 7)) < travel
    assert max(figures[f"rebound_used_wheel{i}"] for i in range(1, 7)) < travel
    assert figures["stop_contacts"] == 0
    assert figures["actuator_energy"] > 6 * 20.0 * 10.0  # more than the idle power alone
    assert passive["actuator_energy"] == 0.0
    # the loads even out across the slope as the cabin levels
    assert abs(result["wheel1.wheel_load"][-1] - result["wheel2.wheel_load"][-1]) < 0.02 * result["wheel1.wheel_load"][-1]


@pytest.mark.slow
def test_levelling_co_simulated_agrees_with_the_reference(slope_runs):
    cosim, figures = slope_runs["levelling"]
    ref, ref_figures = slope_runs["reference"]
    for name in ("chassis.X", "chassis.roll", "wheel1.compression", "wheel1.actuator_force", "wheel6.actuator_energy"):
        assert relative_error(cosim, ref, name) < 0.005, name
    assert figures["actuator_energy"] == pytest.approx(ref_figures["actuator_energy"], rel=0.005)


@pytest.mark.parametrize("section, key, expected", [
    ('[suspension]\nlaw = "skyhook"\nsky_damping_ratio = 1.0', "suspension.sky_damping_ratio", "a setting of the active laws"),
    ('[suspension]\nlaw = "levelling"\ndamper_relief = 1.5', "suspension.damper_relief", "<= 1"),
    ('[suspension]\nlaw = "levelling"\n[wheel]\nactuator_efficiency = 1.5', "wheel.actuator_efficiency", "(0, 1]"),
    ('[suspension]\nlaw = "levelling"\n[wheel]\nactuator_lag = 0.0', "wheel.actuator_lag", "positive"),
])
def test_bad_active_settings_get_one_line_naming_the_key(tmp_path, capsys, section, key, expected):
    text = (SCENARIOS / "cross_slope_levelling.toml").read_text()
    head = text[: text.index("\n[suspension]\n") + 1]
    head = "\n".join(line for line in head.splitlines() if not line.startswith(("[wheel]", "travel ="))) + "\n"
    path = tmp_path / "bad.toml"
    path.write_text(head + section + "\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-report"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and expected in err[0] and "bad.toml" in err[0], err


@pytest.mark.slow
def test_active_skyhook_rides_smoother_than_the_semi_active_skyhook(tmp_path, fmu_dir, monkeypatch):
    """rough_ride.toml, 60 s: the seats' W_k-weighted r.m.s. with the active skyhook below the clipped continuous skyhook's."""
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    awz = {}
    for law in ("skyhook_continuous", "active_skyhook"):
        path = tmp_path / f"{law}.toml"
        path.write_text((SCENARIOS / "rough_ride.toml").read_text().replace('law = "passive"', f'law = "{law}"'))
        out = tmp_path / law
        assert main(["run", str(path), "--out", str(out), "--no-report", "--quiet"]) == 0
        awz[law] = json.loads((out / "summary.json").read_text())["key_figures"]["ride_awz_max"]
    assert awz["active_skyhook"] < 0.9 * awz["skyhook_continuous"], awz
