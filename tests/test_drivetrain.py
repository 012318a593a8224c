"""The drivetrain (model §13): the motor's envelope and losses, the battery's current, limits and torque
scale, and real runs of the Motor and Battery FMUs in the rover: the energy balance, the steady climb
against ``static --grade``, the envelope's speed, an empty battery, a failed motor, bad input."""

from __future__ import annotations

import csv
import json
import math
import random
from pathlib import Path

import numpy as np
import pytest

from drivetrain_fmu.battery import Battery, bus_step, torque_scale
from drivetrain_fmu.motor import Motor, PowerDemand, demand
from orchestrator.apps.cli import main
from orchestrator.apps.scenario import load_scenario
from orchestrator.rover.static import motor_climb, steady_climb, top_speed
from orchestrator.rover.vehicle import Rover

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


# --- the motor -----------------------------------------------------------------


def test_the_envelope_is_torque_then_power_then_nothing():
    m = Motor(max_torque=30.0, max_power=5000.0, max_speed=320.0)
    assert m.base_speed == pytest.approx(5000.0 / 30.0)
    assert m.torque_limit(0.0) == m.torque_limit(-100.0) == 30.0
    assert m.torque_limit(m.base_speed) == pytest.approx(30.0)
    assert m.torque_limit(m.base_speed * (1 + 1e-9)) == pytest.approx(30.0, rel=1e-8)  # continuous at the base speed
    assert m.torque_limit(250.0) == pytest.approx(20.0)
    assert m.torque_limit(-250.0) == pytest.approx(20.0)
    assert m.torque_limit(320.0) == pytest.approx(5000.0 / 320.0)
    assert m.torque_limit(320.1) == 0.0
    # a wheel command through the gear, clipped on both sides
    assert m.shaft_torque(400.0, 1.0) == pytest.approx(20.0)
    assert m.shaft_torque(900.0, 1.0) == 30.0
    assert m.shaft_torque(-900.0, 1.0) == -30.0
    assert m.shaft_torque(900.0, 250.0 / m.gear_ratio) == pytest.approx(20.0)


def test_the_electrical_power_is_the_shaft_power_plus_losses_and_regenerates_when_braking():
    m = Motor(winding_resistance=0.1, torque_constant=0.5, friction_loss=0.6)
    assert m.electrical_power(10.0, 100.0) == pytest.approx(1000.0 + 0.1 * 400.0 + 60.0)
    assert m.electrical_power(-10.0, 100.0) == pytest.approx(-1000.0 + 40.0 + 60.0)
    assert m.electrical_power(-10.0, 100.0) < 0.0  # regeneration
    assert m.electrical_power(0.0, -50.0) == pytest.approx(30.0)  # idle losses whatever the direction
    need = demand(m, 300.0, 5.0)
    assert need.at(1.0) == pytest.approx(m.electrical_power(15.0, 100.0))
    assert need.at(0.5) == pytest.approx(m.electrical_power(7.5, 100.0))


def test_bad_motor_values_are_named():
    assert Motor().problems() == []
    assert any(p.startswith("gear_ratio:") for p in Motor(gear_ratio=-2.0).problems())
    assert any(p.startswith("max_power:") and "exceeds" in p for p in Motor(max_torque=10.0, max_power=5000.0, max_speed=100.0).problems())
    assert any(p.startswith("winding_resistance:") for p in Motor(winding_resistance=-1.0).problems())


# --- the battery ---------------------------------------------------------------


def test_the_current_is_the_smaller_root_of_the_terminal_power():
    b = Battery(internal_resistance=0.05)
    for power in (-20000.0, -1.0, 0.0, 1.0, 5000.0, 60000.0):
        for soc in (0.05, 0.5, 1.0):
            current = b.current(power, soc)
            v = b.open_circuit_voltage(soc)
            assert (v - b.internal_resistance * current) * current == pytest.approx(power, abs=1e-9 * max(1.0, abs(power)))
            assert current < v / (2 * b.internal_resistance)  # the smaller root: the voltage stays above V_oc / 2
    with pytest.raises(ValueError, match="cannot deliver"):
        b.current(1e7, 0.5)
    assert Battery(internal_resistance=0.0).current(3000.0, 1.0) == pytest.approx(3000.0 / 336.0)


