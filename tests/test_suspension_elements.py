"""Suspension elements (model §14): spring and damper tables, bump and rebound stops.

The tables' law and its checks; the wheel unit with tables equal to its linear elements (the same
motion, to 1e-12) and with a stop (its static compression the closed-form root); the FMU's
parameters; and real runs: the co-simulated rover with tables equal to the linear elements equal
to the default run, the 0.15 m step at 10 km/h with 2 cm of travel hitting the stops (bounded
force, within 0.5 % of range of the monolithic reference), bad tables named in one line."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from orchestrator.apps.cli import main
from orchestrator.cosim.results import RunResult
from wheel_fmu.ports import parameter_values, params_from_values
from wheel_fmu.suspension import ForceTable, Stops
from wheel_fmu.unit import WheelInputs, advance, has_suspension_elements, initial_state, outputs, wheel_unit_defaults

from .runs import relative_error

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


# --- the elements' laws ------------------------------------------------------------


def test_a_table_interpolates_between_its_points_and_extends_its_end_segments():
    table = ForceTable.of([(-0.1, -500.0), (0.0, 0.0), (0.05, 2000.0), (0.1, 6000.0)])
    assert table.value(0.025) == pytest.approx(1000.0)
    assert table.value(-0.05) == pytest.approx(-250.0)
    assert table.value(0.2) == pytest.approx(14000.0)  # the last segment's 80 kN/m, extended
    assert table.value(-0.3) == pytest.approx(-1500.0)
    assert table.line(table.segment(0.07)) == pytest.approx((80000.0, -2000.0))


@pytest.mark.parametrize("points, expected", [
    ([(0.0, 0.0)], "2 to 16 points"),
    ([(-0.1, -1.0), (0.1, 1.0)] * 9, "2 to 16 points"),
    ([(0.0, 0.0), (0.1, 100.0), (0.1, 200.0)], "strictly increasing"),
    ([(0.0, 0.0), (0.1, 100.0), (0.2, 50.0)], "non-decreasing"),
    ([(-0.1, 0.0), (0.1, 100.0)], "pass through (0, 0)"),
])
def test_a_bad_table_is_refused_with_the_reason(points, expected):
    with pytest.raises(ValueError, match=expected.replace("(", r"\(").replace(")", r"\)")):
        ForceTable.of(points)


def test_the_stops_push_back_by_the_square_of_the_penetration():
    stops = Stops(0.05, 0.1, 1e7)
    assert stops.force(0.04) == 0.0 and stops.force(-0.09) == 0.0
    assert stops.force(0.07) == pytest.approx(1e7 * 0.02**2)
    assert stops.force(-0.13) == pytest.approx(-1e7 * 0.03**2)
    assert stops.slope(0.07) == pytest.approx(2e7 * 0.02)
    with pytest.raises(ValueError, match="travel > 0"):
        Stops(0.0, 0.1, 1e7)


# --- the wheel unit ----------------------------------------------------------------


def _drive(params, steps: int = 600, h: float = 0.005):
    """The unit rolling over a square wave of terrain (lifting off at its edges) with the hub moving in steps:
    the state and outputs at the end, and the smallest wheel load on the way."""
    x = initial_state(params, 1.0)
    u = WheelInputs(hub_vx=0.5, torque=200.0)
    lightest = math.inf
    for i in range(steps):
        u = u._replace(terrain_z=0.06 * ((i // 50) % 2), hub_z=0.01 * ((i // 30) % 3 - 1), hub_vz=0.1 * ((i // 20) % 2))
        x = advance(params, x, u, h).state
        lightest = min(lightest, outputs(params, x, u).wheel_load)
    return x, outputs(params, x, u), lightest


def test_tables_equal_to_the_linear_elements_move_the_wheel_the_same():
    linear = wheel_unit_defaults(6)
    k, c = linear.suspension_stiffness, linear.suspension_damping
    tabled = replace(linear, spring_table=((-0.2, -0.2 * k), (0.0, 0.0), (0.3, 0.3 * k)),
                     damper_table=((-1.0, -c), (0.0, 0.0), (0.5, 0.5 * c), (2.0, 2.0 * c)))
    assert has_suspension_elements(tabled) and not has_suspension_elements(linear)
    x_lin, out_lin, lightest = _drive(linear)
    x_tab, out_tab, _ = _drive(tabled)
    assert lightest == 0.0  # it lifts off on the way
    for a, b in zip(x_lin, x_tab):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-15)
    for name in ("Fz", "wheel_load", "Fx", "compression"):
        assert getattr(out_tab, name) == pytest.approx(getattr(out_lin, name), rel=1e-12, abs=1e-9)


def test_a_progressive_spring_and_an_asymmetric_damper_act_as_their_tables():
    p = replace(wheel_unit_defaults(6), spring_table=((-0.1, -2000.0), (0.0, 0.0), (0.05, 2000.0), (0.1, 8000.0)),
                damper_table=((-1.0, -9000.0), (0.0, 0.0), (1.0, 3000.0)))
    u = WheelInputs(hub_z=-0.07, hub_vz=-0.5)
    out = outputs(p, initial_state(p, 0.0)._replace(vz_unsprung=0.2), u)
    # compression 0.07 m on the 120 kN/m segment, compression rate 0.7 m/s in bound at 3 kN s/m
    assert out.Fz == pytest.approx(p.sprung_load + 2000.0 + 120000.0 * 0.02 + 3000.0 * 0.7)
    assert out.compression == pytest.approx(0.07) and out.stop_force == 0.0


def test_a_stop_holds_the_static_compression_at_its_closed_form_root():
    """Under a hub pushed 10 cm down, the wheel settles where W(z) = W_s0 + k_s x + k_stop (x - t)^2 and
    m_u g = W - F_s: the closed-form root of that quadratic."""
    travel = 0.02
    p = replace(wheel_unit_defaults(6), bump_travel=travel)
    k_s, k_t, k_stop = p.suspension_stiffness, p.radial_stiffness, p.stop_stiffness
    hub = -0.1
    x = initial_state(p, 0.0)
    u = WheelInputs(hub_z=hub)
    for _ in range(4000):
        x = advance(p, x, u, 0.005).state
    # at rest: 0 = k_t z + k_s (z - hub) + k_stop y^2 with y = z - hub - t the penetration, so
    # k_stop y^2 + (k_t + k_s) y + k_t (hub + t) + k_s t = 0
    q = k_t * (hub + travel) + k_s * travel
    y = (-(k_t + k_s) + math.sqrt((k_t + k_s) ** 2 - 4.0 * k_stop * q)) / (2.0 * k_stop)
    z_eq = y + hub + travel
    assert x.z_unsprung == pytest.approx(z_eq, rel=1e-9)
    out = outputs(p, x, u)
    assert out.stop_force == pytest.approx(k_stop * y**2, rel=1e-6) and y > 0.0


def test_the_fmu_parameters_carry_the_tables_and_the_travel():
    p = replace(wheel_unit_defaults(6), spring_table=((-0.1, -3000.0), (0.0, 0.0), (0.1, 5000.0)),
                damper_table=((-0.5, -4000.0), (0.0, 0.0), (0.5, 1500.0)), bump_travel=0.08, rebound_travel=0.12, stop_stiffness=2e6)
    values = parameter_values(p)
    assert values["spring_points"] == 3 and values["spring.deflection[3]"] == 0.1 and values["damper.force[1]"] == -4000.0
    from wheel_fmu.ports import PORTS
    full = {port.name: port.start for port in PORTS if port.causality == "parameter"}
    full.update(values)
    again = params_from_values(full)
    assert (again.spring_table, again.damper_table) == (p.spring_table, p.damper_table)
    assert (again.bump_travel, again.rebound_travel, again.stop_stiffness) == (0.08, 0.12, 2e6)
    # the defaults are not set at all: a third-party unit need not know the parameters
    assert not {"spring_points", "damper_points", "bump_travel", "rebound_travel", "stop_stiffness"} & set(parameter_values(wheel_unit_defaults(6)))


# --- real runs ---------------------------------------------------------------------


def _step_scenario(tmp: Path, name: str, wheel: str, duration: float = 9.0) -> Path:
    path = tmp / f"{name}.toml"
    path.write_text(f"""
