"""Semi-active suspension and crew ride (model §9): the damping laws by hand, the ISO 2631-1
weightings against the standard's table, a quarter car through the engine against the analytic
transmissibility, the passive controller against no controller, and the seats' kinematics."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from chassis_fmu.dynamics import BodyAcceleration, ChassisState, point_acceleration
from orchestrator.apps.cli import main
from orchestrator.apps.runner import run_scenario
from orchestrator.apps.scenario import load_scenario
from orchestrator.cosim import Connection, Manipulator, System, Unit, simulate
from orchestrator.cosim.results import RunResult
from orchestrator.rover.ride import W_D, W_K, weighting_gain, weighting_sos
from suspension_fmu.laws import DampingLaw, damping_command
from wheel_fmu.unit import wheel_unit_defaults

from .third_party.toy_units import build_toy_units

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
LAW = {"c_min": 1000.0, "c_max": 10000.0, "c_sky": 8000.0, "c_ground": 6000.0, "alpha": 0.25}


@pytest.mark.parametrize("law, v_body, v_wheel, expected", [
    ("passive", 0.3, -0.1, 5027.0),
    # on-off skyhook: v_b v_rel = 0.3 * 0.4 > 0: c_max; body moving down while the gap opens: c_min
    ("skyhook", 0.3, -0.1, 10000.0), ("skyhook", -0.1, -0.3, 1000.0),
    # clipped skyhook: c_sky v_b / v_rel = 8000 * 0.1 / 0.4 = 2000; 8000 * 0.3 / 0.4 = 6000; * 0.3 / 0.2 = 12000 -> c_max
    ("skyhook_continuous", 0.1, -0.3, 2000.0), ("skyhook_continuous", 0.3, -0.1, 6000.0), ("skyhook_continuous", 0.3, 0.1, 10000.0),
    ("skyhook_continuous", 0.05, 0.45, 1000.0),  # v_b v_rel < 0: c_min
    # groundhook: -v_w v_rel = 0.1 * 0.4 > 0: c_max; -0.3 * 0.2 < 0: c_min
    ("groundhook", 0.3, -0.1, 10000.0), ("groundhook", 0.5, 0.3, 1000.0),
    # hybrid: (0.25 * 8000 * 0.3 + 0.75 * 6000 * 0.1) / 0.4 = (600 + 450) / 0.4 = 2625
    ("hybrid", 0.3, -0.1, 2625.0),
    # hybrid with the ground term infeasible (-v_w v_rel < 0): 0.25 * 8000 * 0.5 / 0.2 = 5000
    ("hybrid", 0.5, 0.3, 5000.0),
    ("skyhook", 0.2, 0.2, 1000.0),  # no relative motion: c_min
])
def test_each_law_against_a_hand_calculation(law, v_body, v_wheel, expected):
    assert damping_command(DampingLaw(law, **LAW), 5027.0, v_body, v_wheel) == pytest.approx(expected)


def test_bad_law_settings_are_refused():
    with pytest.raises(ValueError, match="one of"):
        DampingLaw("magic")
    with pytest.raises(ValueError, match="c_min <= c_max"):
        DampingLaw("skyhook", c_min=5.0, c_max=1.0)
    with pytest.raises(ValueError, match="alpha"):
        DampingLaw("hybrid", c_min=0.0, c_max=1.0, alpha=1.5)


# ISO 2631-1:1997 Table 3, weighting factors x 1000 at the one-third-octave centre frequencies
ISO_TABLE = {
    0.5: (418, 853), 0.63: (459, 944), 0.8: (477, 992), 1.0: (482, 1011), 1.25: (484, 1008), 1.6: (494, 968), 2.0: (531, 890),
    2.5: (631, 776), 3.15: (804, 642), 4.0: (967, 512), 5.0: (1039, 409), 6.3: (1054, 323), 8.0: (1036, 253), 10.0: (988, 202),
    12.5: (902, 161), 16.0: (768, 125), 20.0: (636, 100), 25.0: (513, 80.0), 31.5: (405, 63.2), 40.0: (314, 49.4),
    50.0: (246, 38.8), 63.0: (186, 29.5), 80.0: (132, 21.1),
}


def test_weightings_match_the_standard_table_within_half_a_decibel():
    frequencies = np.array(list(ISO_TABLE))
    for column, weighting in ((0, W_K), (1, W_D)):
        table = np.array([v[column] for v in ISO_TABLE.values()]) / 1000.0
        error_db = 20.0 * np.log10(weighting_gain(weighting, frequencies) / table)
        assert np.max(np.abs(error_db)) < 0.5, dict(zip(frequencies, error_db))


@pytest.mark.parametrize("rate", [200.0, 1000.0])
def test_digital_weightings_follow_the_analog_ones_below_20_hz(rate):
    frequencies = np.array([f for f in ISO_TABLE if f <= 20.0])
    for weighting in (W_K, W_D):
        _, h = signal.sosfreqz(weighting_sos(weighting, rate), worN=frequencies, fs=rate)
        assert np.max(np.abs(20.0 * np.log10(np.abs(h) / weighting_gain(weighting, frequencies)))) < 0.3


class _Road(Manipulator):
    """A sinusoidal road under one wheel: overrides its terrain height at every communication point
    with the value at the middle of the coming step."""

    def __init__(self, unit: str, amplitude: float, frequency: float, step: float) -> None:
        self.unit, self.amplitude, self.omega, self.step = unit, amplitude, 2.0 * math.pi * frequency, step

    def apply(self, execution, t: float) -> None:
        execution.override_input(self.unit, "terrain_z", self.amplitude * math.sin(self.omega * (t + 0.5 * self.step)))


def _transmissibility(p, frequency: float) -> float:
    """|z_body / z_road| of the linear quarter car: m_s, k_s, c_s, m_u, tyre k_t."""
    w = 2.0 * math.pi * frequency
    m_s = p.sprung_load / p.gravity
    k = p.suspension_stiffness + 1j * w * p.suspension_damping
    return abs(p.radial_stiffness * k / ((-p.unsprung_mass * w * w + k + p.radial_stiffness) * (-m_s * w * w + k) - k * k))


@pytest.fixture(scope="module")
def mass_fmu(tmp_path_factory):
    return build_toy_units(tmp_path_factory.mktemp("toy"))[0]


@pytest.mark.parametrize("frequency", [0.8, 1.2, 3.0])
def test_quarter_car_through_the_engine_matches_the_analytic_transmissibility(frequency, mass_fmu, fmu_dir):
    p = wheel_unit_defaults(6)
    m_s = p.sprung_load / p.gravity
    step, stop, amplitude = 0.001, 8.0, 0.01
    units = [Unit("wheel", fmu_dir / "WheelSuspension.fmu", {}), Unit("body", mass_fmu, {"m": m_s, "k0": 0.0})]
    connections = [
        # the suspension force holds the body's weight at rest: the mass unit gets the rest
        Connection(("wheel", "Fz"), ("body", "F"), 1.0, -p.sprung_load),
        Connection(("body", "x"), ("wheel", "hub_z")), Connection(("body", "v"), ("wheel", "hub_vz")),
    ]
    result = simulate(System(units, connections), stop_time=stop, step_size=step, manipulators=[_Road("wheel", amplitude, frequency, step)])
    t, z = result.time, result["body.x"]
    late = t >= stop - math.floor(4.0 * frequency) / frequency  # whole periods of the last 4 s, the start-up died away
    w = 2.0 * math.pi * frequency
    design = np.column_stack([np.sin(w * t[late]), np.cos(w * t[late]), np.ones(int(late.sum()))])
    a, b, _ = np.linalg.lstsq(design, z[late], rcond=None)[0]
    assert math.hypot(a, b) / amplitude == pytest.approx(_transmissibility(p, frequency), rel=0.01)


def test_passive_controller_gives_the_run_without_it(fmu_dir, tmp_path):
    scenario = dataclasses.replace(load_scenario(SCENARIOS / "rough_ride.toml"), duration=4.0)
    runs = {}
    for label, suspension in (("controller", {"law": "passive"}), ("none", None)):
        out = tmp_path / label
        outcome = run_scenario(dataclasses.replace(scenario, suspension=suspension), out, fmu_dir=fmu_dir, progress=False, figures="none",
                               log=lambda *a: None)
        assert outcome.status == "ok", outcome.reason
        runs[label] = RunResult.from_file(out / "results.csv")
    with_controller, without = runs["controller"], runs["none"]
    for name in without.names():
        expected = without[name]
        scale = max(float(np.ptp(expected)), 1e-300)
        assert float(np.max(np.abs(with_controller[name] - expected))) <= 1e-12 * scale, name
    assert set(with_controller.names()) - set(without.names()) == {f"wheel{i}.damping" for i in range(1, 7)}


def test_seat_acceleration_is_the_second_derivative_of_its_motion(fmu_dir, tmp_path):
    """On the rough ride the recorded seat accelerations are the second differences of the seat
    point's recorded motion (z - x theta + y phi vertically), to the differencing error."""
    scenario = dataclasses.replace(load_scenario(SCENARIOS / "rough_ride.toml"), duration=6.0, suspension=None)
    out = tmp_path / "run"
    assert run_scenario(scenario, out, fmu_dir=fmu_dir, progress=False, figures="none", log=lambda *a: None).status == "ok"
    r = RunResult.from_file(out / "results.csv")
    x, y, _ = scenario.seats[0]
    height = r["chassis.z"] - x * r["chassis.pitch"] + y * r["chassis.roll"]
    h = float(r.time[1] - r.time[0])
    second = (height[2:] - 2.0 * height[1:-1] + height[:-2]) / (h * h)
    recorded = r["chassis.seat1.az"][1:-1]
    assert np.max(np.abs(second - recorded)) < 0.05 * np.max(np.abs(recorded))