def test_the_torque_scale_makes_the_bus_fit_the_limit_exactly():
    rng = random.Random(3)
    for _ in range(200):
        demands = [PowerDemand(rng.uniform(-2e3, 2e4), rng.uniform(0.0, 3e3), rng.uniform(0.0, 300.0)) for _ in range(rng.randint(1, 8))]
        hotel = rng.uniform(0.0, 3e3)
        limit = rng.uniform(5e3, 8e4)
        s = torque_scale(demands, hotel, limit)
        total = sum(d.at(s) for d in demands) + hotel
        full = sum(d.at(1.0) for d in demands) + hotel
        idle = sum(d.at(0.0) for d in demands) + hotel
        if full <= limit:
            assert s == 1.0
        elif idle >= limit:
            assert s == 0.0
        else:
            assert 0.0 < s < 1.0
            assert total == pytest.approx(limit, rel=1e-9)


def test_the_bus_brakes_what_the_battery_cannot_take_and_the_cells_balance():
    b = Battery(max_charge_power=2000.0, hotel_load=500.0)
    step = bus_step(b, -6000.0, 0.5, 0.01)  # 5.5 kW back on the bus, 2 kW taken
    assert step.terminal_power == -2000.0
    assert step.brake_power == pytest.approx(3500.0)
    assert step.cell_power == pytest.approx(step.terminal_power + step.resistive_loss, abs=1e-12)
    assert step.soc > 0.5
    drive = bus_step(b, 10000.0, 0.5, 1.0)
    assert drive.brake_power == 0.0
    assert drive.soc == pytest.approx(0.5 - drive.current / b.capacity)


def test_the_energy_left_is_the_integral_of_the_open_circuit_voltage():
    b = Battery()
    soc = np.linspace(0.0, 0.7, 20001)
    numeric = b.capacity * np.trapezoid(b.open_circuit_voltage(soc), soc)
    assert b.energy_left(0.7) == pytest.approx(numeric, rel=1e-9)
    assert any(p.startswith("initial_soc:") for p in Battery(initial_soc=0.0).problems())


# --- real runs of the FMUs -----------------------------------------------------


def _climb(tmp_path: Path, name: str, duration: float, extra: str) -> Path:
    text = (SCENARIOS / "grade_climb.toml").read_text().replace("duration = 60.0", f"duration = {duration}")
    path = tmp_path / f"{name}.toml"
    path.write_text(text + "\n" + extra)
    return path


