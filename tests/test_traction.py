"""Traction control in the driver unit: the law of driver_fmu.traction, the driver FMU alone, and real
runs of the rover: on the crater field every wheel on the ground stays below the target + 0.05 while
the rover keeps moving (without it the same wheels spin to 0.78), on a hill start the target is the
user's trade, and bad settings get one line naming the key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from driver_fmu.schedule import Schedule, encode_schedules
from driver_fmu.traction import DEFAULT_GAIN, FULL_GAIN_SPIN, FULL_RATE_SPIN, MAX_CUT, TractionControl
from orchestrator.apps.cli import main

from .fmu_driver import Driven

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


# --- the law ---------------------------------------------------------------------


def test_below_the_target_the_command_passes_untouched():
    tc = TractionControl()
    assert tc.torque(300.0, 0.0, 0.19, 5.0) == 300.0
    assert tc.torque(-300.0, 0.0, -0.19, 5.0) == -300.0
    assert tc.advance(0.0, 300.0, 0.1, 5.0, 0.01) == 0.0  # the integral stays at 0


def test_past_the_target_the_cut_is_proportional_and_integral():
    tc = TractionControl(slip_target=0.2, rate=200.0, gain=10.0)
    # 0.05 past the target at full spin: half the command at once
    assert tc.torque(300.0, 0.0, 0.25, FULL_GAIN_SPIN) == pytest.approx(150.0)
    # and the integral grows by rate * excess * step
    assert tc.advance(0.0, 300.0, 0.25, FULL_GAIN_SPIN, 0.01) == pytest.approx(0.1)
    assert tc.torque(300.0, 0.1, 0.25, FULL_GAIN_SPIN) == pytest.approx(120.0)
    # below the target the integral recovers at rate * (slip - target), whatever the spin
    assert tc.advance(0.5, 300.0, 0.0, 0.0, 0.01) == pytest.approx(0.5 - 200.0 * 0.2 * 0.01)


def test_the_slip_counts_in_the_torques_direction():
    tc = TractionControl(gain=10.0)
    assert tc.torque(-300.0, 0.0, -0.25, 5.0) == pytest.approx(-150.0)  # a skid under braking is cut too
    assert tc.torque(-300.0, 0.0, 0.5, 5.0) == -300.0  # a spin the torque does not drive is not
    assert tc.advance(0.3, 0.0, 0.9, 5.0, 0.01) < 0.3  # nothing commanded: the cut recovers


def test_the_cutting_fades_near_rest_and_the_cut_may_reverse_the_torque():
    tc = TractionControl()
    assert tc.torque(300.0, 0.0, 0.9, 0.0) == 300.0  # a held rover's slip ratio of two small speeds lets nothing go
    assert tc.advance(0.0, 300.0, 0.9, 0.0, 0.01) == 0.0
    half = tc.torque(300.0, 0.0, 0.22, 0.5 * FULL_GAIN_SPIN)
    assert half == pytest.approx(300.0 * (1.0 - 0.5 * DEFAULT_GAIN * 0.02))
    assert tc.advance(0.0, 300.0, 0.25, 0.5 * FULL_RATE_SPIN, 0.01) == pytest.approx(0.5 * 200.0 * 0.05 * 0.01)
    assert tc.advance(1.9, 300.0, 0.9, 10.0, 1.0) == MAX_CUT
    assert tc.torque(300.0, MAX_CUT, 0.9, 10.0) == pytest.approx(-300.0)  # at most the command, turned against it


@pytest.mark.parametrize("field, value", [("slip_target", 0.0), ("slip_target", 1.0), ("rate", 0.0), ("gain", -1.0)])
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"^{field}:"):
        TractionControl(**{field: value})


# --- the driver FMU alone ----------------------------------------------------------


def test_the_driver_unit_cuts_a_spinning_wheels_torque_and_gives_it_back(fmu_dir):
    schedule = encode_schedules((Schedule.constant(200.0),) * 4, (Schedule.constant(0.0),) * 4)
    driver = Driven(fmu_dir / "DriverSchedule.fmu", parameters={"schedule": schedule, "traction_control": 1.0})
    driver.set(**{f"wheel{i}.omega": 5.0 for i in range(1, 5)})
    assert driver.get("wheel1.drive_torque", "wheel1.torque") == [200.0, 200.0]
    driver.set(**{"wheel1.slip": 0.25, "wheel2.slip": 0.1})
    first = driver.get("wheel1.drive_torque", "wheel2.drive_torque", "wheel1.torque")
    assert first == pytest.approx([0.0, 200.0, 200.0])  # 0.05 past: the whole command at once (gain 20); the schedule's torque stays
    for _ in range(10):
        driver.step(0.01)
    # the integral grew by 200 * 0.05 * 0.01 a step to 1: with the proportional 1, the torque is turned against the command
    assert driver.get("wheel1.drive_torque") == pytest.approx([-200.0])
    driver.set(**{"wheel1.slip": 0.0})
    assert driver.get("wheel1.drive_torque") == pytest.approx([0.0], abs=1e-9)
    for _ in range(3):  # recovering at rate * target = 40 per s
        driver.step(0.01)
        driver.step(0.01)
    assert driver.get("wheel1.drive_torque")[0] == pytest.approx(200.0)
    driver.fmu.terminate()
    driver.fmu.freeInstance()


def test_without_traction_control_the_slip_changes_nothing(fmu_dir):
    schedule = encode_schedules((Schedule.constant(200.0),) * 4, (Schedule.constant(0.0),) * 4)
    driver = Driven(fmu_dir / "DriverSchedule.fmu", parameters={"schedule": schedule})
    driver.set(**{"wheel1.slip": 0.9, "wheel1.omega": 5.0})
    driver.step(0.01)
    assert driver.get("wheel1.drive_torque") == [200.0]
    driver.fmu.terminate()
    driver.fmu.freeInstance()


# --- real runs ----------------------------------------------------------------------


def _crater_field(tmp: Path, name: str, extra: str) -> Path:
    text = (SCENARIOS / "crater_field.toml").read_text().replace("duration = 60.0", "duration = 16.0")
    path = tmp / f"{name}.toml"
    path.write_text(text + extra)
    return path


def _wheel_arrays(out: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    n = sum(1 for c in rows.dtype.names if c.startswith("wheel") and c.endswith("slip") and "_" not in c)
    slip = np.array([rows[f"wheel{i}slip"] for i in range(1, n + 1)])
    load = np.array([rows[f"wheel{i}wheel_load"] for i in range(1, n + 1)])
    return slip, load, rows["chassisvx"]


@pytest.fixture(scope="module")
def crater_runs(tmp_path_factory, fmu_dir) -> dict[str, Path]:
    """16 s of the crater field at 8 km/h with the default drivetrain, with and without traction control."""
    tmp = tmp_path_factory.mktemp("traction")
    outs = {}
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
        drivetrain = "\n[drivetrain.battery]\ninitial_soc = 0.8\n"
        for name, extra in (("off", drivetrain), ("on", drivetrain + "\n[driver]\ntraction_control = true\n")):
            outs[name] = tmp / name
            assert main(["run", str(_crater_field(tmp, name, extra)), "--out", str(outs[name]), "--no-report"]) == 0
    return outs


@pytest.mark.slow
def test_on_the_crater_field_every_wheel_on_the_ground_stays_below_the_target(crater_runs):
    slip, load, vx = _wheel_arrays(crater_runs["on"])
    on_ground = load > 0.0
    assert on_ground.mean() > 0.8
    assert np.max(np.abs(slip[on_ground])) <= 0.2 + 0.05
    assert np.mean(vx[len(vx) // 4:]) > 1.6  # it keeps moving, below the 2.22 m/s asked (it gives up the slip it needed)
    assert np.min(vx) > 1.0


@pytest.mark.slow
def test_without_traction_control_the_same_wheels_spin_far_past_it(crater_runs):
    slip, load, _ = _wheel_arrays(crater_runs["off"])
    assert np.max(slip[load > 0.0]) > 0.6  # 0.78


@pytest.mark.slow
def test_a_drivetrain_run_draws_the_battery_the_motors_and_the_power_on_the_map(crater_runs):
    figures = crater_runs["on"] / "figures"
    for name in ("battery.png", "motor_power.png", "power_map.png"):
        assert (figures / name).stat().st_size > 10_000, name


def _hill_start(tmp: Path, name: str, duration: float, driver: str) -> Path:
    text = (SCENARIOS / "hill_start.toml").read_text().replace("duration = 20.0", f"duration = {duration}")
    path = tmp / f"{name}.toml"
    path.write_text(text + "\n[driver]\n" + driver)
    return path


@pytest.mark.slow
def test_the_target_is_the_users_trade_on_a_hill_start(tmp_path, fmu_dir, monkeypatch):
    """On 6 deg the wheels need s = 0.27-0.36 to climb steadily (static --grade), and without the control the
    front wheels spin to 0.93 while the rover starts: a target of 0.4 holds every wheel there and the rover
    starts more slowly; one of 0.2 holds the slip there and the rover creeps, never sliding back."""
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    results = {}
    for target, duration in ((0.4, 12.0), (0.2, 8.0)):
        out = tmp_path / f"t{target}"
        scenario = _hill_start(tmp_path, f"t{target}", duration, f"traction_control = true\nslip_target = {target}\n")
        assert main(["run", str(scenario), "--out", str(out), "--no-report"]) == 0
        rows = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
        slips = np.array([rows[f"wheel{i}slip"] for i in range(1, 7)])
        results[target] = (rows["chassisvx"], rows["chassisX"], slips, rows["time"])
    vx, _, slips, t = results[0.4]
    assert slips.max() <= 0.4 + 0.05
    assert slips[:, t > 5.0].max() <= 0.4 + 0.005
    assert np.all(np.diff(vx[t > 2.0]) > -1e-4)  # it gathers speed throughout
    assert vx[-1] > 0.6
    vx, x, slips, t = results[0.2]
    assert slips[:, t > 6.0].max() == pytest.approx(0.2, abs=0.005)
    assert slips.max() <= 0.2 + 0.05
    assert 0.0 < vx[-1] < 0.05
    assert x.min() > -1e-3


@pytest.mark.parametrize("extra, key", [
    ("slip_target = 0.3\n", "driver.slip_target"),
    ("traction_control = true\nslip_target = 1.5\n", "driver.slip_target"),
    ("traction_control = true\ntraction_control_rate = -1.0\n", "driver.traction_control_rate"),
    ("traction_control = 1\n", "driver.traction_control"),
])
def test_bad_traction_settings_get_one_line_naming_the_key(tmp_path, capsys, extra, key):
    scenario = _crater_field(tmp_path, "bad", "\n[driver]\n" + extra)
    assert main(["run", str(scenario), "--out", str(tmp_path / "out"), "--no-report"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0], err