def test_point_acceleration_by_hand():
    a = BodyAcceleration(ax=0.1, ay=-0.2, az=0.3, yaw=0.05, pitch=0.4, roll=-0.6)
    state = ChassisState(yaw_rate=0.2)
    ax, ay, az = point_acceleration(a, state, (1.5, 0.5, 0.5))
    assert ax == pytest.approx(0.1 + 0.5 * 0.4 - 0.05 * 0.5 - 0.04 * 1.5)
    assert ay == pytest.approx(-0.2 + 0.5 * 0.6 + 0.05 * 1.5 - 0.04 * 0.5)
    assert az == pytest.approx(0.3 - 1.5 * 0.4 + 0.5 * -0.6)


@pytest.mark.parametrize("section, key, expected", [
    ("[suspension]\nlaw = 'magic'\n", "suspension.law", "one of"),
    ("[suspension]\nc_max = 100.0\n", "suspension.law", "missing"),
    ("[suspension]\nlaw = 'skyhook'\nc_min = 500.0\nc_max = 100.0\n", "suspension", "c_min <= c_max"),
    ("[suspension]\nlaw = 'hybrid'\nalpha = 2.0\n", "suspension.alpha", "<= 1"),
    ("[ride]\nseats = [[1.0, 2.0]]\n", "ride.seats[0]", "[x, y, z]"),
])
def test_bad_suspension_input(section, key, expected, tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text("[vehicle]\nwheels = 6\n[run]\nduration = 1.0\n" + section)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err and key in err and expected in err, err


def test_suspension_controller_passes_the_compliance_checks(fmu_dir):
    from orchestrator.tools.compliance import FAIL, check_fmu

    checks = check_fmu(fmu_dir / "SuspensionController.fmu")
    assert not [c for c in checks if c.status == FAIL], checks
    assert any(c.name == "port contract" and "suspension" in c.reason for c in checks)