name = "{name}"
description = "6 wheels at 10 km/h over the 0.15 m step"
[vehicle]
wheels = 6
drive = "AWD"
steering = "none"
initial_speed_kmh = 10.0
[wheel]
{wheel}
[run]
duration = {duration}
step = 0.005
output_interval = 0.01
[[terrain.step]]
position = 10.0
height = 0.15
[inputs.speed]
times = [0.0]
values_kmh = [10.0]
""")
    return path


def _run(tmp: Path, scenario: Path, *extra: str) -> tuple[Path, dict]:
    import json
    out = tmp / scenario.stem / ("ref" if "--reference" in extra else "cosim")
    assert main(["run", str(scenario), "--out", str(out), "--no-report", "--quiet", *extra]) == 0
    return out, json.loads((out / "summary.json").read_text())["key_figures"]


def test_tables_equal_to_the_linear_ones_run_the_rover_as_the_default(tmp_path, fmu_dir, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    from wheel_fmu.unit import wheel_unit_defaults as defaults
    p = defaults(6)
    k, c = p.suspension_stiffness, p.suspension_damping
    tables = (f"spring_table = [[-0.3, {-0.3 * k!r}], [0.0, 0.0], [0.3, {0.3 * k!r}]]\n"
              f"damper_table = [[-2.0, {-2.0 * c!r}], [0.0, 0.0], [2.0, {2.0 * c!r}]]")
    plain, _ = _run(tmp_path, _step_scenario(tmp_path, "plain", ""))
    tabled, _ = _run(tmp_path, _step_scenario(tmp_path, "tabled", tables))
    a, b = RunResult.from_csv(plain / "results.csv"), RunResult.from_csv(tabled / "results.csv")
    assert "wheel1.compression" in b.signals and "wheel1.compression" not in a.signals
    for name in a.signals:
        scale = max(float(np.abs(a[name]).max()), 1e-3)
        assert np.abs(a[name] - b[name]).max() <= 1e-12 * scale, name


@pytest.fixture(scope="module")
def stop_runs(tmp_path_factory, fmu_dir):
    tmp = tmp_path_factory.mktemp("stops")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
        scenario = _step_scenario(tmp, "stops", "travel = 0.02")
        return _run(tmp, scenario), _run(tmp, scenario, "--reference")


def test_the_step_with_short_travel_hits_the_stops_with_a_bounded_force(stop_runs):
    (_, figures), _ = stop_runs
    assert figures["stop_contacts"] >= 2  # the middle wheels at least, both sides
    static_load = wheel_unit_defaults(6).static_wheel_load
    assert 0.0 < figures["peak_stop_force"] < 2.0 * static_load
    assert max(figures[f"bump_used_wheel{i}"] for i in range(1, 7)) > 0.02
    assert math.isfinite(figures["peak_seat_jerk"])


def test_the_stops_co_simulated_agree_with_the_reference(stop_runs):
    (cosim_dir, figures), (ref_dir, ref_figures) = stop_runs
    cosim, ref = RunResult.from_csv(cosim_dir / "results.csv"), RunResult.from_csv(ref_dir / "results.csv")
    for name in ("chassis.X", "chassis.z", "chassis.pitch", "wheel3.compression", "wheel3.wheel_load"):
        assert relative_error(cosim, ref, name) < 0.005, name
    # the forces' spikes at the step follow the held hub height over a 5 ms step: 1.3 % of range without the
    # stops as well (measured: wheel 3's Fz 1.30 % without, 1.47 % with; its stop force 0.75 %)
    for name in ("wheel3.Fz", "wheel3.stop_force"):
        assert relative_error(cosim, ref, name) < 0.02, name
    assert figures["peak_stop_force"] == pytest.approx(ref_figures["peak_stop_force"], rel=0.02)
    assert figures["stop_contacts"] == ref_figures["stop_contacts"]


@pytest.mark.parametrize("line, key, expected", [
    ("spring_table = [[0.0, 0.0], [0.1, 500.0], [0.05, 900.0]]", "wheel.spring_table", "strictly increasing"),
    ("damper_table = [[-0.5, 100.0], [0.0, 0.0], [0.5, 900.0]]", "wheel.damper_table", "non-decreasing"),
    ("spring_table = [[0.0, 0.0]]", "wheel.spring_table", "2 to 16"),
    ("spring_table = [[-0.1, 0.0], [0.1, 900.0]]", "wheel.spring_table", "(0, 0)"),
    ("travel = 0.0", "wheel.travel", "travel > 0"),
    ("travel = [0.05, -0.1]", "wheel.travel", "travel > 0"),
    ("travel = [0.05, 0.1, 0.2]", "wheel.travel", "2 numbers"),
    ("stop_stiffness = -1.0", "wheel.stop_stiffness", ">= 0"),
])
def test_bad_elements_get_one_line_naming_the_key(tmp_path, capsys, line, key, expected):
    scenario = _step_scenario(tmp_path, "bad", line)
    assert main(["run", str(scenario), "--out", str(tmp_path / "out"), "--no-report"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and expected in err[0] and "bad.toml" in err[0], err