def _run(scenario: Path, out: Path, *more: str) -> tuple[int, dict, list[dict[str, str]]]:
    code = main(["run", str(scenario), "--out", str(out), "--no-report", *more])
    summary = json.loads((out / "summary.json").read_text())
    with (out / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    return code, summary, rows


@pytest.fixture(scope="module")
def climb(tmp_path_factory, fmu_dir) -> tuple[int, dict, list[dict[str, str]]]:
    """10 s of the 8 deg climb at 5 km/h with the default drivetrain, the battery at 80 %."""
    tmp = tmp_path_factory.mktemp("climb")
    scenario = _climb(tmp, "climb", 10.0, "[drivetrain]\nhotel_load = 1500.0\n[drivetrain.battery]\ninitial_soc = 0.8\n")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
        return _run(scenario, tmp / "out")


def test_the_energy_balance_closes(climb):
    code, summary, _ = climb
    assert code == 0 and summary["status"] == "ok"
    f = summary["key_figures"]
    balance = f["drive_energy"] + f["loss_energy"] + f["hotel_energy"] - f["regen_energy"] + f["battery_loss_energy"]
    assert f["battery_energy"] == pytest.approx(balance, rel=1e-6)
    assert f["hotel_energy"] == pytest.approx(1500.0 * 10.0, rel=1e-9)
    assert f["loss_energy"] > 0.0 and f["battery_loss_energy"] > 0.0
    # the motors' own integral of their shaft power against the wheels' sum(T omega) of the recorded samples
    assert f["drive_energy"] == pytest.approx(f["motor_energy"], rel=1e-3)
    assert 0.79 < f["final_soc"] < 0.8
    assert f["energy_per_km"] == pytest.approx(f["battery_energy"] / 3600.0 / (f["distance_travelled"] / 1000.0))


def test_the_steady_climb_equals_the_static_analysis(climb):
    _, _, rows = climb
    rover = Rover.default(6)
    motor = Motor()  # the default, as in the run
    point = motor_climb(rover, motor, Battery(initial_soc=0.8, hotel_load=1500.0), math.radians(8.0), 5.0 / 3.6)
    last = rows[-1]
    assert point.within
    for i in range(1, 7):
        assert float(last[f"motor{i}.torque"]) == pytest.approx(motor.gear_ratio * point.motor_torque, rel=0.01)
        assert float(last[f"motor{i}.motor_speed"]) == pytest.approx(point.motor_speed[i - 1], rel=0.01)


@pytest.mark.slow
def test_beyond_the_envelope_the_rover_slows_to_the_envelopes_speed(tmp_path, fmu_dir, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    motor = Motor(max_power=1200.0)
    grade = math.radians(8.0)
    envelope = top_speed(Rover.default(6), motor, grade)
    assert envelope < 5.0 / 3.6 < 5.0 / 3.6 * 1.5  # the 5 km/h hold asks for more than the motors give
    code, summary, rows = _run(_climb(tmp_path, "envelope", 40.0, "[drivetrain.motor]\nmax_power = 1200.0\n"), tmp_path / "out")
    assert code == 0
    last = rows[-1]
    assert float(last["chassis.vx"]) == pytest.approx(envelope, rel=0.01)
    for i in range(1, 7):
        shaft_power = float(last[f"motor{i}.torque"]) / motor.gear_ratio * float(last[f"motor{i}.motor_speed"])
        assert shaft_power == pytest.approx(1200.0, rel=1e-9)  # every motor on its power limit
        assert float(last[f"wheel{i}.slip"]) < 0.6  # not spun up
    assert summary["key_figures"]["time_at_torque_limit"] > 35.0
    assert steady_climb(Rover.default(6), grade).feasible


def test_an_empty_battery_ends_the_run_with_its_figures(tmp_path, fmu_dir, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    # 0.02 A h at about 290 V: some 21 kJ, gone in a few seconds of climbing
    scenario = _climb(tmp_path, "empty", 10.0, "[drivetrain.battery]\ncapacity_ah = 0.02\ninitial_soc = 1.0\n")
    code, summary, rows = _run(scenario, tmp_path / "out")
    assert code == 0
    assert summary["status"] == "battery empty"
    assert "battery was empty" in summary["reason"]
    end = float(rows[-1]["time"])
    assert 0.5 < end < 10.0
    assert summary["key_figures"]["final_soc"] == pytest.approx(0.0, abs=1e-3)
    assert summary["key_figures"]["battery_energy"] == pytest.approx(Battery(capacity_ah=0.02).energy_left(1.0), rel=0.01)


def test_a_failed_motor_gives_no_torque_and_draws_no_power(tmp_path, fmu_dir, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    scenario = _climb(tmp_path, "failure", 4.0, '[drivetrain]\n\n[[events]]\ntime = 2.0\nmotor_failure = "front-left"\n')
    code, summary, rows = _run(scenario, tmp_path / "out")
    assert code == 0
    after = [r for r in rows if float(r["time"]) > 2.05]
    assert after and all(float(r["motor1.torque"]) == 0.0 and float(r["motor1.power"]) == 0.0 for r in after)
    assert all(float(r["motor2.torque"]) > 100.0 for r in after)


@pytest.mark.parametrize(("extra", "key"), [
    ("[drivetrain.motor]\ngear_ratio = -20.0\n", "drivetrain.motor.gear_ratio"),
    ("[drivetrain.motor]\nmax_torque = 10.0\nmax_power = 5000.0\nmax_speed = 100.0\n", "drivetrain.motor.max_power"),
    ("[drivetrain.battery]\ninitial_soc = 0.0\n", "drivetrain.battery.initial_soc"),
    ("[drivetrain.motor]\ntorque = 3.0\n", "drivetrain.motor.torque"),
    ('[[events]]\ntime = 1.0\nmotor_failure = "rear-left"\nmode = "stuck"\n', "events[0].mode"),
])
def test_bad_drivetrain_input_gets_one_line_naming_the_key(tmp_path, capsys, extra, key):
    scenario = _climb(tmp_path, "bad", 1.0, extra)
    assert main(["run", str(scenario), "--out", str(tmp_path / "out"), "--no-report"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and str(scenario) in err[0]


def test_without_a_drivetrain_there_are_no_motor_units():
    spec = load_scenario(SCENARIOS / "grade_climb.toml").system()
    assert spec.drivetrain is None
    assert not any(n.startswith(("motor", "battery")) for n in spec.unit_names())


def test_check_knows_the_motor_and_battery_contracts(fmu_dir, capsys):
    assert main(["check", str(fmu_dir / "Motor.fmu"), str(fmu_dir / "Battery.fmu"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for name, kind in (("Motor", "motor"), ("Battery", "battery")):
        checks = {c["name"]: c for c in report[str(fmu_dir / f"{name}.fmu")]}
        assert checks["port contract"]["status"] == "pass", checks["port contract"]
        assert f"every {kind} port of model §13" in checks["port contract"]["reason"]


@pytest.mark.slow
def test_the_cosimulation_equals_the_monolithic_reference_with_motors_battery_and_traction_control(tmp_path, fmu_dir, monkeypatch):
    """6 s of the 8 deg climb at 5 km/h with the default drivetrain, traction control at a slip target of 0.3
    (below the 0.48 the front wheels need: the control holds them there) and the rear-left motor seizing at
    3 s (its wheel held still, skidding): the co-simulated FMUs against the same equations as one ODE (--reference)."""
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    extra = ("[drivetrain]\nhotel_load = 1500.0\n[drivetrain.battery]\ninitial_soc = 0.8\n"
             "[driver]\ntraction_control = true\nslip_target = 0.3\n"
             '[[events]]\ntime = 3.0\nmotor_failure = "rear-left"\nmode = "locked"\n')
    scenario = _climb(tmp_path, "both", 6.0, extra)
    runs = {}
    for name, more in (("cosim", ()), ("reference", ("--reference",))):
        code, summary, rows = _run(scenario, tmp_path / name, *more)
        assert code == 0 and summary["status"] == "ok", summary.get("reason")
        runs[name] = (summary["key_figures"], {k: np.array([float(r[k]) for r in rows]) for k in rows[0]})
    (kc, c), (kr, r) = runs["cosim"], runs["reference"]
    assert np.max(np.abs(c["chassis.X"] - r["chassis.X"])) < 1e-3 * r["chassis.X"][-1]  # 3.8 mm of 6.4 m
    assert np.max(np.abs(c["chassis.yaw"] - r["chassis.yaw"])) < 1e-3  # [rad]: the failure yaws it
    assert abs(r["chassis.yaw"][-1]) > 0.01
    # after the cut's first bite (0.2-0.4 s: the sampled law and the continuous one differ by up to 8 N m), and
    # while the rover moves faster than 0.4 m/s: it slows toward a stall, the wheels' spin into the range where the
    # cutting fades (below 4 rad/s), and the two part there (3 N m at 0.25 m/s, 5 N m at 0.11 m/s); before, 2.5 N m at most
    settled = (r["time"] > 1.0) & (r["chassis.vx"] > 0.4)
    for i in range(1, 7):
        torque, slip = np.abs(c[f"wheel{i}.torque"] - r[f"wheel{i}.torque"]), np.abs(c[f"wheel{i}.slip"] - r[f"wheel{i}.slip"])
        assert torque.max() < 10.0 and torque[settled].max() < 3.0, i  # [N m] of 300: 1 %
        assert slip.max() < 0.015 and slip[settled].max() < 5e-3, i
    assert np.max(r["wheel1.slip"]) < 0.3 + 0.05 and r["wheel1.slip"][-1] == pytest.approx(0.3, abs=1e-3)
    locked = r["time"] >= 3.0
    assert np.all(r["motor5.power"][locked] == 0.0)
    after = r["time"] > 3.0  # both record the sample at 3 s as the wheel was before it locks
    assert np.all(c["wheel5.omega"][after] == 0.0) and np.all(r["wheel5.omega"][after] == 0.0)
    assert np.all(c["wheel5.slip"][r["time"] >= 3.1] == -1.0) and np.all(c["wheel5.Fx"][r["time"] >= 3.1] < -500.0)  # it skids, braking
    assert kc["final_soc"] == pytest.approx(kr["final_soc"], abs=1e-7)
    for name in ("battery_energy", "drive_energy", "loss_energy", "hotel_energy"):
        assert kc[name] == pytest.approx(kr[name], rel=1e-3), name
    assert kc["battery_loss_energy"] == pytest.approx(kr["battery_loss_energy"], rel=3e-3)  # R I^2: the bite counts twice
    assert kr["battery_energy"] == pytest.approx(kr["drive_energy"] + kr["loss_energy"] + kr["hotel_energy"] - kr["regen_energy"]
                                                 + kr["battery_loss_energy"], rel=1e-9)
